"""Atomic writes of the analysis figures and their tables.

The writers themselves are :mod:`granseg.io`'s (temporary file in the destination's
directory, fsync, ``os.replace``), so a killed job or a full disk leaves either the old file or
the new one, never a truncated figure; :func:`atomic_savefig` is
:func:`granseg.io.atomic_savefig`, re-exported here for the figure modules.
"""

from __future__ import annotations

import os

import pandas as pd

from granseg.io import atomic_savefig, atomic_write_text

__all__ = ["atomic_savefig", "atomic_figure_and_table"]


def atomic_figure_and_table(
    fig,
    png: str | os.PathLike,
    table: pd.DataFrame,
    csv: str | os.PathLike,
    *,
    dpi: int = 150,
    float_format: str = "%.6g",
) -> None:
    """Write a figure and its comparison table, each atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure, saved with ``bbox_inches="tight"``.
    png, csv : str or os.PathLike
        Destinations of the figure and the table.
    table : pandas.DataFrame
        The table, written without its index.
    dpi : int
        Resolution of the figure.
    float_format : str
        Number format of the table.
    """
    atomic_savefig(fig, png, dpi=dpi, bbox_inches="tight")
    atomic_write_text(csv, table.to_csv(index=False, float_format=float_format))
