"""Atomic writes of the analysis outputs (figures and tables).

Each writer renders the whole file in memory, writes it to a temporary file in the destination's
directory, flushes and ``fsync``-s it and ``os.replace``-s it over the destination, so a killed
job or a full disk leaves either the old file or the new one, never a truncated figure.
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import pandas as pd

__all__ = ["atomic_write_bytes", "atomic_savefig", "atomic_figure_and_table"]


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically; an ``OSError`` names the destination."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError) and exc.errno is not None and exc.filename is None:
            raise OSError(exc.errno, f"{exc.strerror} (while writing {path})") from exc
        raise


def atomic_savefig(fig, path: str | os.PathLike, **kwargs) -> None:
    """``fig.savefig(path, **kwargs)``, atomically (the format follows the file suffix)."""
    buf = io.BytesIO()
    kwargs.setdefault("format", Path(path).suffix.lstrip(".") or None)
    fig.savefig(buf, **kwargs)
    atomic_write_bytes(path, buf.getvalue())


def atomic_figure_and_table(fig, png: str | os.PathLike, table: pd.DataFrame,
                            csv: str | os.PathLike, *, dpi: int = 150,
                            float_format: str = "%.6g") -> None:
    """Write a figure and its comparison table, each atomically."""
    atomic_savefig(fig, png, dpi=dpi, bbox_inches="tight")
    atomic_write_bytes(csv, table.to_csv(index=False, float_format=float_format).encode())
