"""Speed of the rendered LAMMPS chute against LAMMPS's own chute benchmark, side by side.

Prints one ``<name>: <value> <unit>`` line per measurement, ending with
``rendered/reference: <ratio> ratio`` (issue 5 goal: >= 0.9).

What is compared, on the same flowing configuration (a chute of ~1000 grains, ρ̄ = 0.5,
β = 24°, Hooke + coeff_restitution, taken at the start of production):

* **rendered**: ``chute.in.j2``'s production stage resumed from that restart file through
  :func:`lammps_inputs.run.run_lammps`, with its dump every ``dump_interval`` and the in-run
  per-species binning sampled every ``sample_interval``;
* **reference**: the same particles (``lmp -restart2data``) in the wheel's own benchmark input
  ``share/lammps/bench/in.chute`` with only its data file, pair style (ours, so the pair
  cost is the same), base type, angle, timestep and run length substituted: LAMMPS's bench
  settings (``newton off``, ``neighbor 0.1 bin``, ``neigh_modify every 1 delay 0``,
  ``boundary p p fs``, ``thermo 100``, no output files);
* the rendered input with the dump and the binning made rare, to price them.

Each rendered variant prepares its own flowing state: its input is run from t = 0 to the end of
the preparation in ``prep_<variant>``, and every measured run starts from a copy of that
directory (input, restart files and ``.run_lammps.json``), so :func:`run_lammps` finds restart
files written by the same input and the same LAMMPS (its fingerprint) and resumes from them,
as the DEM engine's chunks do (``continue_finished``). The variants differ only in their output
intervals, which do not change the trajectory.

Rates are per CPU second (LAMMPS's wall-clock rate divided by its "% CPU use"), since the
machine is shared. Each variant runs ``--repeats`` times, alternating, and the best rate is
kept (the least disturbed run). Run with ``nice``.

``--quick`` (or ``GRANSEG_BENCH_QUICK=1``): 200 grains, short stages, one repeat; the same
code paths in a few seconds, for the test that keeps the benchmark running
(``tests/test_benchmarks.py``), not for the numbers.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import math
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from _bench import add_quick_flag

from lammps_inputs.cases import chute_params
from lammps_inputs.render import render_input
from lammps_inputs.run import find_lmp, restart_step, run_lammps

FILES = {
    "log_file": "log.lammps",
    "dump_file": "prod.dump",
    "chunk_file_1": "chunks.1.txt",
    "chunk_file_2": "chunks.2.txt",
    "restart_file_a": "restart.a",
    "restart_file_b": "restart.b",
    "restart_file_end": "restart.end",
}

_PERF = re.compile(r"Performance:.*?([\d.]+) Matom-step/s\s*\n\s*([\d.]+)% CPU use")


def _cpu_rate(log_text: str) -> float:
    """Atom-step rate of the last run of a log per CPU second [Matom-step/s].

    LAMMPS's rate is per wall second; on a shared machine the process is descheduled part
    of the time, which LAMMPS reports as "% CPU use". Dividing by it gives the rate per
    second of CPU actually used, which is what the comparison needs.
    """
    rate, cpu = _PERF.findall(log_text)[-1]
    return float(rate) / (float(cpu) / 100.0)


def _params(n: int, stage: float = 5.0) -> dict:
    # stages of ``stage`` time units and restarts every ``stage``: the restart ``stage``
    # units into the flow is the measured run's starting point for every variant
    return chute_params(
        seed=2024,
        files=FILES,
        n1=n // 2,
        n2=n - n // 2,
        density_ratio=0.5,
        t_settle=stage,
        t_kick=stage,
        dump_interval=1.0,
        sample_interval=0.1,
        restart_interval=stage,
    )


def _section_seconds(log_text: str, section: str) -> tuple[float, float]:
    """Seconds of one row of the last LAMMPS timing breakdown, and the loop's seconds."""
    loop = float(re.findall(r"Loop time of ([\d.eE+-]+) on", log_text)[-1])
    rows = re.findall(rf"^{section}\s*\|\s*([\d.eE+-]+)", log_text, re.MULTILINE)
    return float(rows[-1]), loop


