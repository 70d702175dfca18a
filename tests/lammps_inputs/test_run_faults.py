"""Faults around a LAMMPS run: dumps cut anywhere, silent deaths, a missing ``lmp``, restart
files from other settings and forced reruns (lammps_inputs.run), with a stand-in ``lmp``."""

from __future__ import annotations

import json
import stat
from pathlib import Path

import numpy as np
import pytest

from granseg.frames import Frame, write_frame
from lammps_inputs.run import RUN_STATE, LammpsError, _truncate_dump, run_fingerprint, run_lammps

HEADER = "# @log_file: log.lammps\n# @restart_files: restart.a\n# @dump_files: prod.dump\n"


def _dump_text(steps, n=4) -> str:
    import io

    buf = io.StringIO()
    for s in steps:
        write_frame(
            buf,
            Frame(
                step=s,
                box=np.array([[0, 5.0], [0, 5.0], [0, 9.0]]),
                ids=np.arange(1, n + 1),
                types=np.ones(n, dtype=int),
                radius=np.full(n, 0.5),
                pos=np.full((n, 3), 1.25),
            ),
        )
    return buf.getvalue()


def test_truncate_dump_cuts_at_a_frame_boundary_wherever_the_file_ends(tmp_path):
    text = _dump_text([10, 20, 30]).encode()
    frame_len = len(text) // 3
    path = tmp_path / "prod.dump"
    # a kill after any byte of the second frame's header ("ITEM: TIMESTEP" and its step
    # included), then every 5th byte and either side of each frame boundary
    cuts = set(range(frame_len, frame_len + 60)) | set(range(0, len(text) + 1, 5))
    cuts |= {k * frame_len + d for k in range(4) for d in (-1, 0, 1)} - {-1, len(text) + 1}
    for cut in sorted(cuts):
        for step in (20, 30):
            path.write_bytes(text[:cut])
            _truncate_dump(path, step)
            whole = min(cut // frame_len, step // 10)
            assert path.read_bytes() == text[: whole * frame_len], (cut, step)


def _fake_lmp(tmp_path: Path, run_body: str) -> Path:
    """An executable answering ``-restart2info`` with step 100 and running ``run_body``."""
    exe = tmp_path / "fake_lmp"
    exe.write_text(
        "#!/bin/sh\n"
        'if [ "$1" = "-restart2info" ]; then\n'
        '  [ -s "$2" ] && echo "Current timestep number = 100" && exit 0\n'
        "  exit 1\n"
        "fi\n"
        'echo "$@" >> args.txt\n'
        f"{run_body}\n"
    )
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    return exe


def _setup(tmp_path: Path, run_body: str = 'echo "step done" >> log.lammps'):
    inp = tmp_path / "in.test"
    inp.write_text(HEADER + "units lj\n")
    return inp, _fake_lmp(tmp_path, run_body)


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ('echo "Step 5 running" >> log.lammps\nkill -KILL $$', "killed by signal SIGKILL"),
        ("exit 231", "without an ERROR line: exit 231; log"),
        ("exit 137", "exit 137 (128 + 9: a child killed by SIGKILL?)"),
        ("exit 3", "exit 3; log"),
    ],
    ids=["sigkill", "exit-231", "exit-137", "exit-3"],
)
def test_a_silent_death_reports_signal_log_and_last_lines(tmp_path, body, expected):
    inp, exe = _setup(tmp_path, body)
    with pytest.raises(LammpsError) as info:
        run_lammps(inp, tmp_path / "log.lammps", workdir=tmp_path, lmp=str(exe))
    message = str(info.value)
    assert expected in message and str(tmp_path / "log.lammps") in message
    if "Step 5" in body:
        assert "last lines of the log:\nStep 5 running" in message
    else:
        assert "the log is empty" in message


def test_missing_lmp_deletes_nothing(tmp_path):
    inp, _ = _setup(tmp_path)
    for name in ("log.lammps", "prod.dump"):
        (tmp_path / name).write_text("old\n")
    with pytest.raises(FileNotFoundError, match="not found"):
        run_lammps(inp, tmp_path / "log.lammps", workdir=tmp_path, lmp="no_such_lmp_here")
    assert (tmp_path / "log.lammps").read_text() == "old\n"
    assert (tmp_path / "prod.dump").read_text() == "old\n"


