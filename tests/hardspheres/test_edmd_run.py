"""Tests of the EDMD chute driver hardspheres.edmd.run_edmd: output format, metadata,
reproducibility from the seed, and kill/resume from a checkpoint."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hardspheres.edmd as edmd
from hardspheres.edmd import run_edmd

PARAMS = dict(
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
    progress=False,
    base_jitter=0.5,
)


def _read_frames(path):
    """Minimal dump-text parser: list of (step, ndarray[N, 9])."""
    lines = path.read_text().splitlines()
    out = []
    i = 0
    while i < len(lines):
        assert lines[i] == "ITEM: TIMESTEP"
        step = int(lines[i + 1])
        n = int(lines[i + 3])
        assert lines[i + 8].startswith("ITEM: ATOMS id type radius x y z vx vy vz")
        data = np.loadtxt(lines[i + 9 : i + 9 + n])
        out.append((step, data))
        i += 9 + n
    return out


def test_run_edmd_outputs(tmp_path):
    f = tmp_path / "frames.dump"
    m = tmp_path / "meta.json"
    meta = run_edmd(f, m, **PARAMS)
    frames = _read_frames(f)
    # production 3.0 / 0.25 = 12 frames, plus the one at the end of equilibration
    assert len(frames) == 13 == meta["frames"]["n"]
    steps = [s for s, _ in frames]
    assert steps == sorted(steps) and steps[-1] == meta["collisions_total"]
    for _, d in frames:
        assert d.shape == (80, 9)
        np.testing.assert_array_equal(d[:, 0], np.arange(1, 81))
        assert set(np.unique(d[:, 1])) == {1.0, 2.0}
        assert np.all(d[:, 3:5] >= 0) and np.all(d[:, 3:5] < 12.0)
        # nobody below the floor (10 significant digits in the file)
        assert np.all(d[:, 5] >= meta["floor_z"] + d[:, 2] - 1e-8)
    assert not (tmp_path / "frames.dump.partial").exists()
    assert not (tmp_path / "frames.dump.ckpt").exists()
    on_disk = json.loads(m.read_text())
    assert on_disk["seed"] == 5 and on_disk["events"]["pair"] > 0
    assert on_disk["overlap_checks"]["at_end"]["n_overlaps"] == 0
    assert len(on_disk["base_beads"]["positions"]) > 50
    assert len(on_disk["timeseries"]["t"]) == 16  # every frame interval from t = 0.25
    assert "stationary" in on_disk["stationarity"]


def test_same_seed_same_output_other_seed_differs(tmp_path):
    a = tmp_path / "a"
    b = tmp_path / "b"
    c = tmp_path / "c"
    run_edmd(a / "f.dump", a / "m.json", **PARAMS)
    run_edmd(b / "f.dump", b / "m.json", **PARAMS)
    run_edmd(c / "f.dump", c / "m.json", **{**PARAMS, "seed": 6})
    # deterministic engine: identical bytes for the same seed (the issue asks for it)
    assert (a / "f.dump").read_bytes() == (b / "f.dump").read_bytes()
    assert (a / "f.dump").read_bytes() != (c / "f.dump").read_bytes()


@pytest.mark.parametrize("kick", [{}, {"kick_angle": 40.0, "kick_time": 0.5}])
def test_killed_run_resumes_byte_identical(tmp_path, monkeypatch, kick):
    params = {**PARAMS, **kick}
    ref = tmp_path / "ref"
    run_edmd(ref / "f.dump", ref / "m.json", **params)

    run = tmp_path / "run"
    real_append = edmd._append_frame
    calls = {"n": 0}

    def dying_append(fh, text):
        calls["n"] += 1
        if calls["n"] == 8:
            # simulate a kill in the middle of writing a frame, after some checkpoints
            fh.write(text.encode()[: len(text) // 3])
            fh.flush()
            raise KeyboardInterrupt("killed")
        real_append(fh, text)

    monkeypatch.setattr(edmd, "_append_frame", dying_append)
    with pytest.raises(KeyboardInterrupt):
        run_edmd(run / "f.dump", run / "m.json", **params)
    assert (run / "f.dump.ckpt").exists() and (run / "f.dump.partial").exists()
    assert not (run / "f.dump").exists()
    monkeypatch.setattr(edmd, "_append_frame", real_append)
    meta = run_edmd(run / "f.dump", run / "m.json", **params)
    assert meta["resumed_from_time"] is not None and meta["resumed_from_time"] > 1.0
    # the continuation is exact: byte-identical frames and identical event counts
    assert (run / "f.dump").read_bytes() == (ref / "f.dump").read_bytes()
    ref_meta = json.loads((ref / "m.json").read_text())
    assert meta["events"] == ref_meta["events"]
    assert meta["timeseries"] == ref_meta["timeseries"]


def test_checkpoint_with_other_params_is_ignored(tmp_path, monkeypatch):
    d = tmp_path
    calls = {"n": 0}
    real_append = edmd._append_frame

    def dying_append(fh, text):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt("killed")
        real_append(fh, text)

    monkeypatch.setattr(edmd, "_append_frame", dying_append)
    with pytest.raises(KeyboardInterrupt):
        run_edmd(d / "f.dump", d / "m.json", **PARAMS)
    monkeypatch.setattr(edmd, "_append_frame", real_append)
    with pytest.warns(RuntimeWarning, match="parameters differ"):
        meta = run_edmd(d / "f.dump", d / "m.json", **{**PARAMS, "restitution": 0.8})
    assert meta["resumed_from_time"] is None


def test_kick_accelerates_then_the_flow_runs_at_beta(tmp_path):
    # 1 time unit at 45 degrees, then 25: faster at the end of the kick than the same start
    # at 25 degrees, and the recorded gravity is that of beta_deg
    plain = run_edmd(tmp_path / "a.dump", tmp_path / "a.json", **PARAMS)
    kicked = run_edmd(
        tmp_path / "b.dump", tmp_path / "b.json", **{**PARAMS, "kick_angle": 45.0, "kick_time": 1.0}
    )
    i = plain["timeseries"]["t"].index(1.0)
    assert kicked["timeseries"]["ux"][i] > plain["timeseries"]["ux"][i] + 0.5 * (
        np.sin(np.radians(45.0)) - np.sin(np.radians(25.0))
    )
    np.testing.assert_allclose(kicked["gravity"], plain["gravity"], rtol=0, atol=1e-15)
    assert kicked["parameters"]["kick_angle"] == 45.0


def test_invalid_parameters_are_rejected(tmp_path):
    with pytest.raises(ValueError):
        run_edmd(tmp_path / "f", tmp_path / "m", **{**PARAMS, "base_layout": "cobbles"})
    with pytest.raises(ValueError):
        run_edmd(tmp_path / "f", tmp_path / "m", **{**PARAMS, "restitution": 1.2})
    with pytest.raises(ValueError):
        run_edmd(tmp_path / "f", tmp_path / "m", **{**PARAMS, "frame_interval": 10.0})
    with pytest.raises(ValueError, match="kick_time"):
        run_edmd(tmp_path / "f", tmp_path / "m", **{**PARAMS, "kick_angle": 30.0, "kick_time": 5.0})


def test_chunked_run_is_the_same_trajectory():
    # run_edmd advances in chunks of collisions (collapse guard); stopping the event loop
    # between two events must not change a single bit of the trajectory
    kw = dict(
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
        seed=5,
        base_jitter=0.5,
    )
    a = edmd.chute_system(**kw)
    b = edmd.chute_system(**kw)
    na = a.run(t_stop=3.0)
    nb = 0
    while True:
        c = b.run(n_events=97, t_stop=3.0)
        nb += c
        assert b.time <= 3.0
        if c < 97:
            break
    assert na == nb > 500
    assert a.time == b.time == 3.0
    a.synchronize()
    b.synchronize()
    np.testing.assert_array_equal(a.pos, b.pos)
    np.testing.assert_array_equal(a.vel, b.vel)


def test_jammed_bed_stops_the_run_early(tmp_path):
    # no down-slope gravity: the inelastic bed settles and comes to rest on the base; the run
    # must stop with ChuteStopped long before its 400 time units, keeping its checkpoint
    f = tmp_path / "frames.dump"
    m = tmp_path / "meta.json"
    params = {
        **PARAMS,
        "beta_deg": 0.0,
        "equilibration_time": 300.0,
        "production_time": 100.0,
        "frame_interval": 1.0,
        "checkpoint_interval": 5.0,
        "jam_samples": 5,
    }
    with pytest.raises(edmd.ChuteStopped, match="beta_deg") as err:
        run_edmd(f, m, **params)
    assert err.value.reason in ("jammed", "collapse")
    assert err.value.time < 300.0
    assert not m.exists() and not f.exists()
    assert (tmp_path / "frames.dump.ckpt").exists()


def test_flowing_bed_is_not_called_jammed(tmp_path):
    # the same bed at 25 degrees flows: a jam threshold far above nothing it reaches
    meta = run_edmd(
        tmp_path / "f.dump",
        tmp_path / "m.json",
        **{**PARAMS, "jam_samples": 3, "jam_temperature": 1e-3},
    )
    assert min(meta["timeseries"]["T"]) > 1e-2


def test_collapse_guard_names_the_rate():
    # a dense elastic box collides ~4 times per particle per unit time: a limit of 1 must
    # trip the guard after the first chunk of 200 N collisions, and a limit of 1e3 must not
    box = edmd.EDMDSystem.random_box(200, 0.7, seed=1)
    with pytest.raises(edmd.ChuteStopped, match="collisions per particle") as err:
        edmd._advance_guarded(box, 1e3, 1.0)
    assert err.value.reason == "collapse"
    assert box.n_collisions == 200 * 200
    box = edmd.EDMDSystem.random_box(200, 0.7, seed=1)
    n = edmd._advance_guarded(box, 100.0, 1e3)
    assert box.time == 100.0 and n > 200 * 200


def _total_energy(s):
    """Kinetic plus potential energy in the chute's gravity [m1 g R1]."""
    pos, vel = s.state_at_time()
    return float(np.sum(s.mass * (0.5 * np.sum(vel * vel, axis=1) - pos @ s.gravity)))


