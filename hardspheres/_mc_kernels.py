"""numba kernels of the hard-sphere Metropolis Monte Carlo (private; see :mod:`hardspheres.mc`).

Plain float64/int64 arrays in, no allocation in the hot path. Conventions shared by every
kernel:

- ``pos`` (N, 3) float64, x and y in [0, L) (periodic), z between the floor z = 0 and the
  lid z = H; ``radius`` (N,) float64; ``species`` (N,) int64 in {0, 1} (species 1 and 2).
- The state comes in bundles (typed namedtuples, passed to the compiled code at no cost):
  :class:`MCSystem` (the particles), :class:`MCBox` (box and chain parameters) and the
  :class:`granseg.cells.Grid` / :class:`granseg.cells.CellList` of the shared cell list. Cell
  widths are at least the largest contact distance 2 R_max, so every contact partner of a
  particle lies in the 27 cells around its own (x, y periodic; z clipped at floor and lid).
- Overlap means ``d^2 < (R_i + R_k)^2`` with the minimum-image distance in x and y (exact
  contact is allowed, as for hard spheres).
- Randomness comes only from the ``numpy.random.Generator`` passed in (numba advances its
  real bit-generator state, so the caller can checkpoint ``rng.bit_generator.state``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from granseg import cells as C

__all__: list[str] = []  # private module: the public API is hardspheres.mc


class MCSystem(NamedTuple):
    """The particles of the chain (arrays; ``pos`` is moved in place)."""

    pos: np.ndarray  # (N, 3) float64
    radius: np.ndarray  # (N,) float64
    species: np.ndarray  # (N,) int64 in {0, 1}
    masses: np.ndarray  # (2,) float64, per species
    delta: np.ndarray  # (2,) float64, displacement step per species
    idx1: np.ndarray  # int64, the particles of species 1
    idx2: np.ndarray  # int64, the particles of species 2


class MCBox(NamedTuple):
    """Box width L (x, y periodic), lid height H, temperature and swap fraction (floats)."""

    box_l: float
    lid_h: float
    temperature: float
    swap_fraction: float


# stats (int64) layout, accumulated by mc_sweeps
ST_DISP_TRIAL = 0  # + species (0, 1)
ST_DISP_ACC = 2  # + species (0, 1)
ST_SWAP_TRIAL = 4
ST_SWAP_ACC = 5
N_STATS = 6


@njit(cache=True)
def count_overlaps_bruteforce(pos, radius, box_l):
    """Number of overlapping pairs by the O(N^2) all-pairs loop (independent of cells)."""
    n = pos.shape[0]
    half = 0.5 * box_l
    count = 0
    for i in range(n - 1):
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        ri = radius[i]
        for j in range(i + 1, n):
            dx = xi - pos[j, 0]
            if dx > half:
                dx -= box_l
            elif dx < -half:
                dx += box_l
            dy = yi - pos[j, 1]
            if dy > half:
                dy -= box_l
            elif dy < -half:
                dy += box_l
            dz = zi - pos[j, 2]
            sig = ri + radius[j]
            if dx * dx + dy * dy + dz * dz < sig * sig:
                count += 1
    return count


@njit(cache=True, _nrt=False)  # no allocation; without the NRT no refcounts on the bundles
def mc_sweeps(system, box, grid, cells, n_sweeps, rng, stats, top, ztrace):
    r"""Run ``n_sweeps`` sweeps of N trial moves each, in place.

    Each trial is, with probability ``swap_fraction`` (when both species are present), an
    identity swap of a uniformly chosen unlike pair (i in species 1, k in species 2, which
    exchange positions), otherwise a displacement of a uniformly chosen particle by a uniform
    vector in the cube [-delta_s, delta_s]^3. Acceptance (docs/theory.md §6, Eqs. 56a, 56b):

    .. math::

        P_\mathrm{disp} = \min\left(1, e^{-\bar m_i \Delta\bar z/\bar T}\right),

        P_\mathrm{int} = \min\left(1, e^{-(\bar m_i - \bar m_k)(\bar z_k - \bar z_i)/\bar T}\right),

    times the indicator of no overlap and no wall crossing (floor z >= R, lid z <= H - R);
    a swap is overlap-checked for both particles at their new positions.

    ``stats`` (int64, length N_STATS) accumulates trials/acceptances; ``top`` (float64,
    length 1) holds the highest sphere top z_i + R_i reached by an accepted move;
    ``ztrace`` (at least n_sweeps x 2) receives the mean height of each species after each
    sweep (NaN for an absent species).

    The state comes in bundles: ``system`` (:class:`MCSystem`, moved in place), ``box``
    (:class:`MCBox`), the cell geometry ``grid`` and the lists ``cells`` (kept up to date) of
    :mod:`granseg.cells`.
    """
    pos = system.pos
    radius = system.radius
    species = system.species
    masses = system.masses
    delta = system.delta
    idx1 = system.idx1
    idx2 = system.idx2
    box_l = box.box_l
    lid_h = box.lid_h
    n = pos.shape[0]
    n1 = idx1.shape[0]
    n2 = idx2.shape[0]
    p_swap = box.swap_fraction if (n1 > 0 and n2 > 0) else 0.0
    inv_t = 1.0 / box.temperature
    dm = masses[0] - masses[1]
    for sweep in range(n_sweeps):
        for _trial in range(n):
            if p_swap > 0.0 and rng.random() < p_swap:
                # --- identity swap of an unlike pair (i: species 1, k: species 2) ---
                stats[ST_SWAP_TRIAL] += 1
                a = int(rng.random() * n1)
                if a >= n1:
                    a = n1 - 1
                b = int(rng.random() * n2)
                if b >= n2:
                    b = n2 - 1
                i = idx1[a]
                k = idx2[b]
                zi = pos[i, 2]
                zk = pos[k, 2]
                ri = radius[i]
                rk = radius[k]
                # walls: i goes to z_k, k goes to z_i
                if zk < ri or zk > lid_h - ri or zi < rk or zi > lid_h - rk:
                    continue
                # Metropolis: Delta U / T = (m_i - m_k)(z_k - z_i) / T   (Eq. 56b)
                arg = dm * (zk - zi) * inv_t
                if arg > 0.0:
                    if rng.random() >= math.exp(-arg):
                        continue
                if ri != rk:
                    # the i-k distance is unchanged by the exchange; check both against others
                    if C.sphere_overlaps(
                        pos[k, 0], pos[k, 1], zk, ri, i, k, pos, radius, grid, cells, box_l
                    ):
                        continue
                    if C.sphere_overlaps(
                        pos[i, 0], pos[i, 1], zi, rk, i, k, pos, radius, grid, cells, box_l
                    ):
                        continue
                # accept: exchange positions and cells
                for d in range(3):
                    t = pos[i, d]
                    pos[i, d] = pos[k, d]
                    pos[k, d] = t
                ci = cells.cell_of[i]
                ck = cells.cell_of[k]
                if ci != ck:
                    C.remove(cells, i)
                    C.remove(cells, k)
                    C.insert(cells, i, ck)
                    C.insert(cells, k, ci)
                stats[ST_SWAP_ACC] += 1
                if zk + ri > top[0]:
                    top[0] = zk + ri
                if zi + rk > top[0]:
                    top[0] = zi + rk
            else:
                # --- single-particle displacement ---
                i = int(rng.random() * n)
                if i >= n:
                    i = n - 1
                s = species[i]
                stats[ST_DISP_TRIAL + s] += 1
                dl = delta[s]
                # dz first: a wall or gravity rejection then costs no further draws
                dz = (2.0 * rng.random() - 1.0) * dl
                ri = radius[i]
                zn = pos[i, 2] + dz
                if zn < ri or zn > lid_h - ri:
                    continue
                # Metropolis on gravity first (cheap): exp(-m_i dz / T)   (Eq. 56a)
                if dz > 0.0:
                    if rng.random() >= math.exp(-masses[s] * dz * inv_t):
                        continue
                dx = (2.0 * rng.random() - 1.0) * dl
                dy = (2.0 * rng.random() - 1.0) * dl
                xn = pos[i, 0] + dx
                if xn >= box_l:
                    xn -= box_l
                elif xn < 0.0:
                    xn += box_l
                if xn >= box_l:  # round-off of a tiny negative + L
                    xn = 0.0
                yn = pos[i, 1] + dy
                if yn >= box_l:
                    yn -= box_l
                elif yn < 0.0:
                    yn += box_l
                if yn >= box_l:
                    yn = 0.0
                if C.sphere_overlaps(xn, yn, zn, ri, i, i, pos, radius, grid, cells, box_l):
                    continue
                pos[i, 0] = xn
                pos[i, 1] = yn
                pos[i, 2] = zn
                stats[ST_DISP_ACC + s] += 1
                c = C.cell_index(
                    grid,
                    C.cell_coord(grid, 0, xn),
                    C.cell_coord(grid, 1, yn),
                    C.cell_coord(grid, 2, zn),
                )
                if c != cells.cell_of[i]:
                    C.remove(cells, i)
                    C.insert(cells, i, c)
                if zn + ri > top[0]:
                    top[0] = zn + ri
        # per-sweep mean height of each species (centre-of-mass trace)
        s0 = 0.0
        s1 = 0.0
        for j in range(n):
            if species[j] == 0:
                s0 += pos[j, 2]
            else:
                s1 += pos[j, 2]
        ztrace[sweep, 0] = s0 / n1 if n1 > 0 else np.nan
        ztrace[sweep, 1] = s1 / n2 if n2 > 0 else np.nan


@njit(cache=True)
def _cells_stamp():  # pragma: no cover - compiled
    """The granseg.cells version these kernels were compiled against."""
    return C.STAMP


C.refresh_dependents(globals())
