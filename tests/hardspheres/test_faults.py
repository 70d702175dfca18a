"""Fault injection for the Python engines: SIGKILL mid-run and mid-write, a full disk, corrupted
checkpoints and checkpoints of other code; each rerun gives the frames of an uninterrupted run.

The kills are real: the engine runs in a forked child that sends itself SIGKILL at a chosen
point (after a checkpoint, halfway through writing a frame, between writing a checkpoint's
temporary file and renaming it), so no ``finally`` or ``except`` of the engine runs.
"""

from __future__ import annotations

import errno
import multiprocessing
import os
import signal
import warnings

import numpy as np
import pytest

import hardspheres._run as chunked
import hardspheres.checkpoint as ck
import hardspheres.edmd as edmd
import hardspheres.mc as mc

MC = dict(
    n1=30,
    n2=30,
    radius_ratio=0.6,
    density_ratio=2.0,
    temperature=1.0,
    box_width=10.0,
    lid_height=30.0,
    equilibration_sweeps=100,
    production_sweeps=300,
    frame_interval=20,
    checkpoint_interval=50,
    swap_fraction=0.2,
    target_acceptance=0.4,
    seed=11,
    progress=False,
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
    base_layout="square",
    lid_height=None,
    equilibration_time=0.5,
    production_time=2.0,
    frame_interval=0.25,
    checkpoint_interval=0.5,
    seed=5,
    progress=False,
)
ENGINES = {"mc": (mc.run_mc, MC, mc.MCEngine), "edmd": (edmd.run_edmd, EDMD, edmd.EDMDEngine)}