def _blocks(params: dict, t: float) -> int:
    """Steps of the whole dump blocks covering time ``t``."""
    block = params["dump_every"]
    return block * max(1, math.ceil(t / (block * params["dt"]) - 1e-9))


def _prepare(root: Path, name: str, params: dict, end_flow: int) -> Path:
    """Run a variant's input from t = 0 to ``end_flow`` in ``prep_<name>``; that directory."""
    prep = root / f"prep_{name}"
    shutil.rmtree(prep, ignore_errors=True)
    prep.mkdir()
    render_input("chute.in.j2", params, prep / "in.chute")
    run_lammps(
        prep / "in.chute", prep / "log.lammps", workdir=prep, variables={"end_step": end_flow}
    )
    restart = prep / FILES["restart_file_end"]
    if restart_step(restart) != end_flow:
        raise RuntimeError(f"{restart}: not at the end of the preparation (step {end_flow})")
    return prep


def _rendered_rate(root: Path, name: str, prep: Path, start: int, end: int) -> float:
    """Rate of the production run ``start`` -> ``end`` resumed from a copy of ``prep``."""
    work = root / name
    shutil.rmtree(work, ignore_errors=True)
    # the input, its restart files and the run state (.run_lammps.json) travel together:
    # the restart files carry the fingerprint of this very input, so the run resumes
    shutil.copytree(prep, work)
    result = run_lammps(
        work / "in.chute",
        work / "log.lammps",
        workdir=work,
        variables={"end_step": end},
        continue_finished=True,
    )
    if result["resumed_from"] is None or result["restart_step"] != start:
        reason = result.get("fresh_start_reason") or f"resumed at step {result['restart_step']}"
        raise RuntimeError(
            f"the benchmark run did not resume from the prepared restart at step {start} ({reason})"
        )
    return _cpu_rate((work / "log.lammps").read_text())


def _reference_input(data_file: Path, params: dict, n_steps: int) -> str:
    # (this script is itself named lammps.py, so the wheel is located, not imported)
    dist = importlib.metadata.distribution("lammps")
    bench = Path(dist.locate_file("lammps/share/lammps/bench/in.chute"))
    text = bench.read_text()
    pair = (
        "pair_style      granular\n"
        f"pair_coeff      * * hooke {params['k_n']} {params['e_coeff']} tangential linear_history "
        f"{params['k_t']} {params['x_gamma_t']} {params['mu']} damping coeff_restitution"
        + (" limit_damping" if params["limit_damping"] else "")
    )
    subs = [
        (r"read_data\s+data\.chute", f"read_data       {data_file}"),
        (r"pair_style\s+gran/hooke/history.*\npair_coeff\s+\* \*", pair),
        (r"timestep\s+0\.0001", f"timestep        {params['dt']}"),
        (r"group\s+bottom type 2", "group           bottom type 3"),
        (r"chute 26\.0", f"chute {params['beta_deg']}"),
        (r"run\s+100\b", f"run             {n_steps}"),
    ]
    for pattern, new in subs:
        text, count = re.subn(pattern, new, text)
        if count != 1:
            raise RuntimeError(f"bench/in.chute changed: {pattern!r} matched {count} times")
    return text