@pytest.mark.parametrize("e_lid", [1.0, 0.5])
def test_lid_restitution_is_the_only_dissipation(e_lid):
    # elastic spheres and base under a lid of restitution e_lid: the energy lost is exactly the
    # lid's share (1 - e_lid^2) m v_z^2 / 2 per lid collision, zero for an elastic lid
    kw = dict(
        n1=40,
        n2=40,
        radius_ratio=1.0,
        density_ratio=0.5,
        restitution=1.0,
        restitution_base=1.0,
        beta_deg=0.0,
        box_width=12.0,
        base_bead_radius=0.5,
        base_layout="square",
        lid_height=10.0,
        seed=5,
        tc=0.0,
        initial_temperature=4.0,
        restitution_lid=e_lid,
    )
    s = edmd.chute_system(**kw)
    np.testing.assert_array_equal(s.el, [e_lid, e_lid])
    e0 = _total_energy(s)
    s.run(t_stop=5.0)
    lost = float(s.fstats[edmd.K.F_ELOSS])
    assert s.event_counts()["lid"] > 50
    assert e0 - _total_energy(s) == pytest.approx(lost, rel=1e-6, abs=1e-8 * e0)
    if e_lid == 1.0:
        assert lost == 0.0
    else:
        assert lost > 0.01 * e0


def test_run_edmd_records_the_lid_restitution(tmp_path):
    meta = run_edmd(
        tmp_path / "f.dump",
        tmp_path / "m.json",
        **{**PARAMS, "lid_height": 10.0, "restitution_lid": 0.7},
    )
    assert meta["parameters"]["restitution_lid"] == [0.7, 0.7]
    with pytest.raises(ValueError, match="restitution_lid"):
        run_edmd(
            tmp_path / "g.dump",
            tmp_path / "n.json",
            **{**PARAMS, "lid_height": 10.0, "restitution_lid": 1.5},
        )
