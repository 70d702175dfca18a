r"""Glue between the DEM rules and the LAMMPS package (docs/theory.md §7-8, §11).

The rule ``simulate_dem`` runs :class:`lammps_inputs.engine.DEMEngine` through the one loop
(``workflow/scripts/simulate.py``); this module serves the rule ``check_dem_chunks``:

:func:`check_chunk_profiles`
    The in-run ``fix ave/chunk`` profiles (:func:`lammps_inputs.chunks.chunk_profiles`) against
    the dump-based profiles of :func:`analysis.observables.profiles.bin_profiles`, over the same
    analysed window (the convergence gate's); raises when they disagree beyond their errors.

Units: the dump and chunk files are in LAMMPS ``lj`` units (large diameter d, m1, g); the
profiles are in R1 = d/2 (docs/theory.md §0).

Base plane
----------
``z_origin`` is the plane that bounds the centres of the frozen base beads from above: for
the default ``pile`` base, the cut height ``base_layer_cut × base_diameter`` below which the
settled pile's beads are kept (docs/theory.md §11; 1 d for density cases, 1/4 d for size cases).
It is a multiple of the in-run bin width (1/4 d = 0.5 R1), so the dump-based bins measured
from it coincide with the in-run bins and :func:`check_chunk_profiles` compares like with
like. The measured highest bead centre and bead top are recorded next to it.
"""

from __future__ import annotations

import math
import re
import subprocess
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from granseg.io import atomic_write_text
from lammps_inputs.chunks import chunk_profiles
from lammps_inputs.run import find_lmp

__all__ = [
    "CHECK_COLUMNS",
    "ChunkCheckError",
    "check_chunk_profiles",
    "lammps_version",
]

#: Columns compared by :func:`check_chunk_profiles`.
CHECK_COLUMNS = ("n1", "n2", "ux", "T")


class ChunkCheckError(RuntimeError):
    """The in-run chunk profiles and the dump-based profiles disagree beyond their errors."""


