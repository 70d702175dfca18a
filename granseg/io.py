"""Engine-neutral atomic file writes (temporary file, fsync, ``os.replace``).

Every writer renders the whole content in memory, writes it to a temporary file in the
destination's directory, flushes and ``fsync``-s it, ``os.replace``-s it over the destination
(atomic on POSIX) and ``fsync``-s the directory, so a reader sees either the old file or the
new one, never a mixture, and a killed job or a full disk never leaves a truncated output.
Engines, analysis, theory and the workflow scripts all write through these functions.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_write_json", "json_default"]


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
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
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
        if isinstance(exc, OSError) and exc.errno is not None and exc.filename is None:
            # e.g. ENOSPC from write/fsync: say which output could not be written
            raise OSError(exc.errno, f"{exc.strerror} (while writing {path})") from exc
        raise
    _fsync_dir(directory)


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically; see :func:`atomic_write_bytes`."""
    atomic_write_bytes(path, text.encode(encoding))


def atomic_write_json(path: str | os.PathLike, obj: Any, indent: int | None = 2) -> None:
    """Write ``obj`` as JSON to ``path`` atomically; see :func:`atomic_write_bytes`.

    NumPy scalars and arrays are converted to Python numbers and lists, paths to strings
    (:func:`json_default`); the text ends with a newline.
    """
    text = json.dumps(obj, indent=indent, sort_keys=False, default=json_default)
    atomic_write_text(path, text + "\n")
