# One simulate rule per registered engine (granseg.engine.ENGINES), all from the loop below:
# simulate.py runs the engine chunk by chunk until the convergence gate passes or the case's
# convergence budget runs out (granseg.converge), then publishes the frames (every particle from
# the start t = 0), the engine's further outputs (EngineSpec.outputs, e.g. the DEM's in-run chunk
# files) and the record. What differs between engines (outputs, log, threads, cluster resources,
# priority) comes from the engine's EngineSpec, so a new engine needs no rule of its own.
#
# The engine's run directory {OUT}/{case}/<engine>/run (frames so far, checkpoint or restart
# files, the loop's history) is deliberately not an output: Snakemake never deletes it on
# failure, so a killed or budget-limited run resumes from it.


def simulate_outputs(name):
    """Outputs of simulate_<name>: frames, record and the engine's further files."""
    base = f"{OUT}/{{case}}/{name}"
    return {
        "frames": f"{base}/frames.dump",
        "meta": f"{base}/simulation.json",
        **{key: f"{base}/{file}" for key, file in engine_spec(name).outputs.items()},
    }


def simulate_options(name):
    """Param `options` (keyword options of the engine's `open`) of simulate_<name>, if any.

    An engine that writes the rule's log itself gets its path; the others get no such param, so
    their params (a rerun trigger) stay those of a plain engine.
    """
    if engine_spec(name).writes_own_log:
        return {"options": lambda wc: {"log_path": f"logs/simulate_{name}/{wc.case}.log"}}
    return {}


def simulate_threads(name, case):
    """Cores of one job: MPI ranks x OpenMP threads for a parallel engine, else 1."""
    spec = engine_spec(name)
    if spec.ranks_threads is None:
        return 1
    ranks, threads = spec.ranks_threads
    return engine_run(case)[ranks] * engine_run(case)[threads]


def simulate_resources(name):
    """Cluster resources of simulate_<name> (workflow/profiles/slurm).

    Every job: its wall-time request. A parallel engine: one node, one task per MPI rank, one CPU
    per OpenMP thread; with several ranks an MPI job, which the executor runs in the batch step,
    where the bundled MPICH's mpirun -np <ranks> starts the ranks on the allocated node.
    """
    out = {"runtime": sim_runtime}
    spec = engine_spec(name)
    if spec.ranks_threads is not None:
        ranks, threads = spec.ranks_threads
        out |= {
            "nodes": 1,
            "tasks": lambda wc: engine_run(wc.case)[ranks],
            "cpus_per_task": lambda wc: engine_run(wc.case)[threads],
            "mpi": lambda wc: "mpirun" if engine_run(wc.case)[ranks] > 1 else None,
        }
    return out


for _engine in ENGINES:

    rule:
        name:
            f"simulate_{_engine}"
        output:
            **simulate_outputs(_engine),
        log:
            f"logs/simulate_{_engine}/{{case}}.log",
        benchmark:
            f"{OUT}/benchmarks/simulate_{_engine}/{{case}}.tsv"
        wildcard_constraints:
            case=cases_of_engine(_engine),
        params:
            engine=_engine,
            run=lambda wc: engine_run(wc.case),
            workdir=lambda wc, name=_engine: f"{OUT}/{wc.case}/{name}/run",
            gate=lambda wc: gate_settings(wc.case),
            **simulate_options(_engine),
        threads: lambda wc, name=_engine: simulate_threads(name, wc.case)
        resources:
            **simulate_resources(_engine),
        priority: engine_spec(_engine).priority
        script:
            "../scripts/simulate.py"