def _paths(d):
    return d / "frames.dump", d / "meta.json"


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Frames of an uninterrupted run of each engine."""
    out = {}
    for name, (run, kw, _) in ENGINES.items():
        d = tmp_path_factory.mktemp(f"ref_{name}")
        run(*_paths(d), **kw)
        out[name] = (d / "frames.dump").read_bytes()
    return out


def _die():
    os.kill(os.getpid(), signal.SIGKILL)


def _child(engine: str, fault: str, d) -> None:
    run, kw, engine_cls = ENGINES[engine]
    count = {"n": 0}
    if fault == "after_checkpoint":
        real_save = chunked.save_checkpoint

        def save(path, state):
            real_save(path, state)
            count["n"] += 1
            if count["n"] == 3:
                _die()

        chunked.save_checkpoint = save
    elif fault == "mid_frame":
        real = engine_cls._append

        def write(fh, frame_or_text):
            count["n"] += 1
            if count["n"] == 9:
                import io

                if isinstance(frame_or_text, str):
                    text = frame_or_text
                else:
                    buf = io.StringIO()
                    real(buf, frame_or_text)
                    text = buf.getvalue()
                data = text.encode()[: len(text) // 2]
                fh.write(data if "b" in getattr(fh, "mode", "") else data.decode())
                fh.flush()
                _die()
            real(fh, frame_or_text)

        engine_cls._append = staticmethod(write)
    elif fault == "mid_checkpoint":
        real_replace = os.replace

        def replace(src, dst):
            if str(dst).endswith(".ckpt"):
                count["n"] += 1
                if count["n"] == 3:  # the temporary file is complete, the rename never happens
                    _die()
            real_replace(src, dst)

        ck.os.replace = replace
    run(*_paths(d), **kw)


def _killed(engine: str, fault: str, d) -> None:
    proc = multiprocessing.get_context("fork").Process(target=_child, args=(engine, fault, d))
    proc.start()
    proc.join(120)
    assert proc.exitcode == -signal.SIGKILL, "the child was not killed where it should be"
    assert (d / "frames.dump.ckpt").exists() and not (d / "frames.dump").exists()


@pytest.mark.parametrize("engine", ["mc", "edmd"])
@pytest.mark.parametrize("fault", ["after_checkpoint", "mid_frame", "mid_checkpoint"])
def test_sigkill_then_rerun_gives_the_uninterrupted_frames(tmp_path, reference, engine, fault):
    run, kw, _ = ENGINES[engine]
    _killed(engine, fault, tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checkpoint must be usable: no "ignoring" warning
        meta = run(*_paths(tmp_path), **kw)
    resumed = meta.get("resumed_from_sweep", meta.get("resumed_from_time"))
    assert resumed is not None and resumed > 0
    assert (tmp_path / "frames.dump").read_bytes() == reference[engine]
    assert not (tmp_path / "frames.dump.ckpt").exists()


@pytest.mark.parametrize("engine", ["mc", "edmd"])
@pytest.mark.parametrize("where", ["checkpoint", "frame"])
def test_disk_full_keeps_a_resumable_state(tmp_path, reference, engine, where, monkeypatch):
    run, kw, engine_cls = ENGINES[engine]
    count = {"n": 0}
    if where == "checkpoint":
        real_fsync = os.fsync

        def fsync(fd):
            if os.readlink(f"/proc/self/fd/{fd}").endswith(".tmp"):  # a checkpoint being written
                count["n"] += 1
                if count["n"] == 3:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            real_fsync(fd)

        monkeypatch.setattr(ck.os, "fsync", fsync)
        match = r"No space left on device \(while writing .*frames\.dump\.ckpt\)"
    else:
        real = engine_cls._append

        def write(fh, text):
            count["n"] += 1
            if count["n"] == 9:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            real(fh, text)

        monkeypatch.setattr(engine_cls, "_append", staticmethod(write))
        match = "No space left on device"
    with pytest.raises(OSError, match=match):
        run(*_paths(tmp_path), **kw)
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    assert leftovers == []  # no temporary file is left behind by a failed write
    monkeypatch.undo()  # space is back
    meta = run(*_paths(tmp_path), **kw)
    assert meta.get("resumed_from_sweep", meta.get("resumed_from_time")) is not None
    assert (tmp_path / "frames.dump").read_bytes() == reference[engine]


def _corrupt(path, how: str) -> None:
    data = path.read_bytes()
    if how == "garbage":
        path.write_bytes(np.random.default_rng(0).bytes(len(data)))
    elif how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif how == "empty":
        path.write_bytes(b"")


@pytest.mark.parametrize("engine", ["mc", "edmd"])
@pytest.mark.parametrize(
    "how", ["garbage", "truncated", "empty", "partial_too_short", "other_code"]
)
def test_a_bad_checkpoint_is_refused_and_the_run_starts_fresh(
    tmp_path, reference, engine, how, monkeypatch
):
    run, kw, _ = ENGINES[engine]
    _killed(engine, "after_checkpoint", tmp_path)
    ckpt = tmp_path / "frames.dump.ckpt"
    assert ck.load_checkpoint(ckpt)["__code__"] == ck.code_fingerprint(f"hardspheres.{engine}")
    if how == "partial_too_short":
        partial = tmp_path / "frames.dump.partial"
        partial.write_bytes(partial.read_bytes()[:10])
        match = "partial frames file .* is missing or too short"
    elif how == "other_code":
        monkeypatch.setattr(ck, "code_fingerprint", lambda kind: "0" * 64)
        match = "written by other source code"
    else:
        _corrupt(ckpt, how)
        match = "unreadable checkpoint"
    with pytest.warns(RuntimeWarning, match=match):
        meta = run(*_paths(tmp_path), **kw)
    assert meta.get("resumed_from_sweep", meta.get("resumed_from_time")) is None
    assert (tmp_path / "frames.dump").read_bytes() == reference[engine]


def test_figures_are_written_atomically(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    from analysis.report import atomic

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    png, csv = tmp_path / "f.png", tmp_path / "f.csv"
    atomic.atomic_figure_and_table(fig, png, pd.DataFrame({"a": [1.0]}), csv)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and csv.read_text() == "a\n1\n"
    old = png.read_bytes()

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(atomic.os, "fsync", full)
    ax.plot([0, 1], [1, 0])
    with pytest.raises(OSError, match=r"No space left on device \(while writing .*f\.png\)"):
        atomic.atomic_savefig(fig, png, dpi=50)
    plt.close(fig)
    assert png.read_bytes() == old  # the old figure survives whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.csv", "f.png"]
