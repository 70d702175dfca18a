"""Atomic writes of the analysis outputs (figures and tables).

Each writer renders the whole file in memory and writes it with
:func:`granseg.io.atomic_write_bytes` (temporary file in the destination's directory, fsync,
``os.replace``), so a killed job or a full disk leaves either the old file or the new one,
never a truncated figure.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import pandas as pd

from granseg.io import atomic_write_bytes

__all__ = ["atomic_savefig", "atomic_figure_and_table"]


def atomic_savefig(fig, path: str | os.PathLike, **kwargs) -> None:
    """``fig.savefig(path, **kwargs)``, atomically (the format follows the file suffix)."""
    buf = io.BytesIO()
    kwargs.setdefault("format", Path(path).suffix.lstrip(".") or None)
    fig.savefig(buf, **kwargs)
    atomic_write_bytes(path, buf.getvalue())


def atomic_figure_and_table(
    fig,
    png: str | os.PathLike,
    table: pd.DataFrame,
    csv: str | os.PathLike,
    *,
    dpi: int = 150,
    float_format: str = "%.6g",
) -> None:
    """Write a figure and its comparison table, each atomically."""
    atomic_savefig(fig, png, dpi=dpi, bbox_inches="tight")
    atomic_write_bytes(csv, table.to_csv(index=False, float_format=float_format).encode())
