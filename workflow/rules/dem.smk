# LAMMPS DEM of inelastic frictional spheres down a rough chute (paper Sec. IV.B.2).
# simulate.py runs lammps_inputs.engine.DEMEngine chunk by chunk until the convergence gate passes
# or dem.convergence's budget runs out (analysis.converge), then publishes the frames (every sphere
# from the release at t = 0), the in-run chunk files and the record; then bin_profiles
# (profiles.smk) and the cross-check of the in-run chunk averages against it. The LAMMPS run
# directory {OUT}/{case}/dem/run is deliberately not an output: Snakemake never deletes it on
# failure, so a rerun after a kill resumes from its newest restart file.
rule simulate_dem:
    output:
        frames=f"{OUT}/{{case}}/dem/frames.dump",
        meta=f"{OUT}/{{case}}/dem/simulation.json",
        chunks_1=f"{OUT}/{{case}}/dem/chunks_1.txt",
        chunks_2=f"{OUT}/{{case}}/dem/chunks_2.txt",
    log:
        "logs/simulate_dem/{case}.log",
    benchmark:
        f"{OUT}/benchmarks/simulate_dem/{{case}}.tsv"
    wildcard_constraints:
        case=cases_of_engine("dem"),
    params:
        engine="dem",
        # in-run bins as wide as the profile bins, so the chunk check compares bin by bin
        run=lambda wc: {**engine_run(wc.case), "bin_width": config["profiles"]["bin_width"]},
        # the engine's own directory (restart files, dump and chunk files so far, the loop's
        # history): not an output, so a killed or budget-limited run continues from it
        workdir=lambda wc: f"{OUT}/{wc.case}/dem/run",
        gate=gate_settings(),
        # the LAMMPS log is the rule's log (every chunk appends to it)
        options=lambda wc: {"log_path": f"logs/simulate_dem/{wc.case}.log"},
    threads: lambda wc: engine_run(wc.case)["mpi_ranks"] * engine_run(wc.case)["omp_threads"]
    # on a cluster (workflow/profiles/slurm): one task per MPI rank, one CPU per OpenMP thread,
    # on one node; with several ranks an MPI job: the executor runs it in the batch step, where
    # the bundled MPICH's mpirun -np <ranks> starts the ranks on the allocated node
    resources:
        runtime=sim_runtime,
        nodes=1,
        tasks=lambda wc: engine_run(wc.case)["mpi_ranks"],
        cpus_per_task=lambda wc: engine_run(wc.case)["omp_threads"],
        mpi=lambda wc: "mpirun" if engine_run(wc.case)["mpi_ranks"] > 1 else None,
    # the DEM runs are the longest jobs (5-10 min each): start them first so that the shorter MC
    # and EDMD jobs fill the cores at the end instead of one DEM run trailing alone
    priority: 50
    script:
        "../scripts/simulate.py"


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
        case=cases_of_engine("dem"),
    params:
        case=lambda wc: wc.case,
        masses=lambda wc: species(case_of(wc))["masses"],
        n_blocks=config["profiles"]["n_blocks"],
    script:
        "../scripts/check_dem_chunks.py"
