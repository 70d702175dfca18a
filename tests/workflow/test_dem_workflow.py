"""End to end: a tiny LAMMPS DEM case through simulate_dem (the run-until-converged loop) →
bin_profiles → check_dem_chunks.

Builds only the case's profiles and chunk check (theory and figures of the chute cases are wired
elsewhere). The case is a thin 400-grain layer at 28° on 14 × 10 d, run in chunks of 8 √(d/g)
to a budget of 32 (~1e5 steps, seconds), steep enough to flow steadily. The first invocation is
killed while LAMMPS runs its second chunk; the rerun must continue that run.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from analysis.reading.reader import read_frames
from lammps_inputs.chunks import read_chunk_file

ROOT = Path(__file__).resolve().parents[2]
CASE = "dem_rho0.5"
MC_CASE = "mc_rho0.5"

CONFIG = {
    "results_dir": "results_dem",
    "profiles": {"bin_width": 0.5, "z_max": 40.0, "n_blocks": 5},
    "dem": {
        "n1": 200,
        "n2": 200,
        "t_settle": 1.0,
        "t_kick": 1.0,
        "dump_interval": 0.25,
        "sample_interval": 0.05,
        "restart_interval": 2.0,
        "convergence": {"chunk": 8.0, "min_time": 16.0, "max_time": 32.0, "max_wall_s": 600},
    },
    "cases": {
        CASE: {
            "engine": "dem",
            "radius_ratio": 1.0,
            "density_ratio": 0.5,
            "beta_deg": 28.0,
            "seed": 3,
            "theory_temperature": "effective_constant",
        },
        # never built here: only shows that the dem rules do not claim mc cases
        MC_CASE: {"engine": "mc", "radius_ratio": 1.0, "density_ratio": 0.5, "seed": 4},
    },
    "figures": {},
    "chute_theory": {},
}


def snakemake_cmd(work: Path, *args: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "snakemake",
        "-s",
        str(ROOT / "Snakefile"),
        "-d",
        str(work),
        "--configfile",
        str(work / "config.yaml"),
        "--replace-workflow-config",
        *args,
    ]


def snakemake(work: Path, *args: str, check: bool = True):
    proc = subprocess.run(snakemake_cmd(work, *args), capture_output=True, text=True, timeout=600)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    return proc


def targets(work: Path) -> list[str]:
    """The case's profiles and chunk check, relative to the working directory ``work``."""
    out = f"{CONFIG['results_dir']}/{CASE}"
    return [f"{out}/profiles.csv", f"{out}/chunk_check.csv"]


def dump_steps(path: Path) -> list[int]:
    steps = []
    with open(path) as fh:
        for line in fh:
            if line.startswith("ITEM: TIMESTEP"):
                steps.append(int(fh.readline()))
    return steps


