r"""Read the in-run ``fix ave/chunk`` profiles of ``chute.in.j2`` into the theory's units.

``chute.in.j2`` bins each species in z during production (``compute chunk/atom bin/1d`` +
``fix ave/chunk``, one file per species) and writes, per bin and per block of samples, the
number density and the velocity moments :math:`\langle v_c\rangle, \langle v_c^2\rangle`
(optionally the per-atom stress zz and xz). :func:`chunk_profiles` turns the two files into
the same table as :func:`analysis.observables.profiles.bin_profiles` makes from the dump (same
column names and units, lengths in R1), so the workflow can cross-check the two:

.. math::

    \bar n_i = \tfrac18 \langle n_i\rangle_{lj},\qquad
    \mathbf u(z) = \frac{\sum_i m_i S_{1,i}}{\sum_i m_i S_{0,i}},\qquad
    \bar T_i = \frac{2 m_i}{3}\sum_c \frac{S_{2,i,c} - 2u_cS_{1,i,c} + u_c^2S_{0,i}}{S_{0,i}},

with :math:`S_{0,i}, S_{1,i,c}, S_{2,i,c}` the count-weighted sums of 1, :math:`v_c`,
:math:`v_c^2` over the used blocks (the ``Ncount`` column weights each block), the factor 2
of T̄ = 2T/(m1 g d) and √2 of the velocities from docs/theory.md §0. T is taken about the
mixture's mass-averaged mean velocity u(z) of the steady state, as in
:mod:`analysis.observables.profiles`. Standard errors come from ``n_blocks`` contiguous groups of
chunk blocks (:mod:`granseg.stats`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from os import PathLike

import numpy as np
import pandas as pd

from granseg.stats import block_index, block_se
from lammps_inputs.contact import LJ_TO_THEORY

__all__ = ["ChunkBlocks", "chunk_profiles", "read_chunk_file", "stress_ratio"]

_VELOCITY = ("vx", "vy", "vz")
_SQUARES = ("v_vx2", "v_vy2", "v_vz2")


@dataclass
class ChunkBlocks:
    """The blocks of one ``fix ave/chunk`` file (lj units).

    Attributes
    ----------
    steps : numpy.ndarray
        Timestep of each block, shape (B,).
    coord : numpy.ndarray
        Bin centres, shape (K,) [d].
    count : numpy.ndarray
        Mean number of atoms per sample in each bin, shape (B, K).
    values : dict of str to numpy.ndarray
        Every other column (``density/number``, ``vx``, ``v_vx2``, ...), shape (B, K).
    """

    steps: np.ndarray
    coord: np.ndarray
    count: np.ndarray
    values: dict[str, np.ndarray] = field(default_factory=dict)


def read_chunk_file(path: str | PathLike) -> ChunkBlocks:
    """Parse a ``fix ave/chunk`` text file (bin/1d chunks, any number of blocks).

    Comment lines may repeat (an appended, resumed run writes its header again); the column
    names come from the ``# Chunk Coord1 Ncount ...`` line. Duplicate timesteps (they cannot
    occur with :func:`lammps_inputs.run.run_lammps`, which truncates on resume) raise.
    """
    names: list[str] | None = None
    steps: list[int] = []
    blocks: list[np.ndarray] = []
    with open(path) as fh:
        lines = iter(fh)
        for line in lines:
            if line.startswith("#"):
                parts = line[1:].split()
                if parts[:3] == ["Chunk", "Coord1", "Ncount"]:
                    names = parts
                continue
            if not line.strip():
                continue
            head = line.split()
            if names is None:
                raise ValueError(f"{path}: block before the column header line")
            step, n_chunks = int(head[0]), int(head[1])
            rows = [next(lines).split() for _ in range(n_chunks)]
            blocks.append(np.array(rows, dtype=float))
            steps.append(step)
    if not blocks:
        raise ValueError(f"{path}: no chunk blocks")
    if len(set(steps)) != len(steps):
        raise ValueError(f"{path}: duplicate timesteps")
    data = np.stack(blocks)  # (B, K, columns)
    col = {name: i for i, name in enumerate(names)}
    values = {n: data[:, :, i] for n, i in col.items() if n not in ("Chunk", "Coord1", "Ncount")}
    return ChunkBlocks(
        steps=np.array(steps),
        coord=data[0, :, col["Coord1"]],
        count=data[:, :, col["Ncount"]],
        values=values,
    )


def _sums(b: ChunkBlocks, idx: np.ndarray, n_groups: int) -> dict[str, np.ndarray]:
    """Count-weighted sums per group of blocks: S0 (G,K), S1 and S2 (G,3,K), density (G,K)."""

    def group_sum(x: np.ndarray) -> np.ndarray:
        out = np.zeros((n_groups,) + x.shape[1:])
        np.add.at(out, idx, x)
        return out

    w = b.count
    s1 = np.stack([group_sum(w * b.values[c]) for c in _VELOCITY], axis=1)
    s2 = np.stack([group_sum(w * b.values[c]) for c in _SQUARES], axis=1)
    out = {"S0": group_sum(w), "S1": s1, "S2": s2, "dens": group_sum(b.values["density/number"])}
    if "c_str[3]" in b.values:
        # stress of the bin = number density x mean per-atom (stress x volume)
        out["szz"] = group_sum(b.values["density/number"] * b.values["c_str[3]"])
        out["sxz"] = group_sum(b.values["density/number"] * b.values["c_str[5]"])
    return out


def _profiles(s: tuple[dict, dict], masses: tuple[float, float], nb: np.ndarray) -> dict:
    """Profiles (lj units) from the sums of both species; arrays (..., K)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        m = masses
        s0 = [s[i]["S0"] for i in (0, 1)]
        s1 = [s[i]["S1"] for i in (0, 1)]
        s2 = [s[i]["S2"] for i in (0, 1)]
        mass_flux = m[0] * s1[0] + m[1] * s1[1]
        mass = m[0] * s0[0] + m[1] * s0[1]
        u = mass_flux / mass[..., None, :]
        out = {"ux": u[..., 0, :]}
        t_i = []
        for i in (0, 1):
            var = (s2[i] - 2.0 * u * s1[i] + u**2 * s0[i][..., None, :]).sum(axis=-2)
            t_i.append(np.maximum(m[i] * var / (3.0 * s0[i]), 0.0))
            out[f"T{i + 1}"] = t_i[i]
            out[f"ux{i + 1}"] = s1[i][..., 0, :] / s0[i]
            out[f"n{i + 1}"] = s[i]["dens"] / nb
        # a species absent from a bin has T_i = NaN; it carries no weight in the mixture's T
        weighted = [np.where(s0[i] > 0, s0[i] * t_i[i], 0.0) for i in (0, 1)]
        out["T"] = (weighted[0] + weighted[1]) / (s0[0] + s0[1])
        out["ln_ratio"] = np.log(out["n1"] / out["n2"])
        if "szz" in s[0]:
            out["stress_zz"] = (s[0]["szz"] + s[1]["szz"]) / nb
            out["stress_xz"] = (s[0]["sxz"] + s[1]["sxz"]) / nb
    return out