def _reference_rate(root: Path, data_file: Path, params: dict, n_steps: int) -> float:
    work = root / "reference"
    work.mkdir(exist_ok=True)
    (work / "in.reference").write_text(_reference_input(data_file, params, n_steps))
    run_lammps(work / "in.reference", work / "log.lammps", workdir=work)
    return _cpu_rate((work / "log.lammps").read_text())


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grains", type=int, default=1000)
    ap.add_argument("--production", type=float, default=5.0, help="time units measured")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--keep", type=Path, default=None, help="keep the run files here")
    add_quick_flag(
        ap,
        "200 grains, stages of 1 time unit, 1 unit measured once (also "
        "GRANSEG_BENCH_QUICK=1): exercises the code, the numbers are noise",
    )
    args = ap.parse_args(argv)
    stage = 5.0
    if args.quick:
        args.grains, args.production, args.repeats, stage = 200, 1.0, 1, 1.0

    root = Path(args.keep or tempfile.mkdtemp(prefix="granseg-bench-lammps-"))
    root.mkdir(parents=True, exist_ok=True)
    full = _params(args.grains, stage)

    # the flowing state: settle, kick and ``stage`` units of flow
    end_flow = full["steps_settle"] + full["steps_kick"] + _blocks(full, stage)
    prep = _prepare(root, "rendered", full, end_flow)
    restart = prep / FILES["restart_file_end"]
    data_file = root / "data.flowing"
    subprocess.run(
        [find_lmp(), "-restart2data", str(restart), str(data_file), "-log", "none"],
        check=True,
        capture_output=True,
    )

    n_steps = _blocks(full, args.production)
    t_prod = n_steps * full["dt"]
    # same stages and steps; only the output intervals differ
    dump_only = {**full, "chunk_every": full["dump_every"], "chunk_repeat": 1}
    bare = {
        **full,
        "dump_every": n_steps,
        "chunk_every": n_steps,
        "chunk_repeat": 1,
        "chunk_freq": n_steps,
    }
    variants = {
        "rendered": full,
        "rendered_dump_only": dump_only,  # one binning sample per dump: prices the other 9
        "rendered_bare": bare,  # no dump frame and one binning sample in the run
    }
    # each variant's own input runs to the same flowing state (outputs do not change it)
    preps = {
        name: prep if name == "rendered" else _prepare(root, name, params, end_flow)
        for name, params in variants.items()
    }
    best: dict[str, float] = {}
    for _ in range(args.repeats):
        best["reference"] = max(
            best.get("reference", 0.0), _reference_rate(root, data_file, full, n_steps)
        )
        for name in variants:
            rate = _rendered_rate(root, name, preps[name], end_flow, end_flow + n_steps)
            best[name] = max(best.get(name, 0.0), rate)

    ref_log = (root / "reference" / "log.lammps").read_text()
    n_atoms = int(re.findall(r"Loop time of .* steps with (\d+) atoms", ref_log)[-1])
    print(f"atoms: {n_atoms} atoms (grains + frozen base)")
    print(f"steps: {n_steps} steps (dt = {full['dt']:.4g}, {t_prod:.3g} time units)")
    print(f"lammps_version: {importlib.metadata.version('lammps')} -")
    unit = "Matom-step/s (per CPU second)"
    print(f"reference_rate: {best['reference']:.3f} {unit}")
    print(f"rendered_rate: {best['rendered']:.3f} {unit}")
    print(f"rendered_dump_only_rate: {best['rendered_dump_only']:.3f} {unit}")
    print(f"rendered_bare_rate: {best['rendered_bare']:.3f} {unit}")
    bare_cost = 1.0 / best["rendered_bare"]
    binning = (1.0 / best["rendered"] - 1.0 / best["rendered_dump_only"]) / bare_cost
    dumps = (1.0 / best["rendered_dump_only"] - bare_cost) / bare_cost
    print(f"binning_cost: {100 * binning:.1f} % of the bare step time (10 samples per dump)")
    print(f"dump_cost: {100 * dumps:.1f} % of the bare step time (dump every 1 time unit)")
    # the same costs from LAMMPS's own timing breakdown (fix ave/chunk runs in "Modify",
    # the dump in "Output"), free of the run-to-run noise of a shared machine
    logs = {n: (root / n / "log.lammps").read_text() for n in variants}
    out_s, loop_s = _section_seconds(logs["rendered"], "Output")
    print(f"dump_output_time: {100 * out_s / loop_s:.2f} % of the rendered loop time")
    mod_full, loop_full = _section_seconds(logs["rendered"], "Modify")
    mod_bare, loop_bare = _section_seconds(logs["rendered_bare"], "Modify")
    extra = mod_full / loop_full - mod_bare / loop_bare
    print(f"binning_modify_time: {100 * extra:.2f} % of the loop time (Modify, rendered - bare)")
    print(f"rendered_bare/reference: {best['rendered_bare'] / best['reference']:.3f} ratio")
    print(f"rendered/reference: {best['rendered'] / best['reference']:.3f} ratio")
    if args.keep is None:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
