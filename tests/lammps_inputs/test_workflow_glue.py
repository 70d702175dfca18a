"""lammps_inputs.workflow: one tiny DEM case through simulate_dem_case and the chunk check.

A 400-grain chute with stages of a few sqrt(d/g) (~2e4 steps, a few seconds): inserted counts,
frames, the JSON record, resume after a SIGKILL of the running LAMMPS, a LAMMPS error, and the
chunk cross-check in both directions (passes on the real run, fails on a perturbed table).
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.profiles import bin_profiles
from analysis.reader import read_frames
from lammps_inputs.chunks import read_chunk_file
from lammps_inputs.run import LammpsError, latest_restart
from lammps_inputs.workflow import ChunkCheckError, check_chunk_profiles, simulate_dem_case

RHO = 0.5
#: The dem: block of the config with short stages (lj units d, sqrt(d/g)), plus a case.
RUN = {
    "seed": 5,
    "n1": 200,
    "n2": 200,
    "radius_ratio": 1.0,
    "density_ratio": RHO,
    "beta_deg": 24.0,
    "model": "hooke",
    "k_n": 1.0e4,
    "e": 0.7,
    "mu": 0.5,
    "kt_ratio": 0.8,
    "v_ref": None,
    "lx": 14.0,
    "ly": 10.0,
    "kick_angle": 30.0,
    "t_settle": 1.0,
    "t_kick": 1.0,
    "t_flow": 2.0,
    "t_production": 3.0,
    "dump_interval": 0.1,
    "sample_interval": 0.02,  # five samples per chunk block: the check is statistical
    "restart_interval": 1.0,
    "steps_per_contact": 50.0,
    "mpi_ranks": 1,
    "omp_threads": 1,
}


def run_case(d: Path, **over):
    return simulate_dem_case(
        d / "frames.dump",
        d / "simulation.json",
        [d / "chunks_1.txt", d / "chunks_2.txt"],
        workdir=d / "run",
        log_path=d / "logs" / "lammps.log",
        **{**RUN, **over},
    )


def dump_steps(path: Path) -> list[int]:
    lines = path.read_text().splitlines()
    return [int(lines[i + 1]) for i, line in enumerate(lines) if line == "ITEM: TIMESTEP"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("dem")
    record = run_case(d)
    return d, record


def test_record_counts_and_frames(tiny):
    d, rec = tiny
    on_disk = json.loads((d / "simulation.json").read_text())
    assert on_disk["inserted"] == {"n1": 200, "n2": 200, "base": rec["inserted"]["base"]}
    for key in ("settings", "seed", "dt", "contact_table", "z_origin", "lammps_version",
                "wall_time", "resumed", "steps", "expected"):
        assert key in on_disk, key
    assert on_disk["settings"]["beta_deg"] == 24.0 and on_disk["seed"] == 5
    assert on_disk["resumed"] is False
    assert on_disk["lammps_version"] and "20" in on_disk["lammps_version"]  # a release year
    # dt = shortest contact time / 50 (theory.md §8: dt <= t_c/50); the table shows it
    assert min(p["steps_per_contact"] for p in on_disk["contact_table"]) == pytest.approx(50.0)
    # base plane of a pile base with d = 1 beads cut at 1 d: 2 R1; bead centres below it and
    # at least one radius (1 R1) above the flat floor
    assert on_disk["z_origin"] == pytest.approx(2.0)
    assert 1.0 - 1e-6 <= on_disk["base_top_centre"] <= on_disk["z_origin"] + 1e-9
    # the LAMMPS log is the file passed in (the input appends to it)
    log = (d / "logs" / "lammps.log").read_text()
    assert "CHUTE_DONE" in log and "inserted: 200 type 1 (expected 200)" in log

    steps = on_disk["steps"]
    frames = list(read_frames(d / "frames.dump", length_scale=2.0, velocity_scale=math.sqrt(2)))
    n_expected = (steps["end_production"] - steps["end_flow"]) // steps["dump_every"] + 1
    assert len(frames) == on_disk["frames"] == n_expected
    assert [f.step for f in frames] == list(
        range(steps["end_flow"], steps["end_production"] + 1, steps["dump_every"])
    )  # only production frames
    # production length: whole dump intervals covering t_production = 3 sqrt(d/g)
    t_prod = (len(frames) - 1) * steps["dump_every"] * on_disk["dt"]
    assert 3.0 <= t_prod < 3.0 + RUN["dump_interval"] + 1e-9
    for f in frames:
        assert set(np.unique(f.types)) <= {1, 2, 3}
        assert np.count_nonzero(f.types == 1) == 200 and np.count_nonzero(f.types == 2) == 200
    # lengths in R1: the large radius is 1
    assert set(np.round(frames[0].radius[frames[0].types == 1], 9)) == {1.0}


def test_chunk_check_passes_and_catches_a_disagreement(tiny, tmp_path):
    d, rec = tiny
    # a fixed discard: this tiny run is too short for the MSER steady-state test
    table = bin_profiles(
        d / "frames.dump", tmp_path / "p.csv", tmp_path / "p.json", bin_width=0.5, z_max=40.0,
        masses={1: 1.0, 2: RHO}, n_blocks=5, length_scale=2.0, velocity_scale=math.sqrt(2),
        discard_frames=10, z_origin=rec["z_origin"],
    )
    # number conservation of the dump profiles: sum n_i A dz = N_i (A = 28 x 20 R1^2), less
    # the spheres caught in holes of the base, below the base plane z_origin (not binned)
    used = list(read_frames(d / "frames.dump", length_scale=2.0, start=10))
    for i in (1, 2):
        below = np.mean([np.count_nonzero((f.types == i) & (f.pos[:, 2] < rec["z_origin"]))
                         for f in used])
        assert below < 10  # a few of 200 at most
        binned = table[f"n{i}"].sum() * 28.0 * 20.0 * 0.5
        assert binned + below == pytest.approx(200, rel=1e-9)  # 10-digit CSV round trip
    pmeta = json.loads((tmp_path / "p.json").read_text())
    chunks = [d / "chunks_1.txt", d / "chunks_2.txt"]
    check = check_chunk_profiles(
        chunks, tmp_path / "p.csv", pmeta, rec, tmp_path / "check.csv", case="tiny",
        masses=(1.0, RHO), n_blocks=5,
    )
    assert list(check["column"]) == ["n1", "n2", "ux", "T"]
    assert check["passed"].all() and (check["bins"] >= 5).all()
    # same window: chunk blocks whose five samples all follow the first frame used
    blocks = read_chunk_file(chunks[0]).steps
    lag = 4 * rec["steps"]["chunk_every"]
    assert check["chunk_blocks_used"].iloc[0] == np.count_nonzero(
        blocks >= pmeta["first_step_used"] + lag
    )
    assert pd.read_csv(tmp_path / "check.csv")["passed"].all()

    # bins that do not coincide (profiles binned from a base plane a quarter bin higher)
    # cannot be compared bin by bin: refused, not interpolated
    shifted = {**pmeta, "z_origin": pmeta["z_origin"] + 0.125}
    with pytest.raises(ChunkCheckError, match="do not coincide"):
        check_chunk_profiles(chunks, tmp_path / "p.csv", shifted, rec, case="tiny",
                             masses=(1.0, RHO), n_blocks=5)

    # a profile table 30 % too dense in species 1 must fail, naming the case and the column
    bad = pd.read_csv(tmp_path / "p.csv")
    bad["n1"] *= 1.3
    bad.to_csv(tmp_path / "bad.csv", index=False)
    with pytest.raises(ChunkCheckError, match=r"case tiny: .*n1: \|z\|"):
        check_chunk_profiles(
            chunks, tmp_path / "bad.csv", pmeta, rec, case="tiny", masses=(1.0, RHO),
            n_blocks=5,
        )


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(x) for x in path.read_text().split()] if path.exists() else []


def test_killed_run_resumes(tmp_path):
    # a longer production so that the kill lands in it (restart files every 1 sqrt(d/g))
    over = {"t_production": 6.0}
    here, out, kw = str(Path(__file__).parent), str(tmp_path), json.dumps(over)
    code = (
        "import sys, json; from pathlib import Path\n"
        f"sys.path.insert(0, {here!r})\n"
        "from test_workflow_glue import run_case\n"
        f"run_case(Path({out!r}), **json.loads({kw!r}))\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    run = tmp_path / "run"
    killed_at = None
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.3)
            latest = latest_restart([run / "restart.a", run / "restart.b"])
            if latest is not None and (run / "frames.dump").exists() and latest[1] > 0:
                steps = dump_steps(run / "frames.dump")
                # frames from t = 0 every 0.1; production from t = 4: past a restart file in it
                if len(steps) >= 55:
                    killed_at = steps[-1]
                    break
    finally:
        # lmp runs in its own process group (lammps_inputs.run): stop it, then the wrapper
        for child in _children(proc.pid):
            try:
                os.killpg(child, signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()
    assert killed_at is not None, "the run ended before it could be killed"
    assert not (tmp_path / "simulation.json").exists()

    rec = run_case(tmp_path, **over)
    assert rec["resumed"] is True and rec["restart_step"] > rec["steps"]["end_flow"]
    steps = dump_steps(tmp_path / "frames.dump")
    expected = list(range(rec["steps"]["end_flow"], rec["steps"]["end_production"] + 1,
                          rec["steps"]["dump_every"]))
    assert steps == expected  # every frame once, none duplicated by the resume
    blocks = read_chunk_file(tmp_path / "chunks_1.txt").steps  # raises on duplicate steps
    assert blocks[-1] == rec["steps"]["end_production"]
    assert np.all(np.diff(blocks) == rec["steps"]["chunk_freq"])
    assert "resuming from" in (tmp_path / "logs" / "lammps.log").read_text()


def test_lammps_error_surfaces_its_message(tmp_path):
    # a directory where LAMMPS must write its first restart file
    (tmp_path / "run" / "restart.a").mkdir(parents=True)
    with pytest.raises(LammpsError, match="Cannot open restart file restart.a") as err:
        run_case(tmp_path, t_settle=2.0)
    assert err.value.log_path == str(tmp_path / "logs" / "lammps.log")
    assert not (tmp_path / "frames.dump").exists()


def test_changed_settings_do_not_resume_a_stale_run(tmp_path):
    """Restart files of a run with other settings are discarded: resuming them would splice two
    different runs (found when a config change of t_kick met an interrupted run)."""
    first = run_case(tmp_path, seed=5)
    assert (tmp_path / "run" / "restart.end").exists()
    with pytest.warns(RuntimeWarning, match="settings changed"):
        second = run_case(tmp_path, seed=6)
    assert second["resumed"] is False
    assert second["seed"] == 6 and first["seed"] == 5


def test_base_diameter_reaches_the_input(tmp_path):
    # dem.base_diameter: beads of d/2 instead of the equal-size default d; the base plane (the
    # cut of the settled pile at one bead diameter) drops from 2 R1 to 1 R1
    rec = run_case(tmp_path, base_diameter=0.5, t_flow=0.5, t_production=0.5)
    assert rec["settings"]["base_diameter"] == 0.5
    assert rec["z_origin"] == pytest.approx(1.0)
    frames = list(read_frames(tmp_path / "frames.dump", length_scale=2.0,
                              velocity_scale=math.sqrt(2)))
    base = frames[-1].radius[frames[-1].types == 3]
    assert base.size > 0 and set(np.round(base, 9)) == {0.5}  # radius d/4 = 0.5 R1
    assert "diameter_base" in (tmp_path / "run" / "in.chute").read_text()
