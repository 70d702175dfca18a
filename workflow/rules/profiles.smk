# Bin every engine's frames into height profiles n_i(z), nu(z), ln(n1/n2) (and u_x, T when velocities exist).


rule bin_profiles:
    input:
        frames=frames_of,
        meta=simulation_meta_of,
    output:
        csv=f"{OUT}/{{case}}/profiles.csv",
        meta=f"{OUT}/{{case}}/profiles.json",
    log:
        "logs/bin_profiles/{case}.log",
    params:
        binning=lambda wc: {
            "bin_width": config["profiles"]["bin_width"],
            "z_max": config["profiles"]["z_max"],
            "n_blocks": config["profiles"]["n_blocks"],
            "discard_frames": config["profiles"]["discard_frames"],
            "masses": {1: 1.0, 2: species(case_of(wc))["masses"][1]},
        },
        case=lambda wc: case_summary(wc.case),
    script:
        "../scripts/bin_profiles.py"
