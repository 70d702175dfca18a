"""The MC and EDMD engines meet the engine contract (granseg.engine.Engine): time advances to the
requested value, frames are appended chunk by chunk, a reopened engine continues exactly where
the last checkpoint left it, metadata keys are the same for every engine, and initial_order puts
the species where it says."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.observables.frame import FrameObservables
from analysis.reading.reader import read_frames
from granseg.converge import Budget, run_until_converged
from granseg.engine import METADATA_KEYS, Engine, check_metadata, open_engine

MC = dict(
    n1=30,
    n2=30,
    radius_ratio=0.6,
    density_ratio=2.0,
    temperature=1.0,
    box_width=10.0,
    lid_height=30.0,
    equilibration_sweeps=100,
    production_sweeps=200,
    frame_interval=20,
    checkpoint_interval=50,
    swap_fraction=0.2,
    target_acceptance=0.4,
    seed=11,
    convergence={"chunk": 100},
)
EDMD = dict(
    n1=40,
    n2=40,
    radius_ratio=1.0,
    density_ratio=0.5,
    restitution=0.9,
    restitution_base=0.9,
    beta_deg=25.0,
    box_width=12.0,
    base_bead_radius=0.5,
    base_layout="random",
    lid_height=None,
    equilibration_time=1.0,
    production_time=3.0,
    frame_interval=0.25,
    checkpoint_interval=0.5,
    seed=5,
    base_jitter=0.5,
    kick_angle=30.0,
    kick_time=0.5,
)
CASES = {"mc": (MC, [150, 260, 400]), "edmd": (EDMD, [1.0, 1.75, 2.5])}


@pytest.mark.parametrize("name", ["mc", "edmd"])
def test_engine_contract(tmp_path, name):
    settings, (t1, t2, t3) = CASES[name]
    eng = open_engine(name, settings, tmp_path / "a")
    assert isinstance(eng, Engine) and eng.name == name and eng.time() == 0.0
    eng.advance(t1)
    assert eng.time() == t1
    first = eng.frames_path.read_bytes()
    eng.advance(t2)
    assert eng.time() == t2
    grown = eng.frames_path.read_bytes()
    assert len(grown) > len(first) and grown.startswith(first)  # appended, not rewritten
    meta = eng.metadata()
    check_metadata(meta)
    frames = list(read_frames(eng.frames_path))
    assert len(frames) == meta["n_frames"] == len(meta["frame_times"])
    assert meta["frame_times"] == sorted(meta["frame_times"])
    assert meta["analysis_start"] <= meta["frame_times"][0] + 1e-12 or name == "edmd"
    assert meta["frame_times"][-1] <= t2 + 1e-9 and meta["time"] == t2
    # reopened: continues from the checkpoint at t2; the result equals one straight run to t3
    again = open_engine(name, settings, tmp_path / "a")
    assert again.time() == t2
    again.advance(t3)
    straight = open_engine(name, settings, tmp_path / "b")
    straight.advance(t3)
    assert again.frames_path.read_bytes() == straight.frames_path.read_bytes()
    assert again.finalize()["frame_times"] == straight.finalize()["frame_times"]


def test_metadata_keys_are_the_same_for_every_engine(tmp_path):
    keys = set()
    for name, (settings, times) in CASES.items():
        eng = open_engine(name, settings, tmp_path / name)
        eng.advance(times[0])
        meta = eng.metadata()
        keys.add(tuple(meta))
        assert meta["engine"] == name and meta["seed"] == settings["seed"]
        assert meta["initial_order"] == "mixed" and meta["z_origin"] == 0.0
    assert keys == {METADATA_KEYS}


def test_edmd_frames_start_at_the_end_of_the_kick(tmp_path):
    eng = open_engine("edmd", EDMD, tmp_path)
    eng.advance(1.5)
    meta = eng.metadata()
    assert meta["frame_times"][0] == pytest.approx(0.5)  # kick_time
    assert meta["details"]["kick_time"] == 0.5
    assert meta["analysis_start"] == 1.0  # equilibration_time: the minimum discard


@pytest.mark.parametrize("name", ["mc", "edmd"])
def test_initial_order_sorts_the_species(tmp_path, name):
    settings, _ = CASES[name]
    gap = {}
    for order in ("sorted", "reverse", "mixed"):
        eng = open_engine(name, {**settings, "initial_order": order}, tmp_path / order)
        pos, species = (
            eng.pos if name == "mc" else eng.sys.pos,
            eng.species if name == "mc" else eng.sys.species,
        )
        z = pos[:, 2]
        gap[order] = z[species == 0].mean() - z[species == 1].mean()
        if order != "mixed":
            low, high = (0, 1) if order == "sorted" else (1, 0)
            assert z[species == low].max() <= z[species == high].min() + 1e-12
        assert eng.metadata()["initial_order"] == order
    assert gap["sorted"] < 0 < gap["reverse"]
    assert abs(gap["mixed"]) < gap["reverse"]
    with pytest.raises(ValueError, match="initial_order"):
        open_engine(name, {**settings, "initial_order": "upside"}, tmp_path / "bad")


class _Never:
    converged, t_start, needed_time = False, None, None

    def to_dict(self):
        return {"converged": False}


def test_loop_on_the_mc_engine_stops_at_its_budget(tmp_path):
    eng = open_engine("mc", MC, tmp_path)
    seen = []

    def gate(t, obs):
        seen.append((len(t), float(np.asarray(obs["z_com"])[-1])))
        return _Never()

    def observables(engine):
        if not engine.metadata()["frame_times"]:
            return np.array([]), None
        frames = list(read_frames(engine.frames_path))
        z = [f.pos[:, 2].mean() for f in frames]
        return np.asarray(engine.metadata()["frame_times"]), {"z_com": np.asarray(z)}

    rec = run_until_converged(
        eng,
        gate=gate,
        observables=observables,
        budget=Budget(100, 0, 300, 1e6),
        output_path=tmp_path / "simulation.json",
    )
    c = rec["convergence"]
    assert c["converged"] is False and c["reason"] == "max_time" and c["time"] == 300
    # frames every 20 sweeps after the 100 of tuning: none after the first chunk (the gate is
    # not asked), then 5 and 10
    assert [n for n, _ in seen] == [5, 10]
    assert [h["gate_converged"] for h in c["history"]] == [False] * 3
    check_metadata({k: v for k, v in rec.items() if k != "convergence"})


def test_loop_with_the_real_gate_on_a_short_mc_run(tmp_path):
    steady = pytest.importorskip("analysis.convergence.gate")
    if not hasattr(steady, "assess_convergence"):
        pytest.skip("analysis.convergence.gate.assess_convergence is not on this branch yet")
    eng = open_engine("mc", MC, tmp_path)
    rec = run_until_converged(
        eng,
        gate=steady.assess_convergence,
        observables=FrameObservables(),
        budget=Budget(200, 0, 400, 1e6),
        gate_kwargs={"t_min": float(MC["equilibration_sweeps"])},
        output_path=tmp_path / "simulation.json",
    )
    c = rec["convergence"]
    # 15 frames of a 60-sphere sedimentation cannot hold 5 blocks of several tau: refused
    assert c["converged"] is False and c["reason"] == "max_time" and c["time"] == 400
    assert c["report"]["converged"] is False and c["report"]["reasons"]


def test_engines_write_the_frames_of_the_fixed_length_drivers(tmp_path):
    """The workflow's engines and run_mc/run_edmd are one trajectory: the MC frames are identical,
    the EDMD driver's frames (from equilibration_time) are the tail of the engine's (from the
    kick)."""
    from hardspheres.edmd import run_edmd
    from hardspheres.mc import run_mc

    mc = {k: v for k, v in MC.items() if k != "convergence"}
    run_mc(tmp_path / "mc.dump", tmp_path / "mc.json", progress=False, **mc)
    eng = open_engine("mc", MC, tmp_path / "mc")
    eng.advance(150)
    eng.advance(300)
    assert eng.frames_path.read_bytes() == (tmp_path / "mc.dump").read_bytes()
    run_edmd(
        tmp_path / "ed.dump",
        tmp_path / "ed.json",
        progress=False,
        **{**EDMD, "production_time": 1.5},
    )
    eng = open_engine("edmd", EDMD, tmp_path / "ed")
    eng.advance(2.5)
    tail = (tmp_path / "ed.dump").read_bytes()
    assert eng.frames_path.read_bytes().endswith(tail) and len(tail) > 0
    assert eng.frames_path.stat().st_size > len(tail)  # and the frames from the kick on


def test_a_chunk_off_the_engine_time_grid_is_refused_naming_the_setting(tmp_path):
    eng = open_engine("edmd", EDMD, tmp_path)  # samples every 0.25
    with pytest.raises(RuntimeError, match=r"stopped at t = 0\.25.*convergence\.chunk \(0\.3\)"):
        run_until_converged(
            eng,
            gate=lambda t, obs: _Never(),
            observables=lambda e: (np.array([]), None),
            budget=Budget(0.3, 0, 3.0, 1e6),
        )
