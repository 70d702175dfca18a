"""numba kernels of the hard-sphere Metropolis Monte Carlo (private; see :mod:`hardspheres.mc`).

Plain float64/int64 arrays in, no allocation in the hot path. Conventions shared by every
kernel:

- ``pos`` (N, 3) float64, x and y in [0, L) (periodic), z between the floor z = 0 and the
  lid z = H; ``radius`` (N,) float64; ``species`` (N,) int64 in {0, 1} (species 1 and 2).
- Cell list as doubly linked lists: ``head`` (ncx*ncy*ncz,) int64, ``nxt``/``prv`` (N,) int64
  (-1 terminates), ``cell_of`` (N,) int64. Cell widths ``w = (wx, wy, wz)`` are at least the
  largest contact distance 2 R_max, so every contact partner of a particle lies in the 27
  cells around its own (x, y periodic; z clipped at the floor and lid). Cell index
  ``c = (cz * ncy + cy) * ncx + cx``.
- Overlap means ``d^2 < (R_i + R_k)^2`` with the minimum-image distance in x and y (exact
  contact is allowed, as for hard spheres).
- Randomness comes only from the ``numpy.random.Generator`` passed in (numba advances its
  real bit-generator state, so the caller can checkpoint ``rng.bit_generator.state``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__: list[str] = []  # private module: the public API is hardspheres.mc

# stats (int64) layout, accumulated by mc_sweeps
ST_DISP_TRIAL = 0  # + species (0, 1)
ST_DISP_ACC = 2  # + species (0, 1)
ST_SWAP_TRIAL = 4
ST_SWAP_ACC = 5
N_STATS = 6


@njit(cache=True)
def cell_coords(x, y, z, ncx, ncy, ncz, wx, wy, wz):
    """Cell coordinates (cx, cy, cz) of a point; x, y in [0, L), z in [0, H]."""
    cx = int(x / wx)
    cy = int(y / wy)
    cz = int(z / wz)
    if cx >= ncx:
        cx = ncx - 1
    if cy >= ncy:
        cy = ncy - 1
    if cz >= ncz:
        cz = ncz - 1
    if cz < 0:
        cz = 0
    return cx, cy, cz


@njit(cache=True)
def build_cells(pos, head, nxt, prv, cell_of, ncx, ncy, ncz, wx, wy, wz):
    """Fill the linked-list cell structure from scratch."""
    head[:] = -1
    n = pos.shape[0]
    for i in range(n):
        cx, cy, cz = cell_coords(pos[i, 0], pos[i, 1], pos[i, 2], ncx, ncy, ncz, wx, wy, wz)
        c = (cz * ncy + cy) * ncx + cx
        cell_of[i] = c
        prv[i] = -1
        nxt[i] = head[c]
        if head[c] >= 0:
            prv[head[c]] = i
        head[c] = i


@njit(cache=True)
def _cell_remove(i, head, nxt, prv, cell_of):
    c = cell_of[i]
    p = prv[i]
    q = nxt[i]
    if p >= 0:
        nxt[p] = q
    else:
        head[c] = q
    if q >= 0:
        prv[q] = p


@njit(cache=True)
def _cell_insert(i, c, head, nxt, prv, cell_of):
    cell_of[i] = c
    prv[i] = -1
    h = head[c]
    nxt[i] = h
    if h >= 0:
        prv[h] = i
    head[c] = i


@njit(cache=True)
def _overlaps_at(
    x, y, z, ri, skip1, skip2, pos, radius, head, nxt, ncx, ncy, ncz, wx, wy, wz, box_l
):
    """True if a sphere of radius ri at (x, y, z) overlaps any particle but skip1, skip2."""
    half = 0.5 * box_l
    cx, cy, cz = cell_coords(x, y, z, ncx, ncy, ncz, wx, wy, wz)
    z0 = cz - 1 if cz > 0 else 0
    z1 = cz + 1 if cz < ncz - 1 else ncz - 1
    # with fewer than 3 cells along a periodic axis, visit each cell once
    if ncx >= 3:
        nx = 3
    else:
        nx = ncx
    if ncy >= 3:
        ny = 3
    else:
        ny = ncy
    for kz in range(z0, z1 + 1):
        for jy in range(ny):
            if ny == 3:
                ky = cy - 1 + jy
                if ky < 0:
                    ky += ncy
                elif ky >= ncy:
                    ky -= ncy
            else:
                ky = jy
            base = (kz * ncy + ky) * ncx
            for jx in range(nx):
                if nx == 3:
                    kx = cx - 1 + jx
                    if kx < 0:
                        kx += ncx
                    elif kx >= ncx:
                        kx -= ncx
                else:
                    kx = jx
                j = head[base + kx]
                while j >= 0:
                    if j != skip1 and j != skip2:
                        dz = z - pos[j, 2]
                        sig = ri + radius[j]
                        sig2 = sig * sig
                        dz2 = dz * dz
                        if dz2 < sig2:
                            dx = x - pos[j, 0]
                            if dx > half:
                                dx -= box_l
                            elif dx < -half:
                                dx += box_l
                            dxz = dx * dx + dz2
                            if dxz < sig2:
                                dy = y - pos[j, 1]
                                if dy > half:
                                    dy -= box_l
                                elif dy < -half:
                                    dy += box_l
                                if dxz + dy * dy < sig2:
                                    return True
                    j = nxt[j]
    return False


@njit(cache=True)
def overlaps_at(
    x, y, z, ri, skip1, skip2, pos, radius, head, nxt, ncx, ncy, ncz, wx, wy, wz, box_l
):
    """Public-to-the-package wrapper of the cell-list overlap query (used by tests)."""
    return _overlaps_at(
        x, y, z, ri, skip1, skip2, pos, radius, head, nxt, ncx, ncy, ncz, wx, wy, wz, box_l
    )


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


@njit(cache=True)
def mc_sweeps(
    pos,
    radius,
    species,
    masses,
    delta,
    idx1,
    idx2,
    box_l,
    lid_h,
    temperature,
    swap_fraction,
    n_sweeps,
    head,
    nxt,
    prv,
    cell_of,
    ncx,
    ncy,
    ncz,
    wx,
    wy,
    wz,
    rng,
    stats,
    top,
    ztrace,
):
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
    """
    n = pos.shape[0]
    n1 = idx1.shape[0]
    n2 = idx2.shape[0]
    p_swap = swap_fraction if (n1 > 0 and n2 > 0) else 0.0
    inv_t = 1.0 / temperature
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
                    if _overlaps_at(
                        pos[k, 0],
                        pos[k, 1],
                        zk,
                        ri,
                        i,
                        k,
                        pos,
                        radius,
                        head,
                        nxt,
                        ncx,
                        ncy,
                        ncz,
                        wx,
                        wy,
                        wz,
                        box_l,
                    ):
                        continue
                    if _overlaps_at(
                        pos[i, 0],
                        pos[i, 1],
                        zi,
                        rk,
                        i,
                        k,
                        pos,
                        radius,
                        head,
                        nxt,
                        ncx,
                        ncy,
                        ncz,
                        wx,
                        wy,
                        wz,
                        box_l,
                    ):
                        continue
                # accept: exchange positions and cells
                for d in range(3):
                    t = pos[i, d]
                    pos[i, d] = pos[k, d]
                    pos[k, d] = t
                ci = cell_of[i]
                ck = cell_of[k]
                if ci != ck:
                    _cell_remove(i, head, nxt, prv, cell_of)
                    _cell_remove(k, head, nxt, prv, cell_of)
                    _cell_insert(i, ck, head, nxt, prv, cell_of)
                    _cell_insert(k, ci, head, nxt, prv, cell_of)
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
                if _overlaps_at(
                    xn, yn, zn, ri, i, i, pos, radius, head, nxt, ncx, ncy, ncz, wx, wy, wz, box_l
                ):
                    continue
                pos[i, 0] = xn
                pos[i, 1] = yn
                pos[i, 2] = zn
                stats[ST_DISP_ACC + s] += 1
                cx, cy, cz = cell_coords(xn, yn, zn, ncx, ncy, ncz, wx, wy, wz)
                c = (cz * ncy + cy) * ncx + cx
                if c != cell_of[i]:
                    _cell_remove(i, head, nxt, prv, cell_of)
                    _cell_insert(i, c, head, nxt, prv, cell_of)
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
