"""DEMEngine: the LAMMPS chute advanced in chunks (contract of granseg.engine).

Tiny chutes (120 grains on 5 x 5 d, a few sqrt(d/g), seconds): frames every block from t = 0
across chunks, the engine-neutral metadata, resume after a SIGKILL in the middle of a chunk,
restart on changed settings but not on changed run lengths, and the layered initial orders.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from analysis.reading.reader import read_frames
from lammps_inputs.engine import DEMEngine, read_dump_steps
from lammps_inputs.run import LammpsError

#: The engine-neutral metadata keys of the loop's contract (granseg.engine.METADATA_KEYS).
METADATA_KEYS = (
    "engine",
    "parameters",
    "seed",
    "length_unit",
    "length_scale",
    "velocity_scale",
    "time_unit",
    "z_origin",
    "masses",
    "analysis_start",
    "time",
    "n_frames",
    "frame_times",
    "initial_order",
    "versions",
    "details",
)

SETTINGS = {
    "seed": 9,
    "n1": 60,
    "n2": 60,
    "radius_ratio": 1.0,
    "density_ratio": 0.5,
    "beta_deg": 24.0,
    "model": "hooke",
    "k_n": 1.0e4,
    "e": 0.7,
    "mu": 0.5,
    "kt_ratio": 0.8,
    "limit_damping": True,
    "v_ref": None,
    "lx": 5.0,
    "ly": 5.0,
    "kick_angle": 30.0,
    "t_settle": 0.5,
    "t_kick": 0.5,
    "t_flow": 1.0,
    "t_production": 1.0,
    "dump_interval": 0.25,
    "sample_interval": 0.05,
    "restart_interval": 0.5,
    "steps_per_contact": 25.0,
    "mpi_ranks": 1,
    "omp_threads": 1,
    "base_diameter": None,
    "initial_order": "mixed",
    "convergence": {"chunk": 1.0},
}


def chunk_steps(path: Path) -> list[int]:
    steps, remaining = [], 0
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            continue
        if remaining == 0:
            steps.append(int(line.split()[0]))
            remaining = int(line.split()[1])
        else:
            remaining -= 1
    return steps


def test_two_chunks_continue_one_run(tmp_path):
    eng = DEMEngine.open(SETTINGS, tmp_path)
    assert eng.time() == 0.0
    eng.advance(1.2)
    t1 = eng.time()
    assert 1.2 <= t1 < 1.2 + SETTINGS["dump_interval"]
    eng.advance(2.0)
    assert eng.time() >= 2.0
    assert eng.runs[1]["resumed_from"].endswith("restart.end")
    assert eng.runs[1]["restart_step"] * eng.dt == pytest.approx(t1)
    eng.advance(1.0)  # reached: no run
    assert len(eng.runs) == 2
    meta = eng.finalize()
    assert tuple(meta) == METADATA_KEYS
    # frames every block from the release at t = 0, each once, across both chunks
    steps = read_dump_steps(eng.frames_path)
    assert steps == list(range(0, eng._step + 1, eng.block))
    assert meta["frame_times"] == pytest.approx([s * eng.dt for s in steps])
    assert meta["n_frames"] == len(steps)
    # chunk blocks: every block once (the first one a full block after t = 0)
    assert chunk_steps(eng.chunk_paths[0]) == list(range(eng.block, eng._step + 1, eng.block))
    # the neutral values: lengths in d (R1 = d/2), the kick's end, masses m2 = rho R^3
    assert (meta["length_unit"], meta["length_scale"]) == ("d", 2.0)
    assert meta["velocity_scale"] == pytest.approx(np.sqrt(2.0))
    assert meta["analysis_start"] == pytest.approx(
        (eng.params["steps_settle"] + eng.params["steps_kick"]) * eng.dt
    )
    assert meta["masses"] == {"1": 1.0, "2": 0.5}
    assert meta["z_origin"] == 1.0  # d = 1 base beads of a pile cut at 1 d
    assert "convergence" not in meta["parameters"] and "t_flow" not in meta["parameters"]
    inserted = meta["details"]["inserted"]
    assert (inserted["n1"], inserted["n2"]) == (60, 60) and inserted["base"] > 0
    assert meta["versions"]["lammps"] != "unknown"
    # reopening resumes at the reached time; a new run length or budget does not restart
    again = DEMEngine.open({**SETTINGS, "t_flow": 50.0, "convergence": {"chunk": 9.0}}, tmp_path)
    assert again.time() == pytest.approx(eng.time())


def test_changed_settings_start_afresh(tmp_path):
    eng = DEMEngine.open(SETTINGS, tmp_path)
    eng.advance(0.5)
    with pytest.warns(RuntimeWarning, match="settings changed"):
        fresh = DEMEngine.open({**SETTINGS, "mu": 0.4}, tmp_path)
    assert fresh.time() == 0.0
    fresh.advance(0.5)
    assert fresh.runs[0]["resumed_from"] is None
    assert read_dump_steps(fresh.frames_path)[0] == 0  # the old frames were removed


def _lmp_pids(marker: str) -> list[int]:
    pids = []
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
            except OSError:
                continue
            if marker in cmd:
                pids.append(int(pid))
    return pids


def test_killed_chunk_resumes_from_the_last_restart(tmp_path):
    eng = DEMEngine.open({**SETTINGS, "restart_interval": 0.25}, tmp_path)
    failure = {}

    def run():
        try:
            eng.advance(8.0)
        except LammpsError as exc:
            failure["exc"] = exc

    worker = threading.Thread(target=run)
    worker.start()
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and worker.is_alive():
        if eng.frames_path.exists() and len(read_dump_steps(eng.frames_path)) >= 12:
            break
        time.sleep(0.05)
    pids = _lmp_pids(str(eng.input_path))
    assert pids, "the chunk finished before it could be killed; lengthen it"
    os.killpg(os.getpgid(pids[0]), signal.SIGKILL)
    worker.join(60)
    assert "exc" in failure
    # reopening cuts the frames written after the newest restart file
    again = DEMEngine.open({**SETTINGS, "restart_interval": 0.25}, tmp_path)
    assert 0 < again.time() < 8.0
    assert read_dump_steps(again.frames_path)[-1] == again._step
    again.advance(8.0)
    steps = read_dump_steps(again.frames_path)
    assert steps == list(range(0, again._step + 1, again.block))  # each frame once
    blocks = chunk_steps(again.chunk_paths[1])
    assert blocks == list(range(again.block, again._step + 1, again.block))
    again.finalize()


@pytest.mark.parametrize(("order", "sign"), [("sorted", -1), ("reverse", +1)])
def test_layered_starts(tmp_path, order, sign):
    # sorted: species 1 in the lower layer, so its mean height is below species 2's; reverse:
    # above. The layers are about 2.4 d thick each (60 spheres at 0.4/d^3 on 25 d^2).
    eng = DEMEngine.open({**SETTINGS, "initial_order": order}, tmp_path)
    eng.advance(0.25)
    first = next(iter(read_frames(eng.frames_path)))
    z1 = first.pos[first.types == 1, 2].mean()
    z2 = first.pos[first.types == 2, 2].mean()
    assert sign * (z1 - z2) > 2.0
    assert eng.metadata()["initial_order"] == order


def test_unknown_initial_order_names_the_setting(tmp_path):
    with pytest.raises(ValueError, match="initial_order"):
        DEMEngine.open({**SETTINGS, "initial_order": "striped"}, tmp_path)
