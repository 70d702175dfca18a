# Kinetic-theory profiles for each case, with the boundary densities n_i(z0) from its simulation:
# isothermal Eq. 11 for the box engines (MC), the chute equilibrium Eq. 27 for the chute engines.


rule solve_theory:
    input:
        profiles=rules.bin_profiles.output.csv,
    output:
        csv=f"{OUT}/{{case}}/theory.csv",
        meta=f"{OUT}/{{case}}/theory.json",
    log:
        "logs/solve_theory/{case}.log",
    wildcard_constraints:
        case=cases_of_kind("box"),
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


rule solve_chute_case_theory:
    input:
        profiles=rules.bin_profiles.output.csv,
    output:
        csv=f"{OUT}/{{case}}/theory.csv",
        variants=f"{OUT}/{{case}}/theory_variants.csv",
        meta=f"{OUT}/{{case}}/theory.json",
    log:
        "logs/solve_chute_case_theory/{case}.log",
    wildcard_constraints:
        case=cases_of_kind("chute"),
    params:
        settings=lambda wc: {
            **species(case_of(wc)),
            "density_ratio": case_of(wc)["density_ratio"],
            "beta_deg": case_of(wc)["beta_deg"],
            "temperature_mode": case_of(wc)["theory_temperature"],
            "z0": case_summary(wc.case)["z0"],
            "z_max": config["profiles"]["z_max"],
            "max_relative_error": config["theory"]["max_relative_error"],
            "fit_z_min": case_summary(wc.case)["agreement_height"],
            # the inelastic (GHD) variants: the particles' restitution and whether they are rough
            "restitution": config_checks.particle_restitution(config, wc.case),
            "frictional": engine_spec(case_of(wc)["engine"]).frictional,
        },
    script:
        "../scripts/solve_chute_case_theory.py"
