"""End to end: a tiny LAMMPS DEM case through simulate_dem → bin_profiles → check_dem_chunks.

Builds only the case's profiles and chunk check (theory and figures of the chute cases are wired
elsewhere). The case is a thin 400-grain layer at 28° on 14 × 10 d with short stages (~1e5
steps, seconds), steep enough to flow steadily, so the MSER steady-state detection of
bin_profiles accepts it.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from analysis.reader import read_frames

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
        "t_flow": 15.0,
        "t_production": 15.0,
        "dump_interval": 0.25,
        "sample_interval": 0.05,
        "restart_interval": 5.0,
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


def snakemake(work: Path, *args: str, check: bool = True):
    cmd = [
        sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d", str(work),
        "--configfile", str(work / "config.yaml"), "--replace-workflow-config", *args,
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    return proc


def targets(work: Path) -> list[str]:
    """The case's profiles and chunk check, relative to the working directory ``work``."""
    out = f"{CONFIG['results_dir']}/{CASE}"
    return [f"{out}/profiles.csv", f"{out}/chunk_check.csv"]


@pytest.fixture(scope="module")
def dem_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("demwf")
    (work / "config.yaml").write_text(yaml.safe_dump(CONFIG, sort_keys=False))
    snakemake(work, "--cores", "1", *targets(work))
    return work


def test_profiles_and_chunk_check(dem_run):
    out = dem_run / CONFIG["results_dir"] / CASE
    prof = pd.read_csv(out / "profiles.csv")
    for col in ("z", "n1", "n2", "ux", "ux_se", "T", "T_se", "nu"):
        assert col in prof.columns
    sim = json.loads((out / "dem" / "simulation.json").read_text())
    meta = json.loads((out / "profiles.json").read_text())
    assert meta["z_origin"] == pytest.approx(sim["z_origin"]) and sim["z_origin"] > 0
    assert meta["steady_state"] is not None  # discard_frames="auto" accepted the run
    # particle conservation: sum n_i A dz = N_i over the bins, plus the spheres caught in
    # holes of the base below z_origin (A = 28 x 20 R1^2, dz = 0.5 R1)
    frames = list(read_frames(out / "dem" / "frames.dump", length_scale=2.0,
                              velocity_scale=math.sqrt(2.0), start=meta["frames_discarded"]))
    assert len(frames) == meta["frames_used"]
    for i in (1, 2):
        below = np.mean([np.count_nonzero((f.types == i) & (f.pos[:, 2] < sim["z_origin"]))
                         for f in frames])
        binned = prof[f"n{i}"].sum() * 28.0 * 20.0 * 0.5
        assert binned + below == pytest.approx(200, rel=1e-8)  # 10-digit CSV round trip
    # it flows down the slope (x) in the bulk
    bulk = prof["count1"] + prof["count2"] > 10 * meta["frames_used"]
    assert prof.loc[bulk, "ux"].min() > 0
    check = pd.read_csv(out / "chunk_check.csv")
    assert list(check["column"]) == ["n1", "n2", "ux", "T"]
    assert check["passed"].all() and (check["max_abs_z"] <= 5).all()
    assert (check["first_step"] == meta["first_step_used"]).all()
    # the rule's log is the LAMMPS log; the run directory is kept (not an output)
    log = (dem_run / "logs" / "simulate_dem" / f"{CASE}.log").read_text()
    assert "CHUTE_DONE" in log and "LAMMPS" in log
    assert (out / "dem" / "run" / "restart.a").exists()
    bench = dem_run / CONFIG["results_dir"] / "benchmarks" / "simulate_dem" / f"{CASE}.tsv"
    assert bench.exists()


def test_forced_rerun_starts_fresh_and_reproduces_the_run(dem_run):
    out = dem_run / CONFIG["results_dir"] / CASE
    first = (out / "dem" / "frames.dump").read_bytes()
    # a forced rerun of a finished run: Snakemake deletes the rule's outputs, never the run
    # directory; its restart files belong to a finished run, so it starts from scratch
    snakemake(dem_run, "--cores", "1", "--forcerun", "simulate_dem", *targets(dem_run))
    sim = json.loads((out / "dem" / "simulation.json").read_text())
    assert sim["resumed"] is False
    assert (out / "dem" / "frames.dump").read_bytes() == first  # serial LAMMPS is deterministic
    log = (dem_run / "logs" / "simulate_dem" / f"{CASE}.log").read_text()
    assert "previous run finished" in log and "starting fresh" in log
    proc = snakemake(dem_run, "-n", *targets(dem_run))
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_dem_rules_leave_mc_cases_alone(dem_run):
    mc_target = f"{CONFIG['results_dir']}/{MC_CASE}/profiles.csv"
    proc = snakemake(dem_run, "-n", "--forceall", mc_target)  # plan from scratch
    text = proc.stdout + proc.stderr
    assert "simulate_mc" in text and "simulate_dem" not in text