_SCALE = {
    "n1": "number_density",
    "n2": "number_density",
    "ux": "velocity",
    "ux1": "velocity",
    "ux2": "velocity",
    "T": "temperature",
    "T1": "temperature",
    "T2": "temperature",
    "ln_ratio": None,
    "stress_zz": "stress",
    "stress_xz": "stress",
}


def chunk_profiles(
    path_1: str | PathLike,
    path_2: str | PathLike,
    *,
    masses: tuple[float, float],
    start_step: int = 0,
    n_blocks: int = 10,
    z_origin: float = 0.0,
    end_step: int | None = None,
) -> pd.DataFrame:
    """Per-species profiles from the two ``fix ave/chunk`` files, in the theory's units.

    Parameters
    ----------
    path_1, path_2 : str or os.PathLike
        Chunk files of species 1 (large/heavy) and 2.
    masses : tuple of float
        (m1, m2) [m1]: 1 and m̄ = ρ̄R̄³.
    start_step : int
        Blocks before this timestep are dropped (keep only the steady state).
    n_blocks : int
        Contiguous groups of chunk blocks for the standard errors.
    z_origin : float
        Height subtracted from the bin centres, in R1 (e.g. the base plane).
    end_step : int, optional
        Blocks after this timestep are dropped too (default: keep them to the end).

    Returns
    -------
    pandas.DataFrame
        One row per bin: ``z``, ``z_lo``, ``z_hi`` [R1]; ``n1``, ``n2`` [R1⁻³]; ``count1``,
        ``count2`` (mean atoms per sample); ``ln_ratio``; ``ux``, ``ux1``, ``ux2``
        [sqrt(g R1)]; ``T``, ``T1``, ``T2`` [m1 g R1]; each with ``_se``; with binned stress
        also ``stress_zz`` and ``stress_xz`` [m1 g / R1²]. Column meanings as in
        :data:`analysis.observables.profiles.PROFILE_COLUMNS`.
    """
    b1, b2 = read_chunk_file(path_1), read_chunk_file(path_2)
    if not np.array_equal(b1.steps, b2.steps) or not np.allclose(b1.coord, b2.coord):
        raise ValueError("the two chunk files have different blocks or bins")
    keep = b1.steps >= start_step
    if end_step is not None:
        keep &= b1.steps <= end_step
    if not keep.any():
        raise ValueError(f"no chunk blocks between steps {start_step} and {end_step}")
    b1, b2 = (
        ChunkBlocks(
            b.steps[keep], b.coord, b.count[keep], {k: v[keep] for k, v in b.values.items()}
        )
        for b in (b1, b2)
    )
    n_used = len(b1.steps)
    n_groups = min(n_blocks, n_used)
    idx = block_index(n_used, n_groups)
    nb_group = np.bincount(idx, minlength=n_groups)[:, None].astype(float)
    g1, g2 = _sums(b1, idx, n_groups), _sums(b2, idx, n_groups)
    per_group = _profiles((g1, g2), masses, nb_group)
    total = _profiles(
        ({k: v.sum(axis=0) for k, v in g1.items()}, {k: v.sum(axis=0) for k, v in g2.items()}),
        masses,
        float(n_used),
    )
    scale_z = LJ_TO_THEORY["length"]
    dz = float(np.median(np.diff(b1.coord))) if len(b1.coord) > 1 else math.nan
    z = b1.coord * scale_z - z_origin
    cols: dict[str, np.ndarray] = {
        "z": z,
        "z_lo": z - 0.5 * dz * scale_z,
        "z_hi": z + 0.5 * dz * scale_z,
        "count1": b1.count.mean(axis=0),
        "count2": b2.count.mean(axis=0),
    }
    for name, value in total.items():
        factor = 1.0 if _SCALE[name] is None else LJ_TO_THEORY[_SCALE[name]]
        cols[name] = value * factor
        se = block_se(per_group[name]) if n_groups > 1 else np.full_like(value, np.nan)
        cols[f"{name}_se"] = se * factor
    table = pd.DataFrame(cols)
    table.attrs["steps_used"] = (int(b1.steps[0]), int(b1.steps[-1]), n_used)
    return table


def stress_ratio(table: pd.DataFrame, z_lo: float, z_hi: float) -> float:
    r"""Shear-to-normal stress ratio of the bins with ``z_lo <= z < z_hi`` [R1].

    .. math:: -\frac{\sum \sigma_{xz}}{\sum \sigma_{zz}} = \tan\beta \quad\text{(steady chute)}

    Momentum balance of a steady, fully developed chute flow makes
    :math:`|\sigma_{xz}/\sigma_{zz}| = \tan\beta` at every depth, whatever the volume
    fraction. LAMMPS's ``stress/atom`` counts compression negative, so σ_zz < 0 and
    σ_xz > 0 for flow along +x; the sign is removed here.
    """
    sel = (table["z"] >= z_lo) & (table["z"] < z_hi)
    if not sel.any():
        raise ValueError("no bins in the requested z range")
    return float(-table.loc[sel, "stress_xz"].sum() / table.loc[sel, "stress_zz"].sum())
