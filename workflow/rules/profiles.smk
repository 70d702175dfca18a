# Bin every engine's frames into height profiles n_i(z), nu(z), ln(n1/n2) (and u_x, T when velocities exist),
# after the convergence gate (analysis.convergence.gate.assess_convergence) has chosen the analysed window.


rule bin_profiles:
    input:
        frames=frames_of,
        meta=simulation_meta_of,
    output:
        csv=f"{OUT}/{{case}}/profiles.csv",
        meta=f"{OUT}/{{case}}/profiles.json",
        convergence=f"{OUT}/{{case}}/convergence.csv",
        # per-block n1, n2: the block SE of the ln(n1/n2) slope (analysis.comparison.agreement.ln_ratio_slope)
        blocks=f"{OUT}/{{case}}/profiles_blocks.npz",
    log:
        "logs/bin_profiles/{case}.log",
    params:
        binning=profile_settings,
        gate=lambda wc: gate_settings(wc.case),
        case=lambda wc: case_summary(wc.case),
    script:
        "../scripts/bin_profiles.py"
