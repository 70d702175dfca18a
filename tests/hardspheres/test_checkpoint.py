"""Atomic writes (granseg.io) and bit-exact checkpoint round trips (hardspheres.checkpoint)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from granseg import io as gio
from hardspheres import checkpoint as ck


def test_atomic_write_replaces_and_leaves_no_temporaries(tmp_path):
    p = tmp_path / "out.txt"
    gio.atomic_write_text(p, "old")
    gio.atomic_write_text(p, "new content")
    assert p.read_text() == "new content"
    # only the destination remains: the temporary file was renamed, not copied
    assert os.listdir(tmp_path) == ["out.txt"]


def test_atomic_write_failure_keeps_old_file(tmp_path, monkeypatch):
    p = tmp_path / "out.bin"
    gio.atomic_write_bytes(p, b"old")

    def boom(src, dst):
        raise OSError("simulated crash before rename")

    monkeypatch.setattr(gio.os, "replace", boom)
    with pytest.raises(OSError, match="simulated crash"):
        gio.atomic_write_bytes(p, b"new")
    # invariant of atomicity: the old content survives and no temporary is left behind
    assert p.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["out.bin"]


def test_atomic_write_json_converts_numpy(tmp_path):
    p = tmp_path / "meta.json"
    gio.atomic_write_json(p, {"a": np.float64(1.5), "b": np.arange(3), "c": np.int64(7)})
    assert json.loads(p.read_text()) == {"a": 1.5, "b": [0, 1, 2], "c": 7}


def test_atomic_savez_keeps_the_name_and_round_trips(tmp_path):
    p = tmp_path / "blocks.bin"  # numpy.savez given this name would write blocks.bin.npz
    gio.atomic_savez(p, a=np.arange(4.0), b=np.array([[1, 2]], dtype=np.int8))
    assert os.listdir(tmp_path) == ["blocks.bin"]
    with np.load(p) as npz:
        assert npz["a"].tolist() == [0.0, 1.0, 2.0, 3.0] and npz["b"].dtype == np.int8


def test_atomic_open_error_in_the_block_keeps_the_old_file(tmp_path):
    p = tmp_path / "table.csv"
    gio.atomic_write_text(p, "old\n")
    with pytest.raises(RuntimeError, match="render failed"):
        with gio.atomic_open(p, "w") as fh:
            fh.write("half a ta")
            raise RuntimeError("render failed")
    assert p.read_text() == "old\n" and os.listdir(tmp_path) == ["table.csv"]
    with pytest.raises(ValueError, match="mode"):
        with gio.atomic_open(p, "a"):
            pass


def test_atomic_copy_and_move(tmp_path):
    src, copy, moved = tmp_path / "f.partial", tmp_path / "copy.dump", tmp_path / "f.dump"
    src.write_bytes(b"frames\n" * 1000)
    gio.atomic_copy(src, copy)
    assert copy.read_bytes() == src.read_bytes()
    gio.atomic_move(src, moved)
    assert not src.exists() and moved.read_bytes() == copy.read_bytes()
    assert sorted(os.listdir(tmp_path)) == ["copy.dump", "f.dump"]


def test_provenance_is_the_engines_record():
    import platform

    import numba

    from hardspheres._run import versions

    rec = gio.provenance(packages=("numba",), extra={"lammps": "x"})
    assert list(rec) == ["granseg", "numpy", "numba", "python", "lammps", "git"]
    assert rec["numpy"] == np.__version__ and rec["numba"] == numba.__version__
    assert rec["python"] == platform.python_version() and rec["granseg"] != "unknown"
    assert versions() == {k: v for k, v in rec.items() if k != "lammps"}
    assert gio.provenance(packages=("no-such-distribution",))["no-such-distribution"] == "unknown"


def test_checkpoint_round_trip_is_bit_exact(tmp_path):
    rng = np.random.default_rng(12345)
    rng.random(17)  # advance so the state is not the seed's
    pos = rng.random((50, 3)) * 1e3
    state = {
        "pos": pos,
        "species": rng.integers(0, 2, 50).astype(np.int8),
        "delta": np.array([0.1, 0.2]),
        "sweep": np.int64(1234),
        "tag": "mc",
        "rng_state": rng.bit_generator.state,
        "stats": {"accepted": [1, 2], "ratio": 0.25},
    }
    p = tmp_path / "run.ckpt"
    ck.save_checkpoint(p, state)
    out = ck.load_checkpoint(p)
    # arrays must come back with identical bits, dtype and shape (resume reproducibility)
    for key in ("pos", "species", "delta"):
        assert out[key].dtype == state[key].dtype
        assert np.array_equal(out[key], state[key])
        assert out[key].tobytes() == state[key].tobytes()
    assert out["sweep"] == 1234 and out["tag"] == "mc"
    assert out["stats"] == {"accepted": [1, 2], "ratio": 0.25}
    # the restored RNG state (128-bit integers inside) continues the exact same stream
    rng2 = np.random.default_rng()
    rng2.bit_generator.state = out["rng_state"]
    assert np.array_equal(rng2.random(10), rng.random(10))


def test_load_missing_and_corrupt(tmp_path):
    assert ck.load_checkpoint(tmp_path / "none.ckpt") is None
    bad = tmp_path / "bad.ckpt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.warns(RuntimeWarning, match="unreadable checkpoint"):
        assert ck.load_checkpoint(bad) is None


def test_save_rejects_unstorable(tmp_path):
    with pytest.raises(TypeError):
        ck.save_checkpoint(tmp_path / "x.ckpt", {"f": object()})
    with pytest.raises(TypeError):
        ck.save_checkpoint(tmp_path / "x.ckpt", {1: 2})
    assert not (tmp_path / "x.ckpt").exists()
