r"""Height profiles of particle frames: number densities, volume fraction, u_x and temperature.

The bed is cut into horizontal slabs (bins) of width :math:`\Delta z` along z (normal to the floor
or chute base), :math:`[z_0 + k\Delta z, z_0 + (k+1)\Delta z)`, and each frame contributes

- number densities by centre counting, :math:`\bar n_i = N_i^{slab}/(L_xL_y\Delta z)` [R1⁻³];
- the solids volume fraction from the **exact** sphere–slab intersection volumes (not centre
  counting; a sphere spans several thin bins), :math:`\nu = \sum_j V(j\cap\text{slab})/(L_xL_y
  \Delta z)`, see :func:`sphere_slab_volume`;
- with velocities: the mass-averaged velocity :math:`\mathbf u(z) = \sum m\mathbf c/\sum m` and
  the granular temperature about it (docs/theory.md §0), total and per species,

  .. math::

      \bar T_i(z) = \frac{\sum_{j\in i} m_j|\mathbf c_j-\mathbf u(z)|^2}{3N_i},\qquad
      \bar T(z) = \frac{\sum_i N_i \bar T_i}{\sum_i N_i} = \frac{\langle m|\mathbf c-\mathbf u|^2
      \rangle}{3},

  where the sums run over all particles in the bin in all used frames (so :math:`\mathbf u(z)` is
  the time-averaged local mean flow of the steady state, and fluctuations of the instantaneous
  bin mean count as temperature). Within a bin the mean flow still varies: a shear rate
  :math:`\dot\gamma` adds :math:`\langle m\rangle\dot\gamma^2\Delta z^2/36` to :math:`\bar T`
  (the variance of a uniform height within the bin is :math:`\Delta z^2/12`), so bins must be
  thin where the shear is strong.

Standard errors come from block averaging over frames (:mod:`granseg.stats`): the used frames
(the window of the convergence gate, :func:`analysis.convergence.gate.assess_convergence`) are split
into ``n_blocks`` contiguous blocks, each at least ``block_taus`` correlation times of the slowest
watched series long, each quantity is evaluated from each block's sums, and SE = std(block values,
ddof=1)/sqrt(n_blocks). ln(n1/n2) takes its error from the block covariance of n1 and n2 (delta
method, negative variances clamped to 0). The per-block number densities are written beside the
table (``profiles_blocks.npz``, :func:`read_profile_blocks`), so that an estimator of the whole
profile (the ln(n1/n2) slope,
:func:`analysis.comparison.agreement.ln_ratio_slope`) can take its error from the same blocks.

:class:`ProfileBinner` follows the shape of MDAnalysis's ``AnalysisBase`` (style.md §15):
``run(start, stop, step)`` calls ``_prepare``, ``_single_frame`` per frame and ``_conclude``,
results in ``self.results``; :func:`bin_profiles` is the one call of the ``bin_profiles`` rule.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from itertools import islice
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis.observables.frame import frame_observables
from granseg.engine import engine_kind
from granseg.frames import Frame
from granseg.io import atomic_savez, atomic_write_text, json_default, provenance
from granseg.stats import block_index, block_se

__all__ = [
    "PROFILE_BLOCKS_NAME",
    "PROFILE_COLUMNS",
    "ProfileBinner",
    "ProfileBlocks",
    "bin_profiles",
    "blocks_path_of",
    "read_profile_blocks",
    "read_profiles",
    "slab_volume_profile",
    "sphere_slab_volume",
]

#: Columns of ``profiles.csv`` with their meaning and units (species 1 and 2 shown; other
#: selected species get the same columns with their number).
PROFILE_COLUMNS: dict[str, str] = {
    "z": "bin centre height above the floor/base plane z_origin [R1]",
    "z_lo": "lower edge of the bin [R1]",
    "z_hi": "upper edge of the bin [R1]",
    "n1": "number density of species 1 by centre counting [R1^-3]",
    "n1_se": "block standard error of n1 [R1^-3]",
    "n2": "number density of species 2 [R1^-3]",
    "n2_se": "block standard error of n2 [R1^-3]",
    "count1": "species-1 centres in the bin, summed over the used frames [-]",
    "count2": "species-2 centres in the bin, summed over the used frames [-]",
    "nu": "solids volume fraction from exact sphere-slab intersection volumes [-]",
    "nu_se": "block standard error of nu [-]",
    "ln_ratio": "ln(n1/n2) [-]",
    "ln_ratio_se": "standard error of ln(n1/n2) from the block covariance of n1, n2 [-]",
    "ux": "mass-averaged mean velocity along x (down-slope) [sqrt(g R1)]",
    "ux_se": "block standard error of ux [sqrt(g R1)]",
    "T": "granular temperature <m|c-u(z)|^2>/3 about the local mean velocity [m1 g R1]",
    "T_se": "block standard error of T [m1 g R1]",
    "T1": "species-1 temperature m1<|c-u(z)|^2>/3, u the mixture's mean velocity [m1 g R1]",
    "T1_se": "block standard error of T1 [m1 g R1]",
    "T2": "species-2 temperature [m1 g R1]",
    "T2_se": "block standard error of T2 [m1 g R1]",
    "ux1": "mean x velocity of species 1 [sqrt(g R1)]",
    "ux1_se": "block standard error of ux1 [sqrt(g R1)]",
    "ux2": "mean x velocity of species 2 [sqrt(g R1)]",
    "ux2_se": "block standard error of ux2 [sqrt(g R1)]",
}

_REQUIRED_COLUMNS = ("z", "n1", "n2", "n1_se", "n2_se", "nu", "nu_se")

#: File name of the per-block number densities beside ``profiles.csv``.
PROFILE_BLOCKS_NAME = "profiles_blocks.npz"


class ProfileBlocks:
    """Per-block number densities of a profile table (``profiles_blocks.npz``).

    Indexable like the archive: ``blocks["z"]`` (bin centres, shape (K,)), ``blocks["n1"]``,
    ``blocks["n2"]``, ... (block means of the number density of each species, shape
    (n_blocks, K) [R1^-3]), ``blocks["frames_in_block"]`` (n_blocks,). Equality is identity, so
    that a DataFrame may carry it in ``attrs`` through pandas operations that compare attrs.
    """

    __slots__ = ("_arrays",)

    def __init__(self, arrays: Mapping[str, np.ndarray]) -> None:
        self._arrays = {str(k): np.asarray(v) for k, v in arrays.items()}

    def __getitem__(self, key: str) -> np.ndarray:
        return self._arrays[key]

    def __contains__(self, key: object) -> bool:
        return key in self._arrays

    def keys(self):
        return self._arrays.keys()

    @property
    def n_blocks(self) -> int:
        """Number of blocks."""
        return int(self._arrays["n1"].shape[0])

    def __repr__(self) -> str:
        shapes = {k: v.shape for k, v in self._arrays.items()}
        return f"ProfileBlocks({shapes})"


def blocks_path_of(csv_path: str | os.PathLike) -> Path:
    """Path of the per-block densities written beside a ``profiles.csv``."""
    return Path(csv_path).with_name(PROFILE_BLOCKS_NAME)


def read_profile_blocks(path: str | os.PathLike) -> ProfileBlocks | None:
    """Per-block number densities written by :func:`bin_profiles`, or None when absent.

    Parameters
    ----------
    path : str or os.PathLike
        The ``profiles_blocks.npz`` itself, or the ``profiles.csv`` beside it.
    """
    p = Path(path)
    if p.suffix != ".npz":
        p = blocks_path_of(p)
    if not p.exists():
        return None
    with np.load(p) as npz:
        return ProfileBlocks({k: npz[k] for k in npz.files})


def sphere_slab_volume(
    zc: np.ndarray, radius: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    r"""Volume of the part of a sphere between two horizontal planes (spherical-segment formula).

    With :math:`h` the height relative to the sphere's centre, the volume below :math:`h` is
    :math:`\int_{-R}^{h}\pi(R^2-t^2)\,dt = \pi(R^2h - h^3/3) + \tfrac23\pi R^3`, so

    .. math::

        V = F\bigl(\mathrm{clip}(z_{hi}-z_c, -R, R)\bigr) - F\bigl(\mathrm{clip}(z_{lo}-z_c,
        -R, R)\bigr), \qquad F(h) = \pi\left(R^2h - \frac{h^3}{3}\right).

    Parameters
    ----------
    zc : array_like
        Centre heights [length].
    radius : array_like
        Radii [length].
    lo, hi : array_like
        Lower and upper planes, ``lo <= hi`` [length]. All four arguments broadcast.

    Returns
    -------
    numpy.ndarray
        Intersection volumes [length³]; adjacent slabs sharing a plane add up exactly (the
        telescoping sum of F), and a slab containing the whole sphere gives 4πR³/3.

    Examples
    --------
    >>> round(float(sphere_slab_volume(0.0, 1.0, 0.0, 5.0)), 12) == round(2 * np.pi / 3, 12)
    True
    """
    zc = np.asarray(zc, dtype=float)
    r = np.asarray(radius, dtype=float)
    a = np.clip(np.asarray(lo, dtype=float) - zc, -r, r)
    b = np.clip(np.asarray(hi, dtype=float) - zc, -r, r)
    r2 = r * r
    return np.pi * ((r2 * b - b**3 / 3.0) - (r2 * a - a**3 / 3.0))


def slab_volume_profile(
    z: np.ndarray, radius: np.ndarray, z_origin: float, bin_width: float, n_bins: int
) -> np.ndarray:
    """Sum of sphere–slab intersection volumes per bin, vectorised over particles.

    Each sphere is intersected only with the few bins it spans (at most
    ``ceil(2 R_max / bin_width) + 2``), so the cost is O(N · 2R/Δz), not O(N · n_bins).

    Parameters
    ----------
    z, radius : numpy.ndarray
        Centre heights and radii, shape (N,) [R1].
    z_origin, bin_width : float
        Lower edge of bin 0 and bin width [R1].
    n_bins : int
        Number of bins.

    Returns
    -------
    numpy.ndarray
        Solid volume in each bin, shape (n_bins,) [R1³]. Parts of spheres below the first or
        above the last edge are not counted.
    """
    z = np.asarray(z, dtype=float)
    r = np.asarray(radius, dtype=float)
    out = np.zeros(n_bins)
    if z.size == 0:
        return out
    span = int(math.ceil(2.0 * r.max() / bin_width)) + 2
    k0 = np.floor((z - r - z_origin) / bin_width).astype(np.int64)
    k = k0[:, None] + np.arange(span)[None, :]
    lo = z_origin + k * bin_width
    hi = z_origin + (k + 1) * bin_width
    v = sphere_slab_volume(z[:, None], r[:, None], lo, hi)
    ok = (k >= 0) & (k < n_bins)
    out += np.bincount(k[ok], weights=v[ok], minlength=n_bins)
    return out


def _n_bins(z_origin: float, z_max: float, bin_width: float) -> int:
    n = int(math.ceil((z_max - z_origin) / bin_width - 1e-9))
    if n < 1:
        raise ValueError(f"no bins between z_origin={z_origin} and z_max={z_max}")
    return n


class ProfileBinner:
    """Accumulate height profiles over frames (MDAnalysis ``AnalysisBase`` shape).

    Parameters
    ----------
    frames : sequence or iterable of Frame
        Frames in R1 units (e.g. from :func:`analysis.reading.reader.read_frames`).
    bin_width : float
        Bin width Δz [R1].
    z_max : float
        Bins cover [z_origin, z_max], the last edge rounded up to a whole bin [R1].
    masses : mapping int -> float, optional
        Mass of each species [m1] (1: 1.0, 2: m̄); required for velocities.
    n_blocks : int
        Number of contiguous blocks of frames for the standard errors.
    z_origin : float
        Lower edge of bin 0 (floor or base plane) [R1].
    species : sequence of int
        Species profiled (n_i columns; ν, u and T use these); ln ratio is species[0]/species[1].
    nu_species : sequence of int, optional
        Species whose volume enters ν (default ``species``; e.g. ``(1, 2, 3)`` to include the
        fixed base beads).
    n_frames : int, optional
        Number of frames of ``frames`` (needed when it has no ``len``) to assign blocks.

    Attributes
    ----------
    results : MDAnalysis.analysis.base.Results
        After :meth:`run`: ``bin_edges``, ``z``, ``n`` / ``n_se`` / ``counts`` (dict species ->
        array), ``n_blocks_values`` (dict species -> block means, (n_blocks, K)),
        ``frames_in_block``, ``nu``, ``nu_se``, ``ln_ratio``, ``ln_ratio_se``; with velocities
        ``ux``, ``ux_se``, ``T``, ``T_se`` and per species ``T_i``, ``T_i_se``, ``ux_i``,
        ``ux_i_se`` (dicts); ``n_frames``, ``steps`` (used), ``has_velocities``, ``observables``
        (per-frame :func:`analysis.observables.frame.frame_observables`) and ``table`` (the CSV
        rows).
    """

    def __init__(
        self,
        frames: Iterable[Frame],
        *,
        bin_width: float,
        z_max: float,
        masses: Mapping[int, float] | None = None,
        n_blocks: int = 10,
        z_origin: float = 0.0,
        species: Sequence[int] = (1, 2),
        nu_species: Sequence[int] | None = None,
        n_frames: int | None = None,
    ) -> None:
        if bin_width <= 0:
            raise ValueError("bin_width must be positive")
        if len(species) < 2:
            raise ValueError("need at least two species for the number ratio")
        self._frames = frames
        self.bin_width = float(bin_width)
        self.z_origin = float(z_origin)
        self.n_bins = _n_bins(self.z_origin, float(z_max), self.bin_width)
        self.bin_edges = self.z_origin + self.bin_width * np.arange(self.n_bins + 1)
        self.masses = {int(k): float(v) for k, v in (masses or {}).items()}
        self.n_blocks = int(n_blocks)
        self.species = tuple(int(s) for s in species)
        self.nu_species = tuple(int(s) for s in (nu_species or species))
        if n_frames is None:
            try:
                n_frames = len(frames)  # type: ignore[arg-type]
            except TypeError:
                raise ValueError("frames has no len(): pass n_frames") from None
        self._n_total = int(n_frames)
        # imported here: reading a profile table (most jobs) needs no MDAnalysis
        from MDAnalysis.analysis.base import Results

        self.results = Results()

    # -- AnalysisBase interface ------------------------------------------------------------
    def run(
        self, start: int | None = None, stop: int | None = None, step: int | None = None
    ) -> ProfileBinner:
        """Bin the frames ``range(n_frames)[start:stop:step]``; returns ``self``."""
        used = range(self._n_total)[slice(start, stop, step)]
        self.n_frames = len(used)
        if self.n_frames < 1:
            raise ValueError("no frames to bin")
        if self.n_frames < self.n_blocks or self.n_blocks < 2:
            raise ValueError(
                f"need 2 <= n_blocks <= frames used, got n_blocks={self.n_blocks}"
                f" with {self.n_frames} frames"
            )
        self._block_of = block_index(self.n_frames, self.n_blocks)
        self._prepare()
        first = used.start
        it = iter(self._frames)
        if first:
            it = islice(it, first, None)
        frames = islice(it, 0, None, used.step)
        self._frame_index = 0
        for frame in frames:
            if self._frame_index >= self.n_frames:
                break
            self._single_frame(frame)
            self._frame_index += 1
        if self._frame_index != self.n_frames:
            raise ValueError(f"expected {self.n_frames} frames, got {self._frame_index}")
        self._conclude()
        return self

    def _prepare(self) -> None:
        nb, K, S = self.n_blocks, self.n_bins, len(self.species)
        self._frames_in_block = np.bincount(self._block_of, minlength=nb).astype(float)
        self._dens = np.zeros((nb, S, K))  # sum over frames of N_i/V_slab
        self._count = np.zeros((nb, S, K))  # sum over frames of N_i
        self._vol = np.zeros((nb, K))  # sum over frames of V_solid/V_slab
        self._mass = np.zeros((nb, S, K))  # sum of m
        self._mom = np.zeros((nb, S, 3, K))  # sum of m c
        self._ke2 = np.zeros((nb, S, K))  # sum of m |c|^2
        self._has_vel: bool | None = None
        self._steps: list[int] = []
        self._obs: list[dict[str, float]] = []

    def _single_frame(self, frame: Frame) -> None:
        b = self._block_of[self._frame_index]
        K, dz = self.n_bins, self.bin_width
        has_vel = frame.vel is not None
        if self._has_vel is None:
            self._has_vel = has_vel
            if has_vel:
                missing = [s for s in self.species if s not in self.masses]
                if missing:
                    raise ValueError(f"masses missing for species {missing}")
        elif has_vel != self._has_vel:
            raise ValueError(f"frame at step {frame.step}: velocities present in some frames only")
        box = np.asarray(frame.box, dtype=float)
        area = (box[0, 1] - box[0, 0]) * (box[1, 1] - box[1, 0])
        vslab = area * dz
        types = np.asarray(frame.types)
        z = frame.pos[:, 2]
        k = np.floor((z - self.z_origin) / dz).astype(np.int64)
        inside = (k >= 0) & (k < K)
        for si, s in enumerate(self.species):
            sel = inside & (types == s)
            ks = k[sel]
            cnt = np.bincount(ks, minlength=K).astype(float)
            self._count[b, si] += cnt
            self._dens[b, si] += cnt / vslab
            if has_vel:
                m = self.masses[s]
                c = frame.vel[sel]
                self._mass[b, si] += m * cnt
                for d in range(3):
                    self._mom[b, si, d] += m * np.bincount(ks, weights=c[:, d], minlength=K)
                self._ke2[b, si] += m * np.bincount(ks, weights=(c * c).sum(axis=1), minlength=K)
        nsel = np.isin(types, self.nu_species)
        self._vol[b] += (
            slab_volume_profile(z[nsel], frame.radius[nsel], self.z_origin, dz, K) / vslab
        )
        self._steps.append(int(frame.step))
        if self.masses and all(s in self.masses for s in self.species):
            self._obs.append(frame_observables(frame, self.masses, self.species, self.z_origin))

    def _conclude(self) -> None:
        res = self.results
        nf, fb = self.n_frames, self._frames_in_block
        S = len(self.species)
        res.bin_edges = self.bin_edges
        res.z = 0.5 * (self.bin_edges[:-1] + self.bin_edges[1:])
        res.n_frames = nf
        res.steps = np.asarray(self._steps)
        res.has_velocities = bool(self._has_vel)
        # number densities: block means and their covariance
        n_blk = self._dens / fb[:, None, None]  # (nb, S, K)
        n_mean = self._dens.sum(axis=0) / nf  # (S, K)
        res.n = {s: n_mean[i] for i, s in enumerate(self.species)}
        res.n_blocks_values = {s: n_blk[:, i] for i, s in enumerate(self.species)}
        res.frames_in_block = fb
        res.n_se = {s: block_se(n_blk[:, i]) for i, s in enumerate(self.species)}
        res.counts = {s: self._count.sum(axis=0)[i] for i, s in enumerate(self.species)}
        res.nu = self._vol.sum(axis=0) / nf
        res.nu_se = block_se(self._vol / fb[:, None])
        # ln(n1/n2) with the delta-method error from the block covariance
        a, c = n_blk[:, 0], n_blk[:, 1]
        nb = self.n_blocks
        cov = ((a - a.mean(0)) * (c - c.mean(0))).sum(0) / (nb - 1)
        va, vc = a.var(0, ddof=1), c.var(0, ddof=1)
        n1, n2 = n_mean[0], n_mean[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            ok = (n1 > 0) & (n2 > 0)
            res.ln_ratio = np.where(ok, np.log(n1) - np.log(n2), np.nan)
            var = (va / n1**2 + vc / n2**2 - 2 * cov / (n1 * n2)) / nb
            res.ln_ratio_se = np.where(ok, np.sqrt(np.maximum(var, 0.0)), np.nan)
        if self._has_vel:
            self._conclude_velocities(res, S)
        res.observables = pd.DataFrame(
            self._obs, columns=["step", "ke", "ux", "z_com", "gap", "slope"]
        )
        res.table = self._table()

    @staticmethod
    def _moments(count, mass, mom, ke2):
        """u_x, u_x per species, T and T per species from summed moments (any leading axes).

        count, mass, ke2: (..., S, K); mom: (..., S, 3, K).
        """
        with np.errstate(divide="ignore", invalid="ignore"):
            mtot = mass.sum(axis=-2)  # (..., K)
            u = mom.sum(axis=-3) / mtot[..., None, :]  # (..., 3, K)
            # sum_i m|c-u|^2 = K2 - 2 u.P + |u|^2 M, per species
            up = (u[..., None, :, :] * mom).sum(axis=-2)  # (..., S, K)
            u2 = (u * u).sum(axis=-2)[..., None, :]  # (..., 1, K)
            pec = np.maximum(ke2 - 2 * up + u2 * mass, 0.0)  # clamp round-off
            t_i = pec / (3 * count)
            t = pec.sum(axis=-2) / (3 * count.sum(axis=-2))
            ux_i = mom[..., 0, :] / mass
        return u[..., 0, :], ux_i, t, t_i

    def _conclude_velocities(self, res, S: int) -> None:
        tot = [x.sum(axis=0) for x in (self._count, self._mass, self._mom, self._ke2)]
        ux, ux_i, t, t_i = self._moments(*tot)
        bux, bux_i, bt, bt_i = self._moments(self._count, self._mass, self._mom, self._ke2)
        res.ux, res.ux_se = ux, block_se(bux)
        res.T, res.T_se = t, block_se(bt)
        res.T_i = {s: t_i[i] for i, s in enumerate(self.species)}
        res.T_i_se = {s: block_se(bt_i[:, i]) for i, s in enumerate(self.species)}
        res.ux_i = {s: ux_i[i] for i, s in enumerate(self.species)}
        res.ux_i_se = {s: block_se(bux_i[:, i]) for i, s in enumerate(self.species)}

    def _table(self) -> pd.DataFrame:
        r = self.results
        cols: dict[str, np.ndarray] = {"z": r.z, "z_lo": r.bin_edges[:-1], "z_hi": r.bin_edges[1:]}
        for s in self.species:
            cols[f"n{s}"] = r.n[s]
            cols[f"n{s}_se"] = r.n_se[s]
        for s in self.species:
            cols[f"count{s}"] = r.counts[s]
        cols.update(nu=r.nu, nu_se=r.nu_se, ln_ratio=r.ln_ratio, ln_ratio_se=r.ln_ratio_se)
        if r.has_velocities:
            cols.update(ux=r.ux, ux_se=r.ux_se, T=r.T, T_se=r.T_se)
            for s in self.species:
                cols[f"T{s}"] = r.T_i[s]
                cols[f"T{s}_se"] = r.T_i_se[s]
            for s in self.species:
                cols[f"ux{s}"] = r.ux_i[s]
                cols[f"ux{s}_se"] = r.ux_i_se[s]
        return pd.DataFrame(cols)


def bin_profiles(
    frames_path: str | os.PathLike,
    csv_path: str | os.PathLike,
    meta_path: str | os.PathLike,
    *,
    bin_width: float,
    z_max: float,
    masses: dict[int, float],
    n_blocks: int,
    length_scale: float = 1.0,
    velocity_scale: float = 1.0,
    discard_frames: int | str = 0,
    z_origin: float = 0.0,
    species: Sequence[int] = (1, 2),
    meta: Mapping[str, Any] | None = None,
    nu_species: Sequence[int] | None = None,
    stationarity_z_max: float = 4.0,
    stationarity_rel_tol: float = 0.0,
    times: np.ndarray | None = None,
    convergence: Mapping[str, Any] | None = None,
    convergence_csv: str | os.PathLike | None = None,
    loop_convergence: Mapping[str, Any] | None = None,
    t_min: float | None = None,
    blocks_path: str | os.PathLike | None = None,
    gate: Mapping[str, Any] | None = None,
) -> pd.DataFrame:
    """Bin a dump file into ``profiles.csv`` plus a JSON sidecar (the ``bin_profiles`` rule).

    Every run first goes through the convergence gate
    (:func:`analysis.convergence.gate.assess_convergence` on the per-frame kinetic energy, u_x,
    centre-of-mass height above ``z_origin``, species gap z̄1 − z̄2 and ln(n1/n2) slope); its report
    is recorded in the sidecar under ``convergence`` and its per-frame series in
    ``convergence_csv``. A run that the gate refuses is still binned and recorded ``converged:
    false`` (figures flag it); it is not an error.

    Parameters
    ----------
    frames_path : str or os.PathLike
        Dump file (:mod:`granseg.frames` format, any engine).
    csv_path, meta_path : str or os.PathLike
        Outputs, written atomically (temporary file + ``os.replace``).
    bin_width, z_max, z_origin : float
        Bins [z_origin + kΔz, z_origin + (k+1)Δz) up to z_max [R1, after ``length_scale``].
    masses : dict int -> float
        Species masses [m1] (1: 1.0, 2: m̄).
    n_blocks : int
        Blocks of frames for the standard errors with a fixed ``discard_frames`` (reduced when
        fewer blocks of the gate's minimum length, ``block_taus`` correlation times, fit in the
        window); with ``"auto"``, the fewest blocks (the gate's ``min_blocks``) unless
        ``convergence`` sets it.
    length_scale, velocity_scale : float
        Unit conversion of the dump to R1 and sqrt(g R1) (2 and sqrt(2) for LAMMPS dumps in
        large-diameter units).
    discard_frames : int or "auto"
        Leading frames dropped. ``"auto"``: the analysed window is the gate's (``t_start`` to
        the end) and the standard errors use the gate's blocks, each longer than
        ``block_taus`` correlation times of the slowest watched series.
    species : sequence of int
        Species profiled.
    meta : mapping, optional
        Case metadata for the sidecar (case, seed, parameters, ...).
    nu_species : sequence of int, optional
        Species counted in ν (default ``species``; add 3 to include base beads).
    stationarity_z_max, stationarity_rel_tol : float
        The gate's ``z_max`` and ``rel_tol`` (the relative tolerance applies to the kinetic
        energy, u_x and the centre of mass only).
    times : array_like, optional
        Simulated time of each frame from the start of the run (default: the frame steps).
    convergence : mapping, optional
        Further keyword arguments of :func:`analysis.convergence.gate.assess_convergence`
        (``min_production_taus``, ``max_truncation``, ``transient_taus``, ``block_taus``,
        ``min_blocks``).
    convergence_csv : str or os.PathLike, optional
        Where to write the watched series (one row per frame, ``in_window`` marks the
        analysed frames).
    loop_convergence : mapping, optional
        The engine's own record of convergence (``simulation.json``'s ``convergence`` block);
        recorded beside the gate's, with whether the two agree.
    t_min : float, optional
        Earliest time the gate may use (the engine's ``analysis_start``, e.g. the end of a kick).
    blocks_path : str or os.PathLike, optional
        Where to write the per-block number densities (``z``, ``z_lo``, ``z_hi``,
        ``frames_in_block``, ``n<s>`` of shape (n_blocks, n_bins); :func:`read_profile_blocks`).
    gate : mapping, optional
        The gate's settings resolved once for the case
        (:func:`analysis.convergence.settings.gate_settings`, the same dict the run-until-converged
        loop used), passed whole to the gate; then ``stationarity_z_max``, ``stationarity_rel_tol``
        and ``convergence`` must be left at their defaults. Without it they are resolved here by the
        same function (``n_blocks`` as ``min_blocks`` unless ``convergence`` sets it).

    For a chute case (``meta`` with a chute ``engine`` or ``kind``) the sidecar also records
    whether the window is long enough to check itself
    (:func:`analysis.convergence.gate.window_check` on the gap series of the window):
    ``gap_tau_int``, ``window_frames``, ``window_over_tau_int``, ``short_window`` (window < 10
    τ_int) and ``window_thirds``.

    Returns
    -------
    pandas.DataFrame
        The profile table (one row per bin; columns in :data:`PROFILE_COLUMNS`).
    """
    from analysis.convergence.gate import assess_convergence
    from analysis.convergence.settings import gate_settings
    from analysis.observables.frame import observable_series
    from analysis.reading.reader import load_frames, scan_dump

    index = scan_dump(frames_path)
    n_total = index.n_frames
    # parsed once: the gate's series and the binning of its window use the same frames
    # from the parse cache, or parsed and cached for the later readers (dynamics, insertion)
    all_frames = load_frames(frames_path, length_scale=length_scale, velocity_scale=velocity_scale)
    obs = observable_series(all_frames, masses, species, z_origin=z_origin, times=times)
    if gate is None:
        criteria = {"z_max": stationarity_z_max, **dict(convergence or {})}
        block = {"n_blocks": n_blocks, "stationarity_rel_tol": stationarity_rel_tol}
        gate = gate_settings({**block, "convergence": criteria}, chute=True)
    elif convergence or stationarity_rel_tol or stationarity_z_max != 4.0:
        raise ValueError("bin_profiles: give the gate's settings whole (gate=) or in parts")
    report = assess_convergence(obs["t"].to_numpy(), obs, t_min=t_min, **gate)
    auto = discard_frames == "auto"
    discard, blocks = _analysed_window(report, obs, discard_frames, n_blocks, n_total)
    if not 0 <= discard < n_total:
        raise ValueError(f"{frames_path}: discard_frames={discard} leaves no frames of {n_total}")
    blocks = max(2, min(blocks, n_total - discard))
    binner = ProfileBinner(
        all_frames[discard:],
        bin_width=float(bin_width),
        z_max=z_max,
        masses=masses,
        n_blocks=blocks,
        z_origin=z_origin,
        species=species,
        nu_species=nu_species,
        n_frames=n_total - discard,
    ).run()
    table = binner.results.table
    sidecar = {
        **dict(meta or {}),
        "source": os.fspath(frames_path),
        "converged": report.converged,
        "convergence": _gate_record(report, auto, discard),
        "frames_total": n_total,
        "frames_discarded": discard,
        "frames_used": binner.n_frames,
        "t_first_used": float(obs["t"].iloc[discard]),
        "t_last_used": float(obs["t"].iloc[-1]),
        **_binning_record(binner, length_scale, velocity_scale),
        "steady_state": {
            "discard": discard,
            "criterion": "convergence gate (analysis.convergence.gate.assess_convergence)"
            if auto
            else "fixed discard_frames",
            "converged": report.converged,
        },
        "columns": {c: PROFILE_COLUMNS.get(c, _describe(c)) for c in table.columns},
        "versions": provenance(),
    }
    if loop_convergence is not None:
        sidecar.update(_engine_record(loop_convergence, report.converged))
    if _is_chute_case(meta):
        sidecar.update(_window_record(obs, discard, report.tau_seg))
    series = obs.assign(in_window=np.arange(len(obs)) >= discard)
    if blocks_path is not None:
        _write_blocks(blocks_path, binner)
    _write_profile_outputs(csv_path, meta_path, convergence_csv, table, sidecar, series)
    return table


def _is_chute_case(meta: Mapping[str, Any] | None) -> bool:
    """Whether the case metadata names a chute engine (or kind)."""
    if not meta or (meta.get("kind") is None and meta.get("engine") is None):
        return False
    return engine_kind(meta) == "chute"


def _window_record(obs: pd.DataFrame, discard: int, tau_seg: float | None) -> dict[str, Any]:
    """:func:`analysis.convergence.gate.window_check` of the gap over the analysed window."""
    from analysis.convergence.gate import window_check

    t = obs["t"].to_numpy()[discard:]
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    return window_check(obs["gap"].to_numpy()[discard:], dt, tau_seg=tau_seg)


def _write_blocks(path: str | os.PathLike, binner: ProfileBinner) -> None:
    """The per-block number densities of the binner, atomically (:func:`read_profile_blocks`)."""
    r = binner.results
    arrays = {
        "z": r.z,
        "z_lo": r.bin_edges[:-1],
        "z_hi": r.bin_edges[1:],
        "frames_in_block": r.frames_in_block,
        **{f"n{s}": v for s, v in r.n_blocks_values.items()},
    }
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_savez(path, **arrays)


def _analysed_window(
    report, obs: pd.DataFrame, discard_frames: int | str, n_blocks: int, n_total: int
) -> tuple[int, int]:
    """Frames discarded and blocks for the errors: the gate's, or a fixed ``discard_frames``.

    A fixed window never gets more blocks than blocks of the gate's minimum length (``block_taus``
    correlation times) fit in it.
    """
    if discard_frames == "auto":
        return report.index_start, report.n_blocks
    discard = int(discard_frames)
    blocks = int(n_blocks)
    t_all = obs["t"].to_numpy()
    if 0 <= discard < n_total:
        span = t_all[-1] - t_all[discard] + (t_all[1] - t_all[0] if n_total > 1 else 0.0)
        fit = (
            int(span // report.details["min_block_length"])
            if report.details.get("min_block_length")
            else blocks
        )
        blocks = max(2, min(blocks, fit))
    return discard, blocks


def _gate_record(report, auto: bool, discard: int) -> dict[str, Any]:
    """The gate's report for the sidecar, with where the analysed window came from."""
    conv = report.to_dict()
    conv["window_source"] = "gate" if auto else f"fixed discard_frames = {discard}"
    if not auto:
        conv["note"] = (
            "the analysed window is fixed by discard_frames; the gate's own "
            f"window would start at t = {report.t_start:.6g}"
        )
    return conv


