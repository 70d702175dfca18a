"""Rules simulate_<engine>: run one case until converged (granseg.converge) with its engine
looked up in the registry (granseg.engine), then publish the frames, the engine's further outputs
(its ``outputs`` mapping, by rule-output name) and the record.

The engine works in ``workdir`` (its growing frames file, checkpoint and the loop's history); that
directory is not a rule output, so Snakemake keeps it when a job is killed and the rerun resumes,
and a larger budget later continues the same run.
"""

import logging
from pathlib import Path

from analysis.convergence.gate import assess_convergence
from analysis.observables.frame import FrameObservables
from analysis.reading.reader import write_frame_cache
from granseg.converge import budget_from_settings, run_until_converged
from granseg.engine import open_engine, time_scale
from granseg.io import atomic_copy, atomic_write_json, route_log


def main(
    engine_name: str,
    case: str,
    settings: dict,
    workdir: str,
    outputs: dict[str, str],
    gate_settings: dict,
    options: dict,
) -> None:
    budget = budget_from_settings(settings["convergence"])
    engine = open_engine(engine_name, settings, workdir, field=f"cases.{case}.engine", **options)
    start = engine.metadata()
    # the gate's settings come resolved whole (analysis.convergence.settings.gate_settings, the
    # engine's min_production_tau included); t_min is this run's datum
    kwargs = {**gate_settings, "t_min": float(start["analysis_start"]) * time_scale(start)}
    observed = FrameObservables(keep_frames=True)
    record = run_until_converged(
        engine,
        gate=assess_convergence,
        budget=budget,
        observables=observed,
        gate_kwargs=kwargs,
        log=logging.info,
    )
    c = record["convergence"]
    logging.info(
        "%s: %s at t = %g %s (%s)",
        case,
        "converged" if c["converged"] else "NOT converged",
        c["time"],
        c["time_unit"],
        c["reason"],
    )
    files = {"frames": engine.frames_path, **getattr(engine, "outputs", {})}
    for name, path in outputs.items():
        if name != "meta":
            atomic_copy(Path(files[name]), Path(path))
    _keep_parse(Path(outputs["frames"]), observed)
    atomic_write_json(outputs["meta"], record)


def _keep_parse(frames_path: Path, observed: FrameObservables) -> None:
    """The frames the loop parsed, as the published dump's parse cache (reused downstream)."""
    try:
        ls, vs = observed.scales
        write_frame_cache(frames_path, observed.frames, length_scale=ls, velocity_scale=vs)
    except ValueError as err:  # e.g. stopped before any assessment: downstream parses the dump
        logging.info("no parse cache for %s: %s", frames_path, err)


if __name__ == "__main__":
    options = dict(getattr(snakemake.params, "options", None) or {})
    # with a log_path option the engine writes the rule's log itself
    route_log(None if "log_path" in options else snakemake.log[0])
    main(
        snakemake.params.engine,
        snakemake.wildcards.case,
        dict(snakemake.params.run),
        snakemake.params.workdir,
        dict(snakemake.output.items()),
        dict(snakemake.params.gate),
        options,
    )