def lammps_version(lmp: str = "lmp") -> str | None:
    """Version line of the ``lmp`` executable (e.g. ``"LAMMPS (22 Jul 2025 - Update 1)"``)."""
    try:
        proc = subprocess.run(
            [find_lmp(lmp), "-h"],
            capture_output=True,
            text=True,
            timeout=60,
            start_new_session=True,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    m = re.search(
        r"^Large-scale Atomic/Molecular Massively Parallel Simulator - (.*)$",
        proc.stdout,
        re.MULTILINE,
    )
    if m:
        return m.group(1).strip()
    m = re.search(r"^LAMMPS \(.*\)$", proc.stdout, re.MULTILINE)
    return m.group(0) if m else None


def _chunk_layout(simulation: dict[str, Any]) -> dict[str, Any]:
    """The chunk block layout (``chunk_every``, ``chunk_repeat``) of a run record.

    The engine record (``simulation.json`` of the loop) keeps it under ``details.steps``.
    """
    steps = simulation.get("details", {}).get("steps") or simulation.get("steps")
    if not steps or "chunk_repeat" not in steps or "chunk_every" not in steps:
        raise ValueError(
            "simulation.json: no chunk layout (details.steps.chunk_every, chunk_repeat); "
            "rerun rule simulate_dem to write the engine record"
        )
    return steps


def check_chunk_profiles(
    chunk_paths: tuple[str | PathLike, str | PathLike] | list[str | PathLike],
    profiles_csv: str | PathLike,
    profiles_meta: dict[str, Any],
    simulation: dict[str, Any],
    out_csv: str | PathLike | None = None,
    *,
    case: str = "",
    masses: tuple[float, float],
    n_blocks: int = 10,
    z_limit: float = 5.0,
    min_count: float = 100.0,
) -> pd.DataFrame:
    r"""Compare the in-run chunk profiles with the dump-based profiles of the same window.

    Both tables bin the same run in the same bins (the in-run bins start at z = 0 of the box,
    the dump bins at ``z_origin``, a multiple of the bin width); the chunk averages use every
    ``sample_interval`` sample, the dump one frame per ``dump_interval``. Over the blocks whose
    samples all lie in the window of dump frames used (``first_step_used`` to
    ``last_step_used`` of the profiles' sidecar: the convergence gate's window, from its
    ``t_start`` to the end of the run) the two estimate the same mean, so per bin and column

    .. math:: z_k = \frac{a_k - b_k}{\sqrt{\sigma_{a,k}^2 + \sigma_{b,k}^2}},\qquad
       \chi^2/\mathrm{bin} = \frac{1}{K}\sum_k z_k^2

    with the block standard errors σ (:mod:`granseg.stats`). The chunk samples contain the
    dump frames, so the two are positively correlated and these z are conservative (smaller
    than with the error of the difference).

    Parameters
    ----------
    chunk_paths : pair of path
        The ``fix ave/chunk`` files of species 1 and 2.
    profiles_csv : path
        ``profiles.csv`` of :func:`analysis.observables.profiles.bin_profiles`.
    profiles_meta : dict
        Its JSON sidecar (``first_step_used``, ``last_step_used``, ``frames_used``,
        ``z_origin``, ``bin_width``).
    simulation : dict
        The run record ``simulation.json`` (chunk block layout under ``details.steps``).
    out_csv : path, optional
        Where to write the table (atomically).
    case : str
        Case name for the error message.
    masses : tuple of float
        (m1, m2) [m1].
    n_blocks : int
        Groups of chunk blocks for the errors.
    z_limit : float
        Largest accepted |z| in a well-populated bin.
    min_count : float
        A bin is well populated when both tables saw at least this many sphere centres of the
        column's species (both species for ux and T) per frame times frames used, i.e. the
        dump's summed count.

    Returns
    -------
    pandas.DataFrame
        One row per column: ``column``, ``bins`` (well-populated bins compared),
        ``max_abs_z``, ``z_at`` [R1] (bin of the largest |z|), ``chi2_per_bin``,
        ``first_step`` (first dump frame used), ``chunk_first_block`` (step of the first chunk
        block used), ``frames_used``, ``chunk_blocks_used``, ``passed``.

    Raises
    ------
    ChunkCheckError
        If the bins do not coincide, or |z| > ``z_limit`` in a well-populated bin (naming the
        case and the column).
    """
    where = f"case {case}: " if case else ""
    steps = _chunk_layout(simulation)
    first_step = int(profiles_meta["first_step_used"])
    last_step = profiles_meta.get("last_step_used")
    # block at step s averages samples s - (repeat - 1) every, ..., s
    lag = (int(steps["chunk_repeat"]) - 1) * int(steps["chunk_every"])
    start = first_step + lag
    z_origin = float(profiles_meta["z_origin"])
    dump = pd.read_csv(profiles_csv)
    # the profile table's first bin starts at z_origin (heights in the box frame) or at 0
    # (heights above z_origin): put the chunk bins in the same frame
    shift = 0.0 if math.isclose(float(dump["z_lo"].iloc[0]), z_origin, abs_tol=1e-9) else z_origin
    chunk = chunk_profiles(
        chunk_paths[0],
        chunk_paths[1],
        masses=masses,
        start_step=start,
        n_blocks=n_blocks,
        z_origin=shift,
        end_step=int(last_step) if last_step is not None else None,
    )
    width_c = float(np.median(chunk["z_hi"] - chunk["z_lo"]))
    width_d = float(profiles_meta["bin_width"])
    offset = (z_origin / width_c) % 1.0
    if not math.isclose(width_c, width_d, rel_tol=1e-9) or min(offset, 1.0 - offset) > 1e-6:
        raise ChunkCheckError(
            f"{where}in-run bins (width {width_c} R1 from z = 0 of the box) do not coincide with "
            f"the profile bins (width {width_d} R1 from z_origin = {z_origin} R1)"
        )
    key = lambda z: np.round(np.asarray(z) / width_c, 6)  # noqa: E731
    both = dump.assign(_k=key(dump["z"])).merge(
        chunk.assign(_k=key(chunk["z"])), on="_k", suffixes=("_dump", "_chunk")
    )
    frames_used = int(profiles_meta["frames_used"])
    rows = []
    failures = []
    for col in CHECK_COLUMNS:
        if col in ("n1", "n2"):
            counts = both[f"count{col[1]}_dump"]
        else:
            counts = both["count1_dump"] + both["count2_dump"]
        a, b = both[f"{col}_chunk"].to_numpy(), both[f"{col}_dump"].to_numpy()
        sa, sb = both[f"{col}_se_chunk"].to_numpy(), both[f"{col}_se_dump"].to_numpy()
        sigma = np.hypot(sa, sb)
        ok = (counts.to_numpy() >= min_count) & np.isfinite(a) & np.isfinite(b) & (sigma > 0)
        z = (a[ok] - b[ok]) / sigma[ok]
        zk = both["z_dump"].to_numpy()[ok]
        i = int(np.argmax(np.abs(z))) if z.size else None
        max_z = float(abs(z[i])) if z.size else math.nan
        passed = bool(z.size) and max_z <= z_limit
        rows.append(
            {
                "column": col,
                "bins": int(ok.sum()),
                "max_abs_z": max_z,
                "z_at": float(zk[i]) if z.size else math.nan,
                "chi2_per_bin": float(np.mean(z**2)) if z.size else math.nan,
                "first_step": first_step,
                "chunk_first_block": int(chunk.attrs["steps_used"][0]),
                "frames_used": frames_used,
                "chunk_blocks_used": int(chunk.attrs["steps_used"][2]),
                "passed": passed,
            }
        )
        if not passed:
            failures.append(
                f"{col}: no well-populated bins"
                if not z.size
                else f"{col}: |z| = {max_z:.3g} > {z_limit} at z = {zk[i]:.3g} R1 "
                f"(chunk {a[ok][i]:.6g} ± {sa[ok][i]:.2g}, dump {b[ok][i]:.6g} ± {sb[ok][i]:.2g})"
            )
    table = pd.DataFrame(rows)
    if out_csv is not None:
        out = Path(out_csv)
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out, table.to_csv(index=False, float_format="%.6g"))
    if failures:
        raise ChunkCheckError(
            f"{where}in-run chunk profiles disagree with the dump-based profiles beyond their "
            "errors: " + "; ".join(failures)
        )
    return table
