# LAMMPS DEM of inelastic frictional spheres down a rough chute (paper Sec. IV.B.2): its
# simulate_dem rule comes from workflow/rules/simulate.smk; here the cross-check of the in-run
# chunk averages (the engine's further outputs chunks_1, chunks_2) against bin_profiles.


rule check_dem_chunks:
    input:
        chunks_1=f"{OUT}/{{case}}/dem/chunks_1.txt",
        chunks_2=f"{OUT}/{{case}}/dem/chunks_2.txt",
        simulation=f"{OUT}/{{case}}/dem/simulation.json",
        # outputs of rule bin_profiles (profiles.smk, included after this file)
        profiles=f"{OUT}/{{case}}/profiles.csv",
        profiles_meta=f"{OUT}/{{case}}/profiles.json",
    output:
        report(
            f"{OUT}/{{case}}/chunk_check.csv",
            caption="../report/chunk_check.rst",
            category="DEM checks",
            labels={"case": "{case}", "check": "in-run chunks vs dump profiles"},
        ),
    log:
        "logs/check_dem_chunks/{case}.log",
    wildcard_constraints:
        case="|".join(map(re.escape, cases_with_output("chunks_1"))) or "(?!)",
    params:
        case=lambda wc: wc.case,
        masses=lambda wc: species(case_of(wc))["masses"],
        n_blocks=config["profiles"]["n_blocks"],
    script:
        "../scripts/check_dem_chunks.py"
