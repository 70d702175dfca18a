# Kinetic-theory profiles for each case, with the boundary densities n_i(z0) from its simulation.


rule solve_theory:
    input:
        profiles=rules.bin_profiles.output.csv,
    output:
        csv=f"{OUT}/{{case}}/theory.csv",
        meta=f"{OUT}/{{case}}/theory.json",
    log:
        "logs/solve_theory/{case}.log",
    params:
        settings=lambda wc: {
            **species(case_of(wc)),
            "temperature": case_of(wc)["temperature"],
            "z0": case_summary(wc.case)["z0"],
            "z0_window": config["theory"]["z0_window"],
            "z_max": config["profiles"]["z_max"],
        },
    script:
        "../scripts/solve_theory.py"
