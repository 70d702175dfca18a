r"""Widom test-particle insertion in horizontal slabs of stored Monte Carlo frames.

KMO Eq. 60 (docs/theory.md §5): the excess chemical potential of species i at height z is

.. math::

    \mu_i^E(z) = -T\ln P_i^{ins}(z),

where :math:`P_i^{ins}(z)` is the probability that a sphere of radius :math:`R_i` placed at a
uniformly random point of the slab around z overlaps neither a particle
(:math:`|\mathbf r - \mathbf r_j| < R_i + R_j`) nor a wall (:math:`R_i \le z \le H - R_i`).
For hard spheres the Boltzmann factor of a test insertion is 0 or 1, so :math:`P^{ins}` is a
plain success fraction. Test insertions never change the configuration, so inserting into the
stored equilibrium frames (written every ``frame_interval`` sweeps) samples the same average
as inserting during production.

In an equilibrium fluid in gravity Widom's potential-distribution theorem holds locally and
exactly (layering included):

.. math::

    T\ln n_i(z) + \mu_i^E(z) + m_i g z = \mu_i = \text{const},

which :func:`widom_profile` returns as ``mu_total`` (a check of the insertion and of the
equilibrium of the run). Standard errors are block errors over frames
(:mod:`granseg.stats`); :math:`\mathrm{SE}(\mu^E) = T\,\mathrm{SE}(P)/P`.

The overlap test uses a cell list (cells at least :math:`R_i + R_{max}` wide) in a compiled
kernel; x and y are periodic, z is bounded by the floor (z = 0) and the lid (z = H).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from granseg import cells as C
from granseg.io import atomic_write_text
from granseg.stats import block_means, block_se

__all__ = ["WidomProfile", "insertion_successes", "widom_profile", "path_reversal_lhs"]


@njit(cache=True)
def _free_points(pos, radius, box_width, height, r_test, trials, cell):  # pragma: no cover
    """Boolean per test point (rows of trials, (m, 3)): a sphere of r_test fits there.

    The particles are binned in the shared cell list of :mod:`granseg.cells` (cells at
    least ``cell`` wide, x and y periodic)."""
    nxy = max(1, int(box_width // cell))
    nz = max(1, int(height // cell))
    grid = C.Grid(
        (nxy, nxy, nz),
        (0.0, 0.0, 0.0),
        (box_width / nxy, box_width / nxy, height / nz),
        (True, True, False),
    )
    n = pos.shape[0]
    cells = C.CellList(
        np.empty(nxy * nxy * nz, dtype=np.int64),
        np.empty(n, dtype=np.int64),
        np.empty(n, dtype=np.int64),
        np.empty(n, dtype=np.int64),
    )
    C.build(grid, cells, pos)
    out = np.zeros(trials.shape[0], dtype=np.bool_)
    _fill_free(out, trials, r_test, pos, radius, grid, cells, box_width)
    return out


@njit(cache=True, _nrt=False)
def _fill_free(out, trials, r_test, pos, radius, grid, cells, box_width):  # pragma: no cover
    """out[t]: no particle overlaps a sphere of r_test at trials[t] (no NRT: no refcounts)."""
    for t in range(trials.shape[0]):
        x, y, z = trials[t, 0], trials[t, 1], trials[t, 2]
        out[t] = not C.sphere_overlaps(x, y, z, r_test, -1, -1, pos, radius, grid, cells, box_width)


@njit(cache=True)
def _cells_stamp():  # pragma: no cover - compiled
    """The granseg.cells version the kernel above was compiled against."""
    return C.STAMP


C.refresh_dependents(globals())


def insertion_successes(
    pos: NDArray[np.float64],
    radius: NDArray[np.float64],
    box_width: float,
    height: float,
    r_test: float,
    edges: NDArray[np.float64],
    insertions: int,
    rng: np.random.Generator,
) -> NDArray[np.int64]:
    r"""Successful test insertions of a sphere of radius ``r_test`` per slab, in one frame.

    Test centres are uniform in :math:`[0, L)^2 \times [z_a, z_b]` of each slab, clipped to
    :math:`[R_t, H - R_t]` (the walls); a slab outside that range gets -1.

    Parameters
    ----------
    pos : numpy.ndarray, shape (N, 3)
        Centres [R1]; x, y in [0, L) (wrapped here), floor at z = 0.
    radius : numpy.ndarray, shape (N,)
        Radii [R1].
    box_width : float
        Periodic width L [R1].
    height : float
        Lid height H [R1].
    r_test : float
        Test-sphere radius [R1].
    edges : numpy.ndarray, shape (k + 1,)
        Slab edges in z [R1].
    insertions : int
        Test insertions per slab.
    rng : numpy.random.Generator
        Random source.

    Returns
    -------
    numpy.ndarray, shape (k,)
        Successes per slab (-1 for a slab the test sphere cannot enter).
    """
    pos = np.array(pos, dtype=float)
    pos[:, :2] = np.mod(pos[:, :2], box_width)
    radius = np.asarray(radius, dtype=float)
    cell = r_test + float(radius.max())
    if box_width < 3 * cell:
        raise ValueError(
            f"box width {box_width} is too narrow for the cell list (need >= {3 * cell})"
        )
    edges = np.asarray(edges, dtype=float)
    lo = np.maximum(edges[:-1], r_test)
    hi = np.minimum(edges[1:], height - r_test)
    usable = hi > lo
    k = np.repeat(np.flatnonzero(usable), insertions)
    trials = np.column_stack(
        [rng.uniform(0.0, box_width, (k.size, 2)), lo[k] + (hi[k] - lo[k]) * rng.random(k.size)]
    )
    free = _free_points(pos, radius, float(box_width), float(height), float(r_test), trials, cell)
    out = np.full(len(edges) - 1, -1, dtype=np.int64)
    out[usable] = np.bincount(k, weights=free, minlength=len(edges) - 1)[usable].astype(np.int64)
    return out


@dataclass
class WidomProfile:
    """Insertion probabilities and excess chemical potentials per slab.

    Attributes
    ----------
    z : numpy.ndarray, shape (k,)
        Slab centres [R1].
    P, P_se : numpy.ndarray, shape (2, k)
        :math:`P_i^{ins}` and block standard errors.
    mu_excess, mu_excess_se : numpy.ndarray, shape (2, k)
        :math:`\\mu_i^E = -T\\ln P_i^{ins}` [m1 g R1] and SE (NaN where no insertion succeeded).
    n, n_se : numpy.ndarray, shape (2, k)
        Centre number densities in the slabs [R1^-3] from the same frames, per accessible
        slab volume (the part of the slab a centre of that species can reach).
    mu_total : numpy.ndarray, shape (2, k)
        :math:`T\\ln n_i + \\mu_i^E + m_i z` (constant in equilibrium).
    successes : numpy.ndarray, shape (2, k)
        Total successful insertions.
    insertions : int
        Trials per slab per frame and species.
    frames : int
        Frames used.
    seed : int
        Seed of the insertion points.
    """

    z: NDArray
    P: NDArray
    P_se: NDArray
    mu_excess: NDArray
    mu_excess_se: NDArray
    n: NDArray
    n_se: NDArray
    mu_total: NDArray
    successes: NDArray
    insertions: int
    frames: int
    seed: int


def widom_profile(
    frames,
    radii: tuple[float, float],
    masses: tuple[float, float],
    temperature: float,
    box_width: float,
    height: float,
    edges: NDArray[np.float64],
    insertions: int,
    seed: int,
    n_blocks: int = 10,
) -> WidomProfile:
    r"""Widom insertion profile over an iterable of frames (:class:`granseg.frames.Frame`).

    .. math::

        P_i^{ins}(z) = \frac{\text{free test points}}{\text{test points}},\qquad
        \mu_i^E(z) = -T\ln P_i^{ins}(z)\quad\text{(KMO Eq. 60)}.

    Parameters
    ----------
    frames : iterable of Frame
        Equilibrium frames (types 1 and 2; other types, e.g. base beads, are obstacles).
    radii, masses : tuple of float
        :math:`R_i` [R1] and :math:`m_i` [m1] of the two species (test-sphere radii).
    temperature : float
        :math:`\bar T`.
    box_width, height : float
        Periodic width and lid height [R1].
    edges : numpy.ndarray
        Slab edges [R1].
    insertions : int
        Test insertions per slab, frame and species.
    seed : int
        Seed of ``numpy.random.default_rng`` for the test points.
    n_blocks : int
        Blocks over frames for the standard errors.

    Returns
    -------
    WidomProfile
    """
    if insertions < 1:
        raise ValueError(f"widom.insertions must be >= 1; got {insertions}")
    if not temperature > 0:
        raise ValueError(f"temperature must be positive; got {temperature}")
    edges = np.asarray(edges, dtype=float)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
        raise ValueError("widom slab edges must be increasing")
    rng = np.random.default_rng(seed)
    succ, counts = [], []
    for fr in frames:
        s = [
            insertion_successes(fr.pos, fr.radius, box_width, height, r, edges, insertions, rng)
            for r in radii
        ]
        succ.append(s)
        counts.append([np.histogram(fr.pos[fr.types == t, 2], bins=edges)[0] for t in (1, 2)])
    if len(succ) < n_blocks:
        raise ValueError(f"widom needs at least n_blocks = {n_blocks} frames; got {len(succ)}")
    succ = np.asarray(succ, dtype=float)  # (frames, 2, k)
    counts = np.asarray(counts, dtype=float)
    valid = np.all(succ >= 0, axis=0)
    frac = np.where(succ >= 0, succ, np.nan) / insertions
    bm = block_means(frac, n_blocks, axis=0)
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # slabs a test sphere cannot enter
        P = np.nanmean(frac, axis=0)
    P_se = block_se(bm, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = np.where(valid & (P > 0), -temperature * np.log(P), np.nan)
        mu_se = np.where(valid & (P > 0), temperature * P_se / P, np.nan)
    # centre densities per accessible slab volume (a centre of species i lies in [R_i, H - R_i])
    r = np.asarray(radii, dtype=float)[:, None]
    width = np.clip(
        np.minimum(edges[None, 1:], height - r) - np.maximum(edges[None, :-1], r), 0.0, None
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        dens = np.where(width > 0, counts / (box_width**2 * width), 0.0)
    n = dens.mean(axis=0)
    n_se = block_se(block_means(dens, n_blocks, axis=0), axis=0)
    z = 0.5 * (edges[1:] + edges[:-1])
    with np.errstate(divide="ignore", invalid="ignore"):
        mu_tot = temperature * np.log(n) + mu + np.asarray(masses, dtype=float)[:, None] * z
    return WidomProfile(
        z=z,
        P=P,
        P_se=P_se,
        mu_excess=mu,
        mu_excess_se=mu_se,
        n=n,
        n_se=n_se,
        mu_total=mu_tot,
        successes=np.nansum(np.where(succ >= 0, succ, 0), axis=0),
        insertions=int(insertions),
        frames=len(succ),
        seed=int(seed),
    )


def path_reversal_lhs(
    n1: NDArray,
    mu1_e: NDArray,
    mu2_e: NDArray,
    mass_ratio: float,
    temperature: float,
    weights: NDArray | None = None,
) -> tuple[float, float]:
    r"""Left side of Eq. 61 from measured :math:`\mu^E` along the bed, with its standard error.

    .. math::

        \mathrm{LHS} = \frac{d}{d\ln n_1}\,\frac{\bar m\,\mu_1^E - \mu_2^E}{T}
        = -\frac{d}{d\ln n_1}\bigl[\bar m\ln P_1^{ins} - \ln P_2^{ins}\bigr],

    the weighted least-squares slope of :math:`(\bar m\mu_1^E - \mu_2^E)/T` against
    :math:`\ln n_1` over the given slabs (the derivative taken along the measured profile, where
    :math:`n_2` varies with :math:`n_1`; KMO's Eq. 61 is the partial derivative at
    :math:`n_2 \to 0`). Reversal is predicted when LHS > 1 - m̄.

    Parameters
    ----------
    n1 : numpy.ndarray
        Species-1 density per slab [R1^-3].
    mu1_e, mu2_e : numpy.ndarray
        Excess chemical potentials per slab.
    mass_ratio : float
        :math:`\bar m = m_2/m_1`.
    temperature : float
        :math:`\bar T`.
    weights : numpy.ndarray, optional
        Inverse variances of the ordinate.

    Returns
    -------
    lhs, lhs_se : float
    """
    x = np.log(np.asarray(n1, dtype=float))
    y = (mass_ratio * np.asarray(mu1_e) - np.asarray(mu2_e)) / temperature
    ok = np.isfinite(x) & np.isfinite(y)
    if weights is not None:
        ok &= np.isfinite(weights) & (np.asarray(weights) > 0)
    if ok.sum() < 3:
        return math.nan, math.nan
    w = np.ones(ok.sum()) if weights is None else np.asarray(weights, dtype=float)[ok]
    A = np.column_stack([np.ones(ok.sum()), x[ok]])
    W = np.sqrt(w)
    coef, res, *_ = np.linalg.lstsq(A * W[:, None], y[ok] * W, rcond=None)
    cov = np.linalg.inv((A * w[:, None]).T @ A)
    dof = max(ok.sum() - 2, 1)
    r = (y[ok] - A @ coef) * W
    s2 = max(float(r @ r) / dof, 1.0) if weights is not None else float(r @ r) / dof
    return float(coef[1]), float(math.sqrt(cov[1, 1] * s2))


def exclusion_averaged_densities(
    edges: NDArray[np.float64], n: NDArray[np.float64], radii: tuple[float, float]
) -> NDArray[np.float64]:
    r"""Densities averaged over the exclusion sphere of each test species (nonlocal insertion).

    .. math::

        \bar n_j^{(i)}(z) = \frac{1}{V_{ij}}\int n_j(z')\,\pi\bigl[s_{ij}^2 - (z'-z)^2\bigr]_+\,dz',
        \qquad s_{ij} = R_i + R_j,\ V_{ij} = \tfrac{4\pi}{3}s_{ij}^3,

    with :math:`n_j` piecewise constant on the slabs (integrated exactly). To first order in
    density the insertion gives exactly :math:`\mu_i^E/T = \sum_j V_{ij}\bar n_j^{(i)}`
    (second virial, :func:`second_virial_excess`); BMCSL at :math:`\bar n^{(i)}` is the
    corresponding weighted-density estimate, equal to the local BMCSL for a uniform fluid.

    Parameters
    ----------
    edges : numpy.ndarray, shape (k + 1,)
        Slab edges [R1].
    n : numpy.ndarray, shape (2, k)
        Slab densities [R1^-3].
    radii : tuple of float
        :math:`R_1, R_2` [R1].

    Returns
    -------
    numpy.ndarray, shape (2, 2, k)
        ``[i, j]`` = :math:`\bar n_j^{(i)}` at the slab centres.
    """
    edges = np.asarray(edges, dtype=float)
    n = np.asarray(n, dtype=float)
    zc = 0.5 * (edges[1:] + edges[:-1])
    out = np.zeros((2, 2, zc.size))

    def prim(u, s):
        u = np.clip(u, -s, s)
        return math.pi * (s * s * u - u**3 / 3.0)

    for i in range(2):
        for j in range(2):
            s = radii[i] + radii[j]
            a = edges[None, :-1] - zc[:, None]
            b = edges[None, 1:] - zc[:, None]
            w = prim(b, s) - prim(a, s)  # (centre, slab)
            out[i, j] = (w @ n[j]) / (4.0 * math.pi * s**3 / 3.0)
    return out


def second_virial_excess(
    edges: NDArray[np.float64], n: NDArray[np.float64], radii: tuple[float, float]
) -> NDArray[np.float64]:
    r"""Exact low-density insertion free energy :math:`\mu_i^E/T = \sum_j V_{ij}\bar n_j^{(i)}`.

    Parameters
    ----------
    edges, n, radii
        As in :func:`exclusion_averaged_densities`.

    Returns
    -------
    numpy.ndarray, shape (2, k)
        :math:`\mu_i^E/T` to first order in the densities.

    Examples
    --------
    >>> e = np.linspace(0.0, 40.0, 81)
    >>> mu = second_virial_excess(e, np.full((2, 80), 1e-3), (1.0, 1.0))
    >>> round(float(mu[0, 40]), 6)  # uniform: 2 * (4 pi/3) 2^3 * 1e-3
    0.067021
    """
    nbar = exclusion_averaged_densities(edges, n, radii)
    s = np.add.outer(np.asarray(radii, dtype=float), np.asarray(radii, dtype=float))
    vol = 4.0 * math.pi * s**3 / 3.0
    return np.einsum("ij,ijk->ik", vol, nbar)


# ---------------------------------------------------------------------------------------------
# workflow entry points: one case, the Eq. 61 test, the figure
# ---------------------------------------------------------------------------------------------
def widom_case(
    frames_path,
    out_csv,
    out_json,
    *,
    case: str,
    radii: list[float],
    masses: list[float],
    temperature: float,
    box_width: float,
    lid_height: float,
    slab_width: float,
    z_max: float,
    insertions: int,
    frame_stride: int,
    n_blocks: int,
    seed: int,
    dense_nu_min: float,
    dense_z_min: float,
    min_successes: int,
) -> dict:
    r"""Widom profile of one MC case with BMCSL references; writes a table and a JSON summary.

    Columns: ``z``, ``n1``, ``n2`` (+ ``_se``), ``nu`` (centre densities), ``P1``, ``P2``,
    ``muE1``, ``muE2`` (+ ``_se``), ``mu_total1``, ``mu_total2`` (Widom's local theorem,
    constant in equilibrium), ``muE{i}_bmcsl`` (BMCSL at the local centre densities),
    ``muE{i}_bmcsl_smeared`` (BMCSL at the exclusion-sphere averaged densities) and
    ``muE{i}_virial`` (exact to first order in density), all in units of m1 g R1. The summary
    holds the Eq. 61 test of :func:`eq61_test` and the dilute-region agreement.
    """
    import json

    import pandas as pd

    from analysis.reading.reader import read_frames
    from theory import thermo

    if z_max > lid_height:
        raise ValueError(f"widom.z_max = {z_max} lies above the lid at {lid_height} R1")
    edges = np.arange(0.0, z_max + 1e-9, slab_width)
    wp = widom_profile(
        read_frames(frames_path, step=frame_stride),
        tuple(radii),
        tuple(masses),
        temperature,
        box_width,
        lid_height,
        edges,
        insertions,
        seed,
        n_blocks,
    )
    r = np.asarray(radii, dtype=float)
    nu = _FOUR_PI_3 * (wp.n.T @ r**3)
    ok = np.all(wp.n > 0, axis=0) & (nu < 0.7)
    bm = np.full((2, wp.z.size), np.nan)
    bm[:, ok] = thermo.excess_chemical_potentials(wp.n[:, ok].T, r, temperature).T
    nbar = exclusion_averaged_densities(edges, wp.n, tuple(radii))
    sm = np.full((2, wp.z.size), np.nan)
    for i in range(2):
        nb = nbar[i]
        oki = np.all(nb > 0, axis=0) & (_FOUR_PI_3 * (nb.T @ r**3) < 0.7)
        sm[i, oki] = thermo.excess_chemical_potentials(nb[:, oki].T, r, temperature)[:, i]
    vir = temperature * second_virial_excess(edges, wp.n, tuple(radii))
    # the exclusion sphere of a slab near z_max reaches heights without density data
    for i in range(2):
        cut = wp.z > z_max - (r[i] + r.max())
        sm[i, cut] = np.nan
        vir[i, cut] = np.nan
    table = pd.DataFrame(
        {
            "z": wp.z,
            "n1": wp.n[0],
            "n2": wp.n[1],
            "n1_se": wp.n_se[0],
            "n2_se": wp.n_se[1],
            "nu": nu,
            "P1": wp.P[0],
            "P1_se": wp.P_se[0],
            "P2": wp.P[1],
            "P2_se": wp.P_se[1],
            "successes1": wp.successes[0],
            "successes2": wp.successes[1],
            "muE1": wp.mu_excess[0],
            "muE1_se": wp.mu_excess_se[0],
            "muE2": wp.mu_excess[1],
            "muE2_se": wp.mu_excess_se[1],
            "mu_total1": wp.mu_total[0],
            "mu_total2": wp.mu_total[1],
            "muE1_bmcsl": bm[0],
            "muE2_bmcsl": bm[1],
            "muE1_bmcsl_smeared": sm[0],
            "muE2_bmcsl_smeared": sm[1],
            "muE1_virial": vir[0],
            "muE2_virial": vir[1],
        }
    )
    summary = {
        "case": case,
        "radii": list(radii),
        "masses": list(masses),
        "temperature": temperature,
        "insertions_per_slab_frame_species": insertions,
        "frame_stride": frame_stride,
        "frames": wp.frames,
        "n_blocks": n_blocks,
        "seed": seed,
        "slab_width": slab_width,
        "eq61": eq61_test(
            table,
            radii,
            masses,
            temperature,
            dense_nu_min=dense_nu_min,
            dense_z_min=dense_z_min,
            min_successes=min_successes,
        ),
        "dilute": dilute_agreement(table),
    }
    atomic_write_text(out_csv, table.to_csv(index=False))
    atomic_write_text(out_json, json.dumps(summary, indent=1, default=float))
    return summary


_FOUR_PI_3 = 4.0 * math.pi / 3.0


def dilute_agreement(table, nu_max: float = 0.05, min_successes: int = 1000) -> dict:
    r"""Measured :math:`\mu_i^E` against BMCSL (local and smeared) where :math:`\nu <` ``nu_max``.

    Returns, per species, the number of slabs, :math:`\chi^2` per slab of the measured values
    about each reference (with the insertion standard errors) and the mean relative deviation.
    """
    out = {}
    sel = (table["nu"] < nu_max) & (table["nu"] > 0) & (table["z"] > 2.0)
    for i in (1, 2):
        s = sel & (table[f"successes{i}"] >= min_successes)
        s &= np.isfinite(table[f"muE{i}_se"]) & (table[f"muE{i}_se"] > 0)
        y, se = table.loc[s, f"muE{i}"].to_numpy(), table.loc[s, f"muE{i}_se"].to_numpy()
        row = {"slabs": int(s.sum())}
        for ref in ("bmcsl", "bmcsl_smeared", "virial"):
            m = table.loc[s, f"muE{i}_{ref}"].to_numpy()
            good = np.isfinite(m)
            row[f"chi2_per_slab_{ref}"] = (
                float(np.mean(((y[good] - m[good]) / se[good]) ** 2)) if good.any() else None
            )
            row[f"mean_rel_dev_{ref}"] = (
                float(np.mean(y[good] / m[good] - 1.0)) if good.any() else None
            )
        out[f"species{i}"] = row
    return out


def eq61_test(
    table,
    radii,
    masses,
    temperature: float,
    *,
    dense_nu_min: float,
    dense_z_min: float,
    min_successes: int,
) -> dict:
    r"""The flux-reversal test of Eq. 61 in the dense bottom region of one MC bed.

    Reports, with the right side :math:`1 - \bar m`:

    * ``lhs_measured``: :func:`path_reversal_lhs` of the measured :math:`\mu_i^E` over the dense
      slabs (a derivative along the bed, where :math:`n_2` changes with :math:`n_1`);
    * ``lhs_bmcsl_path``: the same slope of BMCSL :math:`\mu_i^E` at the measured densities;
    * ``lhs_bmcsl_partial``: KMO's partial derivative at :math:`n_2 \to 0`, at the region's mean
      :math:`n_1` (:func:`theory.fluxes.flux_reversal_criterion`), and at the mean :math:`n_2`;
    * ``ln_ratio_slope``: :math:`d\ln(n_1/n_2)/dz` of the MC over the region (positive: the
      small particles are enriched low down, the reversal the MC shows).

    In equilibrium Widom's local theorem makes the measured path slope an identity,
    :math:`-\bar m + d\ln n_2/d\ln n_1`, so ``lhs_measured > rhs`` exactly when the MC's
    :math:`n_2/n_1` grows downward.
    """
    from theory.fluxes import flux_reversal_criterion

    mbar = masses[1] / masses[0]
    s = (table["z"] >= dense_z_min) & (table["nu"] >= dense_nu_min)
    s &= (table["successes1"] >= min_successes) & (table["successes2"] >= min_successes)
    s &= (table["n1"] > 0) & (table["n2"] > 0)
    res = {
        "rhs": 1.0 - mbar,
        "slabs": int(s.sum()),
        "dense_nu_min": dense_nu_min,
        "dense_z_min": dense_z_min,
    }
    if s.sum() < 3:
        res["note"] = "fewer than 3 dense slabs with enough successful insertions"
        return res
    t = table[s]
    var = mbar**2 * t["muE1_se"] ** 2 + t["muE2_se"] ** 2
    w = temperature**2 / var.to_numpy()
    res["z_range"] = [float(t["z"].min()), float(t["z"].max())]
    res["nu_range"] = [float(t["nu"].min()), float(t["nu"].max())]
    res["lhs_measured"], res["lhs_measured_se"] = path_reversal_lhs(
        t["n1"].to_numpy(), t["muE1"].to_numpy(), t["muE2"].to_numpy(), mbar, temperature, w
    )
    res["lhs_bmcsl_path"], _ = path_reversal_lhs(
        t["n1"].to_numpy(),
        t["muE1_bmcsl"].to_numpy(),
        t["muE2_bmcsl"].to_numpy(),
        mbar,
        temperature,
    )
    n1m, n2m = float(t["n1"].mean()), float(t["n2"].mean())
    res["lhs_bmcsl_partial"] = float(flux_reversal_criterion(n1m, radii, masses, 1.0)[0])
    res["lhs_bmcsl_partial_at_n2"] = float(
        flux_reversal_criterion(n1m, radii, masses, 1.0, n2=n2m)[0]
    )
    x = t["z"].to_numpy()
    y = np.log(t["n1"].to_numpy() / t["n2"].to_numpy())
    res["ln_ratio_slope"] = float(np.polyfit(x, y, 1)[0])
    res["mc_shows_reversal"] = bool(res["ln_ratio_slope"] > 0)
    res["measured_predicts_reversal"] = bool(res["lhs_measured"] > res["rhs"])
    res["bmcsl_predicts_reversal"] = bool(res["lhs_bmcsl_partial"] > res["rhs"])
    return res