def _args(tmp_path: Path) -> str:
    return (tmp_path / "args.txt").read_text().splitlines()[-1]


@pytest.mark.parametrize(
    ("state", "resumes", "reason"),
    [
        ({"completed": False}, True, None),
        ({"completed": True}, False, "previous run finished"),
        ({"completed": False, "input_sha256": "0" * 64}, False, "fingerprint differs"),
        (None, False, "fingerprint differs"),
    ],
    ids=["killed-same-settings", "finished-forcerun", "other-settings", "no-fingerprint"],
)
def test_restart_files_are_used_only_by_the_run_that_wrote_them(tmp_path, state, resumes, reason):
    inp, exe = _setup(tmp_path)
    (tmp_path / "restart.a").write_text("binary restart\n")
    (tmp_path / "prod.dump").write_text(_dump_text([50, 100, 150]))
    if state is not None:
        fp = run_fingerprint(inp)
        if "input_sha256" in state:
            fp["input_sha256"] = state.pop("input_sha256")
        (tmp_path / RUN_STATE).write_text(json.dumps({"fingerprint": fp, **state}))
    result = run_lammps(inp, tmp_path / "log.lammps", workdir=tmp_path, lmp=str(exe))
    assert ("-var resume 1" in _args(tmp_path)) is resumes
    assert (result["resumed_from"] is not None) is resumes
    dump = tmp_path / "prod.dump"
    if resumes:
        assert dump.read_text() == _dump_text([50, 100])  # the frame after the restart is cut
    else:
        assert reason in result["fresh_start_reason"]
        assert not dump.exists() and not (tmp_path / "restart.a").exists()
        assert "starting fresh" in (tmp_path / "log.lammps").read_text()
    saved = json.loads((tmp_path / RUN_STATE).read_text())
    assert saved == {"fingerprint": run_fingerprint(inp), "completed": True}


def test_a_failed_run_leaves_its_restarts_usable(tmp_path):
    inp, exe = _setup(tmp_path, "exit 1")
    with pytest.raises(LammpsError):
        run_lammps(inp, tmp_path / "log.lammps", workdir=tmp_path, lmp=str(exe))
    state = json.loads((tmp_path / RUN_STATE).read_text())
    assert state == {"fingerprint": run_fingerprint(inp), "completed": False}


def test_truncate_chunks_cuts_later_blocks_and_leaves_a_complete_file_untouched(tmp_path):
    from lammps_inputs.run import _truncate_chunks

    header = "# Chunk-averaged data\n# Timestep Number-of-chunks Total-count\n"
    blocks = "".join(f"{s} 2 10\n  1 0.5 3\n  2 1.5 7\n" for s in (100, 200, 300))
    path = tmp_path / "chunks.txt"
    path.write_text(header + blocks)
    _truncate_chunks(path, 200)
    kept = header + "".join(f"{s} 2 10\n  1 0.5 3\n  2 1.5 7\n" for s in (100, 200))
    assert path.read_text() == kept
    before = path.stat().st_mtime_ns, path.stat().st_ino
    _truncate_chunks(path, 200)  # nothing to cut: the file is not rewritten
    assert (path.stat().st_mtime_ns, path.stat().st_ino) == before
    path.write_text(kept + "300 2 10\n  1 0.5")  # killed in the middle of a line
    _truncate_chunks(path, 10**9)
    assert path.read_text() == kept + "300 2 10\n"


def test_restart_step_asks_lammps_once_per_version_of_a_file(tmp_path, monkeypatch):
    import subprocess as sp

    import lammps_inputs.run as run

    calls = []

    def fake_run(cmd, **kwargs):
        calls.append(cmd)
        step = Path(cmd[2]).read_text().strip()
        return sp.CompletedProcess(cmd, 0, f"Current timestep number = {step}\n", "")

    monkeypatch.setattr(run.subprocess, "run", fake_run)
    monkeypatch.setattr(run, "find_lmp", lambda lmp="lmp": "lmp")
    run._restart_step_of.cache_clear()
    path = tmp_path / "restart.a"
    path.write_text("1000")
    assert run.restart_step(path) == 1000 and run.restart_step(path) == 1000
    assert len(calls) == 1
    path.write_text("20000")  # rewritten: another size, another answer
    assert run.restart_step(path) == 20000 and len(calls) == 2
    assert run.restart_step(tmp_path / "missing") is None and len(calls) == 2
