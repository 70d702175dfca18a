"""Run LAMMPS on a rendered input, surface its errors, and resume from restart files.

:func:`run_lammps` starts the PyPI wheel's ``lmp`` (serial by default; OpenMP threads or
``mpirun -np N`` from the bundled MPICH on request) in its own process group, so a timeout
or an interrupt stops the wrapper *and* the real binary it forks (docs/theory.md §11). A LAMMPS
error (an ``ERROR`` line, lost atoms, bad syntax, a missing style, a non-zero exit) raises
:class:`LammpsError` with the LAMMPS message and the log path.

Resume mechanism
----------------
A rendered input declares the files it writes in header lines that start with ``# @``::

    # @log_file: log.lammps
    # @restart_files: restart.a restart.b
    # @dump_files: prod.dump
    # @chunk_files: chunks.1.txt chunks.2.txt

and appends to its log, dumps and chunk files. Before a run the runner looks for the
declared restart files, reads the timestep of each with ``lmp -restart2info`` (a file cut
short by a kill is rejected there) and picks the newest valid one. Then:

* **resume**: dump frames and chunk blocks after that step are cut from the files (LAMMPS
  writes both before the restart file of the same step, and the template's resumed dump
  starts one step later), a marker line goes into the log, and LAMMPS starts with
  ``-var resume 1 -var restart_file <file>``; the template jumps to its ``read_restart``
  branch and runs every stage ``upto`` its absolute end step, so the resumed run finishes
  where an uninterrupted one would.
* **fresh start** (no valid restart file): the declared log, dump and chunk files are
  removed first (they are appended to) and LAMMPS starts with ``-var resume 0``.

The run directory also holds ``.run_lammps.json``: the fingerprint of the run (SHA-256 of the
rendered input, which holds every setting, and the version of the ``lammps`` wheel) and whether
it finished. Restart files are used only by a run with the same fingerprint whose predecessor
did not finish (it was killed); otherwise they are deleted and the run starts fresh, with a
line in the log saying why, so a forced rerun (``snakemake --forcerun``) of a finished run
starts from scratch. Nothing is deleted before ``lmp`` (and ``mpirun``) are found. A run that
dies without an ERROR line is reported with its signal, its log path and the last lines.

Parallel runs
-------------
``pair_style granular`` (the Hooke model) has no OpenMP variant, so OpenMP threads
(``omp_threads > 1`` adds ``-sf omp -pk omp N``) only speed up ``gran/hertz/history``,
``nve/sphere`` and neighbour building. MPI ranks (``mpi_ranks > 1``) decompose the box in x
and y and pay off only with a few thousand spheres per rank; the ~1000-sphere chutes of the
paper run fastest serially.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from os import PathLike
from pathlib import Path
from typing import Any

from granseg.io import atomic_open, atomic_write_json

__all__ = [
    "LammpsError",
    "LammpsTimeout",
    "declared_files",
    "find_lmp",
    "latest_restart",
    "restart_step",
    "run_fingerprint",
    "run_lammps",
]

_log = logging.getLogger(__name__)
#: Fingerprint and completion of the last run, kept in the run directory next to the restarts.
RUN_STATE = ".run_lammps.json"
_DECL = re.compile(r"^#\s*@(\w+):\s*(.*?)\s*$")
_ERROR = re.compile(r"^(ERROR.*|.*\bLost atoms\b.*)$", re.MULTILINE)
_WARNING = re.compile(r"^WARNING.*$", re.MULTILINE)


class LammpsError(RuntimeError):
    """LAMMPS failed; ``message`` holds its ERROR lines, ``log_path`` the log."""

    def __init__(self, message: str, log_path: str | PathLike, returncode: int | None = None):
        self.message = message
        self.log_path = str(log_path)
        self.returncode = returncode
        super().__init__(f"LAMMPS failed (exit {returncode}): {message}\n  log: {self.log_path}")


class LammpsTimeout(LammpsError):
    """The run exceeded its timeout and was stopped by process group."""


def find_lmp(lmp: str = "lmp") -> str:
    """Path of the ``lmp`` executable, preferring the one next to this Python (the venv's)."""
    if os.sep in lmp:
        return lmp
    venv_bin = str(Path(sys.executable).parent)
    found = shutil.which(lmp, path=venv_bin + os.pathsep + os.environ.get("PATH", ""))
    if found is None:
        raise FileNotFoundError(
            f"LAMMPS executable {lmp!r} not found next to Python ({venv_bin}) or on PATH; "
            "install the project's dependencies (make setup installs the lammps wheel)"
        )
    return found


def declared_files(input_path: str | PathLike) -> dict[str, list[str]]:
    """The ``# @key: value ...`` declarations of a rendered input's header."""
    out: dict[str, list[str]] = {}
    with open(input_path) as fh:
        for line in fh:
            if not line.startswith("#"):
                if line.strip():
                    break
                continue
            m = _DECL.match(line)
            if m:
                out[m.group(1)] = m.group(2).split()
    return out


def restart_step(restart_path: str | PathLike, lmp: str = "lmp") -> int | None:
    """Timestep stored in a restart file, or None if LAMMPS cannot read it.

    Asks ``lmp -restart2info`` (about 0.5 s a call); the answer is remembered for the file's
    path, size and modification time, so the chunked run, which looks at the same restart
    files before and after every chunk, starts LAMMPS for this only when a file changed.
    """
    path = Path(restart_path)
    if not path.is_file():
        return None
    st = path.stat()
    try:
        return _restart_step_of(str(path.resolve()), st.st_size, st.st_mtime_ns, lmp)
    except subprocess.TimeoutExpired:  # not remembered: a slow machine may answer next time
        return None


@functools.lru_cache(maxsize=64)
def _restart_step_of(restart_path: str, size: int, mtime_ns: int, lmp: str) -> int | None:
    """:func:`restart_step` of one version of a file (``size`` and ``mtime_ns`` key the cache)."""
    proc = subprocess.run(
        [find_lmp(lmp), "-restart2info", restart_path, "-log", "none", "-nocite"],
        capture_output=True,
        text=True,
        timeout=120,
        start_new_session=True,
    )
    m = re.search(r"Current timestep number\s*=\s*(\d+)", proc.stdout)
    if proc.returncode != 0 or m is None:
        return None
    return int(m.group(1))


def latest_restart(
    restart_paths: list[str | PathLike], lmp: str = "lmp"
) -> tuple[Path, int] | None:
    """The readable restart file with the largest timestep, and that step (or None)."""
    best = None
    for p in restart_paths:
        step = restart_step(p, lmp)
        if step is not None and (best is None or step > best[1]):
            best = (Path(p), step)
    return best


def _truncate_dump(path: Path, step: int) -> None:
    """Keep the leading complete dump frames with TIMESTEP <= step; cut at a frame boundary.

    A frame is kept only when its nine header lines and all its atom lines are present and end
    in a newline; the first frame that is incomplete, unreadable or after ``step`` and everything
    behind it are cut, so a dump killed anywhere (even inside ``ITEM: TIMESTEP``) ends on a whole
    frame. The file is replaced atomically.
    """
    if not path.exists():
        return
    keep = 0
    with open(path, "rb") as src:
        while True:
            head = [src.readline() for _ in range(9)]
            if not all(line.endswith(b"\n") for line in head):
                break
            try:
                if not head[0].startswith(b"ITEM: TIMESTEP") or int(head[1]) > step:
                    break
                n = int(head[3])
            except ValueError:
                break
            atoms = [src.readline() for _ in range(n)]
            if not all(line.endswith(b"\n") for line in atoms):
                break
            keep = src.tell()
    if keep == path.stat().st_size:
        return
    with open(path, "rb") as src, atomic_open(path, "wb") as dst:
        dst.write(src.read(keep))


def _truncate_chunks(path: Path, step: int) -> None:
    """Cut every ``fix ave/chunk`` block with timestep > step (and a last line without newline).

    Comment lines are kept wherever they are; the file is rewritten (atomically) only when
    something is cut, so resuming a run whose chunk file ends at ``step`` costs one read.
    """
    if not path.exists():
        return
    keep, remaining, cut = 0, 0, False
    with open(path, "rb") as src:
        for line in src:
            if not line.endswith(b"\n"):
                cut = True
                break
            if not line.startswith(b"#"):
                if remaining == 0:
                    fields = line.split()
                    try:
                        if int(fields[0]) > step:
                            cut = True
                            break
                        remaining = int(fields[1])
                    except (ValueError, IndexError):
                        cut = True
                        break
                else:
                    remaining -= 1
            keep += len(line)
    if not cut:
        return
    with open(path, "rb") as src, atomic_open(path, "wb") as dst:
        dst.write(src.read(keep))


def run_fingerprint(input_path: str | PathLike) -> dict[str, str]:
    """What a restart file must have been written by: the rendered input and the LAMMPS build.

    The input holds every setting of the run (rendered from the configuration); the version of
    the ``lammps`` wheel stands for the code.
    """
    try:
        version = metadata.version("lammps")
    except metadata.PackageNotFoundError:  # pragma: no cover - lmp from elsewhere
        version = "unknown"
    digest = hashlib.sha256(Path(input_path).read_bytes()).hexdigest()
    return {"input_sha256": digest, "lammps": version}


def _read_state(path: Path) -> dict | None:
    try:
        state = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return state if isinstance(state, dict) else None


def _write_state(path: Path, state: dict) -> None:
    atomic_write_json(path, state, indent=None)


def _silent_death(rc: int, log_path: Path, screen_text: str) -> list[str]:
    """Describe a run that stopped without an ERROR line: signal, log path, last lines."""
    if rc < 0:
        how = f"killed by signal {_signal_name(-rc)}"
    elif 128 < rc <= 128 + 64 and _signal_name(rc - 128) != str(rc - 128):
        how = f"exit {rc} (128 + {rc - 128}: a child killed by {_signal_name(rc - 128)}?)"
    else:
        how = f"exit {rc}"
    lines: list[str] = []
    if log_path.exists():
        with open(log_path, errors="replace") as fh:
            lines = fh.read().strip().splitlines()[-15:]
    screen = screen_text.strip().splitlines()[-15:]
    out = [f"LAMMPS stopped without an ERROR line: {how}; log {log_path}"]
    out += ["last lines of the log:", *lines] if lines else ["the log is empty"]
    if screen and screen != lines:
        out += ["last lines of the screen output:", *screen]
    return out


def _signal_name(num: int) -> str:
    try:
        return signal.Signals(num).name
    except ValueError:
        return str(num)


def _kill_group(proc: subprocess.Popen) -> None:
    for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def run_lammps(
    input_path: str | PathLike,
    log_path: str | PathLike,
    *,
    workdir: str | PathLike,
    lmp: str = "lmp",
    omp_threads: int = 1,
    mpi_ranks: int = 1,
    timeout: float | None = None,
    variables: dict[str, Any] | None = None,
    continue_finished: bool = False,
) -> dict[str, Any]:
    """Run ``lmp -in input_path`` in ``workdir``, resuming from its restart files if any.

    Parameters
    ----------
    input_path : str or os.PathLike
        Rendered input (see the module docstring for its ``# @`` declarations).
    log_path : str or os.PathLike
        The LAMMPS log. If the input declares ``@log_file`` it must be the same file (the
        input opens it in append mode); otherwise it is passed as ``-log``.
    workdir : str or os.PathLike
        Working directory; relative file names in the input are relative to it.
    lmp : str
        LAMMPS executable (default: the wheel's ``lmp`` in this venv).
    omp_threads : int
        ``OMP_NUM_THREADS``; above 1 also ``-sf omp -pk omp N``.
    mpi_ranks : int
        Above 1, run under the bundled MPICH's ``mpirun -np N``.
    timeout : float, optional
        Wall-clock limit [s]; past it the process group is stopped and
        :class:`LammpsTimeout` raised.
    variables : dict, optional
        Extra ``-var name value`` pairs (e.g. ``{"end_step": 20000}`` for a chunked input).
    continue_finished : bool
        Continue from the restart files of a run that finished (a chunked input run to a later
        ``end_step``). By default a finished run's restart files are removed and the rerun (e.g.
        ``--forcerun``) starts fresh.

    Returns
    -------
    dict
        ``returncode``, ``command``, ``resumed_from`` (restart file or None),
        ``restart_step``, ``wall_time`` [s], ``warnings``, ``performance`` (the LAMMPS
        ``Performance:`` lines) and ``log_path``.

    Raises
    ------
    LammpsError
        On a non-zero exit or an ERROR line in the new part of the log or the screen output.
    LammpsTimeout
        When ``timeout`` is exceeded.
    """
    workdir = Path(workdir).resolve()
    input_path = Path(input_path)
    if not input_path.is_absolute():
        input_path = (Path.cwd() / input_path).resolve()
    log_path = Path(log_path)
    if not log_path.is_absolute():
        log_path = (Path.cwd() / log_path).resolve()
    decl = declared_files(input_path)

    def in_workdir(name: str) -> Path:
        p = Path(name)
        return p if p.is_absolute() else workdir / p

    declared_log = decl.get("log_file")
    if declared_log and in_workdir(declared_log[0]).resolve() != log_path.resolve():
        raise ValueError(
            f"log_path {log_path} differs from the input's declared log {declared_log[0]!r}"
        )
    restarts = [in_workdir(n) for n in decl.get("restart_files", [])]
    dumps = [in_workdir(n) for n in decl.get("dump_files", [])]
    chunks = [in_workdir(n) for n in decl.get("chunk_files", [])]

    # preflight: nothing is deleted or truncated before the executables are known to exist
    exe = find_lmp(lmp)
    mpirun = None
    if mpi_ranks > 1:
        mpirun = shutil.which("mpirun", path=str(Path(sys.executable).parent))
        if mpirun is None:
            raise FileNotFoundError("mpirun of the bundled MPICH not found next to Python")

    state_path = workdir / RUN_STATE
    fingerprint = run_fingerprint(input_path)
    latest = latest_restart(restarts, lmp) if restarts else None
    fresh_reason = None
    if latest is not None:
        state = _read_state(state_path)
        if state is None or state.get("fingerprint") != fingerprint:
            fresh_reason = (
                f"restart files {', '.join(p.name for p in restarts)} were written "
                "by other settings or another LAMMPS (fingerprint differs)"
            )
        elif state.get("completed") and not continue_finished:
            fresh_reason = "the previous run finished, so this rerun (e.g. --forcerun) starts fresh"
        if fresh_reason:
            _log.warning("%s: %s; starting fresh", input_path, fresh_reason)
            for p in restarts:
                p.unlink(missing_ok=True)
            latest = None
    lmp_vars = ["-var", "resume", "0"]
    if latest is not None:
        restart_file, step = latest
        for p in dumps:
            _truncate_dump(p, step)
        for p in chunks:
            _truncate_chunks(p, step)
        # the log, dump and chunk files grow in place as LAMMPS appends to them (resume design:
        # cut back to the restart step above); only whole-file writes go through granseg.io
        with open(log_path, "a") as fh:
            fh.write(f"\n# granseg run_lammps: resuming from {restart_file} at step {step}\n")
        lmp_vars = ["-var", "resume", "1", "-var", "restart_file", str(restart_file)]
    else:
        step = None
        if declared_log:
            log_path.unlink(missing_ok=True)
        for p in dumps + chunks:
            p.unlink(missing_ok=True)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    if fresh_reason:
        with open(log_path, "a") as fh:
            fh.write(f"# granseg run_lammps: {fresh_reason}; starting fresh\n")
    log_offset = log_path.stat().st_size if log_path.exists() else 0
    _write_state(state_path, {"fingerprint": fingerprint, "completed": False})

    for name, value in (variables or {}).items():
        lmp_vars += ["-var", str(name), str(value)]
    cmd = [exe, "-in", str(input_path), "-nocite", *lmp_vars]
    cmd += ["-log", "none"] if declared_log else ["-log", str(log_path)]
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = str(int(omp_threads))
    if omp_threads > 1:
        cmd += ["-sf", "omp", "-pk", "omp", str(int(omp_threads))]
    if mpirun is not None:
        cmd = [mpirun, "-np", str(int(mpi_ranks)), *cmd]

    t0 = time.monotonic()
    with tempfile.TemporaryFile(mode="w+") as screen:
        proc = subprocess.Popen(
            cmd,
            cwd=workdir,
            stdout=screen,
            stderr=subprocess.STDOUT,
            env=env,
            start_new_session=True,
        )
        try:
            rc = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            _kill_group(proc)
            raise LammpsTimeout(
                f"timed out after {timeout} s (process group stopped)", log_path, None
            ) from None
        except BaseException:
            _kill_group(proc)
            raise
        screen.seek(0)
        screen_text = screen.read()
    wall = time.monotonic() - t0

    log_text = ""
    if log_path.exists():
        with open(log_path, errors="replace") as fh:
            fh.seek(log_offset)
            log_text = fh.read()
    errors = list(dict.fromkeys(_ERROR.findall(log_text) + _ERROR.findall(screen_text)))
    if rc != 0 or errors:
        if not errors:
            errors = _silent_death(rc, log_path, screen_text)
        raise LammpsError("\n".join(errors), log_path, rc)
    _write_state(state_path, {"fingerprint": fingerprint, "completed": True})
    return {
        "returncode": rc,
        "command": cmd,
        "resumed_from": str(latest[0]) if latest else None,
        "restart_step": step,
        "wall_time": wall,
        "warnings": list(dict.fromkeys(_WARNING.findall(log_text))),
        "performance": re.findall(r"^Performance:.*$", log_text, re.MULTILINE),
        "log_path": str(log_path),
        "fresh_start_reason": fresh_reason,
    }