def _binning_record(
    binner: ProfileBinner, length_scale: float, velocity_scale: float
) -> dict[str, Any]:
    """Steps, bins, blocks, species and units of the binning, for the sidecar."""
    return {
        "first_step_used": int(binner.results.steps[0]),
        "last_step_used": int(binner.results.steps[-1]),
        "bin_width": binner.bin_width,
        "z_origin": binner.z_origin,
        "z_max": float(binner.bin_edges[-1]),
        "n_bins": binner.n_bins,
        "n_blocks": binner.n_blocks,
        "species": list(binner.species),
        "nu_species": list(binner.nu_species),
        "masses": {str(k): v for k, v in binner.masses.items()},
        "length_scale": length_scale,
        "velocity_scale": velocity_scale,
        "has_velocities": binner.results.has_velocities,
    }


def _engine_record(loop_convergence: Mapping[str, Any], gate_converged: bool) -> dict[str, Any]:
    """The engine loop's convergence record and whether it agrees with the gate on the frames."""
    loop_conv = dict(loop_convergence)
    out: dict[str, Any] = {"convergence_engine": loop_conv}
    if "converged" in loop_conv:
        agree = bool(loop_conv["converged"]) == gate_converged
        out["convergence_agreement"] = (
            "engine record and gate agree"
            if agree
            else f"DISAGREE: engine record converged = {bool(loop_conv['converged'])}, gate on "
            f"the frames converged = {gate_converged}"
        )
    return out


