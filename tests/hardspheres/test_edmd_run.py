"""Tests of the EDMD chute driver hardspheres.edmd.run_edmd: output format, metadata,
reproducibility from the seed, and kill/resume from a checkpoint."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hardspheres.edmd as edmd
from hardspheres.edmd import run_edmd

PARAMS = dict(n1=40, n2=40, radius_ratio=1.0, density_ratio=0.5, restitution=0.9,
              restitution_base=0.9, beta_deg=25.0, box_width=12.0, base_bead_radius=0.5,
              base_layout="random", lid_height=None, equilibration_time=1.0,
              production_time=3.0, frame_interval=0.25, checkpoint_interval=0.5, seed=5,
              progress=False, base_jitter=0.5)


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
        data = np.loadtxt(lines[i + 9:i + 9 + n])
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


def test_killed_run_resumes_byte_identical(tmp_path, monkeypatch):
    ref = tmp_path / "ref"
    run_edmd(ref / "f.dump", ref / "m.json", **PARAMS)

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
        run_edmd(run / "f.dump", run / "m.json", **PARAMS)
    assert (run / "f.dump.ckpt").exists() and (run / "f.dump.partial").exists()
    assert not (run / "f.dump").exists()
    monkeypatch.setattr(edmd, "_append_frame", real_append)
    meta = run_edmd(run / "f.dump", run / "m.json", **PARAMS)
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


def test_invalid_parameters_are_rejected(tmp_path):
    with pytest.raises(ValueError):
        run_edmd(tmp_path / "f", tmp_path / "m", **{**PARAMS, "base_layout": "cobbles"})
    with pytest.raises(ValueError):
        run_edmd(tmp_path / "f", tmp_path / "m", **{**PARAMS, "restitution": 1.2})
    with pytest.raises(ValueError):
        run_edmd(tmp_path / "f", tmp_path / "m", **{**PARAMS, "frame_interval": 10.0})
