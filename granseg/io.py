"""Engine-neutral atomic JSON output (temporary file, fsync, ``os.replace``)."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["atomic_write_json", "json_default"]


def json_default(obj: Any) -> Any:
    """``json.dumps`` fallback: NumPy scalars and arrays to Python values, paths to strings."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serialisable")


def atomic_write_json(path: str | os.PathLike, obj: Any, indent: int | None = 2) -> None:
    """Write ``obj`` as JSON to ``path`` so that a reader sees the old or the new file, never a mix.

    The text goes to a temporary file in the destination's directory, which is flushed,
    ``fsync``-ed and moved over ``path`` with ``os.replace`` (atomic on POSIX).
    """
    path = Path(path)
    text = json.dumps(obj, indent=indent, default=json_default) + "\n"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
