"""Engine-neutral atomic file writes (temporary file, fsync, ``os.replace``) and provenance.

Every writer writes the whole content to a temporary file in the destination's directory,
flushes and ``fsync``-s it, ``os.replace``-s it over the destination (atomic on POSIX) and
``fsync``-s the directory, so a reader sees either the old file or the new one, never a
mixture, and a killed job or a full disk never leaves a truncated output. Engines, analysis,
theory and the workflow scripts all write their outputs through these functions
(:func:`atomic_open` for a writer that wants a file handle, the others for whole contents);
the only files appended to in place are the growing frames files and logs of a running
simulation, which the engines' checkpoints cut back on resume.

:func:`provenance` is the one record of what wrote an output (the ``versions`` entry of the
engines' ``simulation.json`` and of ``profiles.json``).
"""

from __future__ import annotations

import contextlib
import functools
import importlib.metadata
import json
import logging
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = [
    "atomic_open",
    "atomic_write_bytes",
    "atomic_write_text",
    "atomic_write_json",
    "atomic_savez",
    "atomic_savefig",
    "atomic_copy",
    "atomic_move",
    "json_default",
    "provenance",
    "route_log",
]


def json_default(obj: Any) -> Any:
    """``json.dumps`` fallback: NumPy scalars and arrays to Python values, paths to strings."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serialisable")


_json_default = json_default


def _fsync_dir(directory: Path) -> None:
    """Flush a directory entry to disk (best effort: not every filesystem allows it)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _directory_of(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def _named(exc: BaseException, path: Path) -> BaseException:
    """An ``OSError`` without a file name (e.g. ENOSPC from write/fsync) that names ``path``."""
    if isinstance(exc, OSError) and exc.errno is not None and exc.filename is None:
        return OSError(exc.errno, f"{exc.strerror} (while writing {path})")
    return exc


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike, mode: str = "wb", *, encoding: str | None = None
) -> Iterator[IO[Any]]:
    """A file handle whose content replaces ``path`` atomically when the block ends.

    The handle writes to a temporary file in the destination's directory; on a normal exit
    it is flushed, ``fsync``-ed, given the permissions a plain ``open()`` would give and
    ``os.replace``-d over ``path``. An exception in the block (or in those steps) removes the
    temporary file and leaves an existing ``path`` untouched.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; its directory must exist. An existing file is replaced.
    mode : {"wb", "w"}
        Binary or text handle.
    encoding : str, optional
        Text encoding for ``mode="w"`` (default UTF-8); newlines are written as given.

    Yields
    ------
    file object
        The temporary file, open for writing.

    Raises
    ------
    ValueError
        For another ``mode``.
    OSError
        With the destination named in the message when the write, fsync or rename fails.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "out.txt"
    >>> with atomic_open(p, "w") as fh:
    ...     _ = fh.write("whole or nothing\\n")
    >>> p.read_text()
    'whole or nothing\\n'
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"atomic_open: mode must be 'wb' or 'w', got {mode!r}")
    path = Path(path)
    directory = _directory_of(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        text = {"encoding": encoding or "utf-8", "newline": ""} if mode == "w" else {}
        with os.fdopen(fd, mode, **text) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp creates 0600; give the file the permissions a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        named = _named(exc, path)
        if named is not exc:
            raise named from exc
        raise
    _fsync_dir(directory)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, ``os.replace``).

    Parameters
    ----------
    path : str or os.PathLike
        Destination; its directory must exist. An existing file is replaced.
    data : bytes
        The whole new content.

    Raises
    ------
    OSError
        With the destination named in the message when the write, fsync or rename fails.
    """
    with atomic_open(path, "wb") as fh:
        fh.write(data)


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically; see :func:`atomic_write_bytes`.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; its directory must exist.
    text : str
        The whole new content, written as given (no newline translation).
    encoding : str
        Text encoding.
    """
    atomic_write_bytes(path, text.encode(encoding))


def atomic_write_json(path: str | os.PathLike, obj: Any, indent: int | None = 2) -> None:
    """Write ``obj`` as JSON to ``path`` atomically; see :func:`atomic_write_bytes`.

    NumPy scalars and arrays are converted to Python numbers and lists, paths to strings
    (:func:`json_default`); the text ends with a newline.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; its directory must exist.
    obj : object
        Anything ``json.dumps`` can hold with :func:`json_default`.
    indent : int or None
        Indentation of ``json.dumps`` (None: one line).
    """
    text = json.dumps(obj, indent=indent, sort_keys=False, default=json_default)
    atomic_write_text(path, text + "\n")


def atomic_savez(path: str | os.PathLike, **arrays: np.ndarray) -> None:
    """``numpy.savez(path, **arrays)``, atomically and under exactly the name ``path``.

    The uncompressed archive is written straight into the temporary file (no copy in memory)
    and, unlike ``numpy.savez`` given a file name, no ``.npz`` suffix is added to ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; its directory must exist.
    **arrays : numpy.ndarray
        Members of the archive by name (read back with ``numpy.load``).
    """
    with atomic_open(path, "wb") as fh:
        np.savez(fh, **arrays)


def atomic_savefig(fig: Any, path: str | os.PathLike, **kwargs: Any) -> None:
    """``fig.savefig(path, **kwargs)``, atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (anything with a ``savefig(file, **kwargs)`` method).
    path : str or os.PathLike
        Destination; its directory must exist. The format follows its suffix unless
        ``format`` is given.
    **kwargs
        Further arguments of ``savefig`` (``dpi``, ``bbox_inches``, ...).
    """
    kwargs.setdefault("format", Path(path).suffix.lstrip(".") or None)
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, **kwargs)


def atomic_copy(src: str | os.PathLike, dst: str | os.PathLike) -> None:
    """Copy the file ``src`` to ``dst`` atomically (``src`` is kept).

    Parameters
    ----------
    src : str or os.PathLike
        File to copy.
    dst : str or os.PathLike
        Destination; its directory must exist. An existing file is replaced.
    """
    with open(src, "rb") as fin, atomic_open(dst, "wb") as fout:
        shutil.copyfileobj(fin, fout, 1 << 20)


def atomic_move(src: str | os.PathLike, dst: str | os.PathLike) -> None:
    """Move the finished file ``src`` to ``dst`` with one ``os.replace`` (same filesystem).

    ``src`` is ``fsync``-ed first and the destination's directory after the rename, so
    ``dst`` is either absent (or its old content) or the whole of ``src``. This publishes a
    file that was written in place beside its destination (the engines' ``.partial`` frames).

    Parameters
    ----------
    src : str or os.PathLike
        The complete file; it is gone afterwards.
    dst : str or os.PathLike
        Destination on the same filesystem. An existing file is replaced.
    """
    dst = Path(dst)
    with open(src, "rb") as fh:
        os.fsync(fh.fileno())
    try:
        os.replace(src, dst)
    except OSError as exc:
        named = _named(exc, dst)
        if named is not exc:
            raise named from exc
        raise
    _fsync_dir(_directory_of(dst))


# ------------------------------------------------------------------------- provenance
def route_log(path: str | os.PathLike | None) -> None:
    """Route a workflow script's diagnostics to its rule's log.

    Replaces ``sys.stderr`` by the log file (line-buffered, so a killed job keeps what it
    wrote; tracebacks and warnings land there too) and sends INFO-level logging to it.

    Parameters
    ----------
    path : str or os.PathLike or None
        The rule's log file, truncated on opening; None keeps ``sys.stderr`` (for a script
        whose engine writes the log itself) and only configures logging.
    """
    if path is not None:
        sys.stderr = open(path, "w", buffering=1)  # open for the rest of the script
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)


def _package_version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - not installed
        return "unknown"


@functools.cache
def _git_describe() -> str | None:
    """``git describe --always --dirty`` of the source tree, once per process (None: no git)."""
    try:
        out = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            capture_output=True,
            text=True,
            timeout=10,
            cwd=Path(__file__).resolve().parent,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    return out.stdout.strip() or None


def provenance(
    *, packages: Sequence[str] = (), extra: Mapping[str, str] | None = None
) -> dict[str, str | None]:
    """The versions an output was written by: the one provenance record of every writer.

    Parameters
    ----------
    packages : sequence of str
        Further installed distributions whose version is recorded (e.g. ``("numba",)``).
    extra : mapping of str to str, optional
        Versions the caller determines itself (e.g. ``{"lammps": "22 Jul 2025"}``).

    Returns
    -------
    dict
        ``granseg`` (the installed distribution, ``"unknown"`` outside an install),
        ``numpy``, each of ``packages`` (``"unknown"`` when not installed), ``python``, the
        ``extra`` entries, and ``git`` (``git describe --always --dirty`` of the source
        tree, None outside a git checkout; determined once per process).
    """
    out: dict[str, str | None] = {"granseg": _package_version("granseg"), "numpy": np.__version__}
    out.update({name: _package_version(name) for name in packages})
    out["python"] = platform.python_version()
    out.update(dict(extra or {}))
    out["git"] = _git_describe()
    return out