def _write_profile_outputs(
    csv_path: str | os.PathLike,
    meta_path: str | os.PathLike,
    convergence_csv: str | os.PathLike | None,
    table: pd.DataFrame,
    sidecar: dict[str, Any],
    series: pd.DataFrame,
) -> None:
    """Write the profile table, its sidecar and (if asked) the watched series, atomically."""
    outs = [csv_path, meta_path] + ([convergence_csv] if convergence_csv is not None else [])
    for path in outs:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    if convergence_csv is not None:
        atomic_write_text(convergence_csv, series.to_csv(index=False, float_format="%.10g"))
    atomic_write_text(csv_path, table.to_csv(index=False, float_format="%.10g"))
    atomic_write_text(meta_path, json.dumps(sidecar, indent=2, default=json_default))


def _describe(col: str) -> str:
    """Description of a column of a species other than 1 and 2 (e.g. n3)."""
    for base in ("n", "count", "T", "ux"):
        if col.startswith(base):
            rest = col[len(base) :]
            num = rest.removesuffix("_se")
            if num.isdigit():
                key = base + "1" + rest[len(num) :]
                return (
                    PROFILE_COLUMNS[key]
                    .replace("species 1", f"species {num}")
                    .replace("species-1", f"species-{num}")
                )
    return ""


def read_profiles(
    csv_path: str | os.PathLike, meta_path: str | os.PathLike | None = None
) -> pd.DataFrame:
    """Read a ``profiles.csv`` written by :func:`bin_profiles`.

    Parameters
    ----------
    csv_path : str or os.PathLike
        The profile table.
    meta_path : str or os.PathLike, optional
        Its JSON sidecar; by default ``csv_path`` with suffix ``.json`` when that exists. Its
        content is put in ``DataFrame.attrs["meta"]``.

    Returns
    -------
    pandas.DataFrame
        One row per bin.

    Raises
    ------
    ValueError
        If a required column (``z n1 n2 n1_se n2_se nu nu_se``) is missing.
    """
    df = pd.read_csv(csv_path)
    missing = [c for c in _REQUIRED_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"{csv_path}: not a profile table, missing columns {missing}")
    mp = Path(meta_path) if meta_path is not None else Path(csv_path).with_suffix(".json")
    if mp.exists():
        df.attrs["meta"] = json.loads(mp.read_text())
    return df