@pytest.fixture(scope="module")
def dem_run(tmp_path_factory):
    """The case built by a first invocation killed in its second chunk, then a rerun."""
    work = tmp_path_factory.mktemp("demwf")
    (work / "config.yaml").write_text(yaml.safe_dump(CONFIG, sort_keys=False))
    run = work / CONFIG["results_dir"] / CASE / "dem" / "run"
    proc = subprocess.Popen(
        snakemake_cmd(work, "--cores", "1", *targets(work)),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    killed_at = None
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
            if (run / "frames.dump").exists():
                steps = dump_steps(run / "frames.dump")
                # frames every 0.25 from t = 0; the first chunk ends at t = 8 (frame 32): kill
                # LAMMPS a third into the second chunk, past the restart file at t = 10
                if len(steps) > 43:
                    killed_at = steps[-1]
                    break
    finally:
        # LAMMPS runs in its own process group (lammps_inputs.run): stop it, then Snakemake
        for pid in _lmp_pids(run):
            try:
                os.killpg(os.getpgid(pid), signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()
    assert killed_at is not None, "the run ended before it could be killed"
    assert not (work / CONFIG["results_dir"] / CASE / "dem" / "simulation.json").exists()
    shutil.rmtree(work / ".snakemake" / "locks", ignore_errors=True)
    snakemake(work, "--cores", "1", "--rerun-incomplete", *targets(work))
    return work, killed_at


def _lmp_pids(run: Path) -> list[int]:
    """LAMMPS processes working in the run directory ``run``."""
    pids = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")[0].decode()
            cwd = os.readlink(f"/proc/{pid}/cwd")
        except OSError:
            continue
        if Path(cmd).name.startswith("lmp") and cwd == str(run.resolve()):
            pids.append(int(pid))
    return pids


def test_profiles_and_chunk_check(dem_run):
    work, _ = dem_run
    out = work / CONFIG["results_dir"] / CASE
    prof = pd.read_csv(out / "profiles.csv")
    for col in ("z", "n1", "n2", "ux", "ux_se", "T", "T_se", "nu"):
        assert col in prof.columns
    sim = json.loads((out / "dem" / "simulation.json").read_text())
    meta = json.loads((out / "profiles.json").read_text())
    # heights in R1 in the box frame: the base plane (the pile's cut at 1 d) is at 2 R1 and the
    # first bin starts there
    assert (sim["length_unit"], sim["length_scale"], sim["z_origin"]) == ("d", 2.0, 1.0)
    assert meta["z_origin"] == pytest.approx(2.0) == sim["details"]["z_origin_R1"]
    assert prof["z_lo"].iloc[0] == pytest.approx(2.0)
    # the analysed window starts after the kick (frames are written from the release, t = 0)
    t_kick = sim["analysis_start"] * math.sqrt(2.0)
    assert sim["frame_times"][0] == 0.0
    assert meta["t_first_used"] >= t_kick - 1e-9 and meta["frames_discarded"] > 0
    # particle conservation: sum n_i A dz = N_i over the bins, plus the spheres caught in
    # holes of the base below z_origin (A = 28 x 20 R1^2, dz = 0.5 R1)
    frames = list(
        read_frames(
            out / "dem" / "frames.dump",
            length_scale=2.0,
            velocity_scale=math.sqrt(2.0),
            start=meta["frames_discarded"],
        )
    )
    assert len(frames) == meta["frames_used"]
    for i in (1, 2):
        below = np.mean(
            [np.count_nonzero((f.types == i) & (f.pos[:, 2] < meta["z_origin"])) for f in frames]
        )
        binned = prof[f"n{i}"].sum() * 28.0 * 20.0 * 0.5
        assert binned + below == pytest.approx(200, rel=1e-8)  # 10-digit CSV round trip
    # it flows down the slope (x) in the bulk
    bulk = prof["count1"] + prof["count2"] > 10 * meta["frames_used"]
    assert prof.loc[bulk, "ux"].min() > 0
    # the in-run chunks hold every block from the release; the check uses the gate's window
    check = pd.read_csv(out / "chunk_check.csv")
    assert list(check["column"]) == ["n1", "n2", "ux", "T"]
    assert check["passed"].all() and (check["max_abs_z"] <= 5).all()
    assert (check["first_step"] == meta["first_step_used"]).all()
    steps = sim["details"]["steps"]
    lag = (steps["chunk_repeat"] - 1) * steps["chunk_every"]
    assert (check["chunk_first_block"] >= meta["first_step_used"] + lag).all()
    n_window = (steps["reached"] - meta["first_step_used"] - lag) // steps["chunk_freq"] + 1
    assert (check["chunk_blocks_used"] == n_window).all()
    # the rule's log is the LAMMPS log; the run directory is kept (not an output)
    log = (work / "logs" / "simulate_dem" / f"{CASE}.log").read_text()
    assert "CHUTE_DONE" in log and "LAMMPS" in log
    assert (out / "dem" / "run" / "restart.end").exists()
    bench = work / CONFIG["results_dir"] / "benchmarks" / "simulate_dem" / f"{CASE}.tsv"
    assert bench.exists()


def test_convergence_decision_is_recorded(dem_run):
    work, _ = dem_run
    out = work / CONFIG["results_dir"] / CASE
    sim = json.loads((out / "dem" / "simulation.json").read_text())
    conv = sim["convergence"]
    budget = CONFIG["dem"]["convergence"]
    assert isinstance(conv["converged"], bool) and conv["time_unit"] == "sqrt(d/g)"
    if conv["converged"]:
        assert conv["reason"] == "converged" and conv["time"] >= budget["min_time"]
    else:
        assert conv["reason"] == "max_time"
        assert conv["time"] == pytest.approx(budget["max_time"], abs=0.25)
    # assessed at every chunk end from min_time on, and nowhere else
    times = [h["time"] for h in conv["history"]]
    assert times == pytest.approx(
        np.arange(budget["min_time"], conv["time"] + 1e-6, budget["chunk"]), abs=0.25
    )
    assert conv["history"][-1]["stop"] is conv["converged"]
    # the profiles' gate judges the same frames: the sidecar records whether the two agree
    meta = json.loads((out / "profiles.json").read_text())
    assert meta["convergence_engine"]["converged"] is conv["converged"]
    assert "convergence_agreement" in meta


def test_killed_run_continued(dem_run):
    work, killed_at = dem_run
    out = work / CONFIG["results_dir"] / CASE
    sim = json.loads((out / "dem" / "simulation.json").read_text())
    det = sim["details"]
    first_chunk_end = round(CONFIG["dem"]["convergence"]["chunk"] / det["dt"])
    # the rerun opened the run at a restart file past the first chunk (not from the release)
    # and continued from it, up to the frames written before the kill
    assert first_chunk_end <= det["opened_at_step"] <= killed_at
    assert det["runs"][0]["resumed_from"] is not None
    # frames every block from t = 0 to the end, each once; chunk blocks likewise
    steps = dump_steps(out / "dem" / "frames.dump")
    assert steps == list(range(0, det["steps"]["reached"] + 1, det["steps"]["dump_every"]))
    blocks = read_chunk_file(out / "dem" / "chunks_1.txt").steps  # raises on duplicates
    assert blocks[-1] == det["steps"]["reached"]
    assert np.all(np.diff(blocks) == det["steps"]["chunk_freq"])
    assert "resuming from" in (work / "logs" / "simulate_dem" / f"{CASE}.log").read_text()
    # a forced rerun at the end of the budget runs no LAMMPS: the same decision again
    snakemake(work, "--cores", "1", "--forcerun", "simulate_dem", *targets(work))
    again = json.loads((out / "dem" / "simulation.json").read_text())
    assert again["details"]["runs"] == []
    assert again["convergence"]["converged"] is sim["convergence"]["converged"]
    assert again["time"] == sim["time"]
    proc = snakemake(work, "-n", *targets(work))
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_dem_rules_leave_mc_cases_alone(dem_run):
    mc_target = f"{CONFIG['results_dir']}/{MC_CASE}/profiles.csv"
    proc = snakemake(dem_run[0], "-n", "--forceall", mc_target)  # plan from scratch
    text = proc.stdout + proc.stderr
    assert "simulate_mc" in text and "simulate_dem" not in text
