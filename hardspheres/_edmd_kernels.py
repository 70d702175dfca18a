"""Numba kernels of the event-driven molecular dynamics engine (:mod:`hardspheres.edmd`).

Private. The state comes in a few bundles, typed namedtuples of float64/int64 arrays that
numba passes to compiled code at no cost: :class:`Particles` (base states and per-particle
bookkeeping), :class:`Events` (predictions and the heap), :class:`Boundary` (geometry, base
beads, restitution), :class:`Tally` (statistics), and the cell grid and linked lists of
:mod:`granseg.cells` (the cell list shared with the Monte Carlo and the Widom insertions).
The public wrapper validates the inputs, allocates every array once and bundles them.

Algorithm (Lubachevsky-style delayed states, one event per particle)
--------------------------------------------------------------------
Each particle i stores a *base state* (position ``pos[i]``, velocity ``vel[i]``, local time
``tl[i]``) and moves on the exact free flight

.. math::

    \\mathbf r_i(t) = \\mathbf P_i + \\mathbf V_i\\,(t-t_i) + \\tfrac12\\mathbf a\\,(t-t_i)^2,
    \\qquad \\mathbf v_i(t) = \\mathbf V_i + \\mathbf a\\,(t-t_i),

with one acceleration :math:`\\mathbf a` for all particles (gravity; zero in a periodic box).
A base state changes only when the particle's velocity changes (a collision), or by a
period when it crosses a periodic face. Each particle keeps

* a *candidate*: its earliest predicted collision (pair, fixed base bead, floor, lid) with
  the partner's collision counter at prediction time, and
* its three cell-face crossing times (per axis).

Its event time ``ev_t[i]`` is the smaller of the two, kept in an indexed binary min-heap of
the N particles (``heap``/``hpos``). A popped pair event whose partner's counter changed
since the prediction is stale (lazy invalidation): the particle is simply re-predicted.
After a collision both partners are re-predicted against the 27 neighbouring cells; after a
cell crossing only the 9 newly adjacent cells are scanned and merged with the kept
candidate (which stays exact: the trajectory did not change), so no event is ever rebuilt
globally.

Exact predictions
-----------------
* Pairs (equal acceleration cancels): :math:`|\\mathbf r+\\mathbf v t|=\\sigma`, the smaller
  root of a quadratic in the cancellation-free form
  :math:`t=(r^2-\\sigma^2)/(-b+\\sqrt{b^2-v^2(r^2-\\sigma^2)})`,
  :math:`b=\\mathbf r\\cdot\\mathbf v<0`.
* Fixed bead: :math:`f(t)=|\\mathbf d+\\mathbf v t+\\tfrac12\\mathbf a t^2|^2-\\sigma^2`, a quartic.
  It is searched only on the window up to the particle's next cell crossing or earlier
  candidate (after either, the particle is re-predicted, so nothing can be missed). On the
  window, the roots of :math:`f''` (a quadratic) split it into pieces where :math:`f'` is
  monotone; bracketed roots of :math:`f'` then split it into pieces where :math:`f` is
  monotone, and the first piece on which :math:`f` goes from positive to non-positive
  holds the first contact, found by safeguarded Newton–bisection. The earliest root can
  therefore not be skipped. A cheap bounding-box test rejects most beads first.
* Planes (floor, lid) and cell faces under gravity: the unique upward (downward) crossing
  of a level by a parabola, :math:`t=2D/(v+\\sqrt{v^2+2aD})` for v >= 0 and
  :math:`t=(\\sqrt{v^2+2aD}-v)/a` for v < 0 (both free of cancellation).

Safety
------
Overlapping pairs that approach (roundoff) collide at once (``t = 0``); receding ones are
left alone. A pair whose last velocity change was their mutual collision is skipped (with
linear relative motion they can never meet again). Collision executions measure the actual
gap and count overlaps (``S_OVERLAP``, worst relative overlap in ``F_MAXOVER``).
Inelastic collapse is prevented by the TC model (Luding & McNamara, Granular Matter 1, 113
(1998)): a collision is elastic when either partner collided less than ``t_c`` ago
(``S_TC`` counts them).

Compilation: every kernel is ``@njit(cache=True)``; small helpers are inlined at the numba
IR level, and all kernels run without the NRT (they never allocate) and with
``error_model="numpy"`` (no Python division checks): together 3–5x faster than the plain
decorator, with bit-identical, deterministic results.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from granseg import cells as C

__all__ = [
    "K_NONE",
    "K_PAIR",
    "K_BEAD",
    "K_FLOOR",
    "K_LID",
    "S_PAIR",
    "S_BEAD",
    "S_FLOOR",
    "S_LID",
    "S_CROSS",
    "S_STALE",
    "S_TC",
    "S_OVERLAP",
    "S_GRAZE",
    "N_STATS",
    "F_VIRIAL",
    "F_ELOSS",
    "F_MAXOVER",
    "F_BASE_DE",
    "F_BASE_DPX",
    "F_BASE_VX",
    "F_BASE_N",
    "N_FSTATS",
    "Particles",
    "Events",
    "Boundary",
    "Tally",
    "run_events",
    "rebuild",
    "sync_all",
    "overlap_report",
]

INF = np.inf

# candidate kinds
K_NONE = -1
K_PAIR = 0
K_BEAD = 1
K_FLOOR = 2
K_LID = 3

# integer statistics
S_PAIR = 0  # executed pair collisions
S_BEAD = 1  # executed particle-bead collisions
S_FLOOR = 2  # executed floor collisions
S_LID = 3  # executed lid collisions
S_CROSS = 4  # cell crossings
S_STALE = 5  # stale (invalidated) pair events popped
S_TC = 6  # collisions made elastic by the TC rule
S_OVERLAP = 7  # collisions executed with a relative overlap > 1e-9
S_GRAZE = 8  # pair/bead events found receding at execution (no impulse)
N_STATS = 9

# float statistics
F_VIRIAL = 0  # sum over pair collisions of r_ij . Delta p_i  [m1 R1^2 / t]
F_ELOSS = 1  # kinetic energy dissipated in collisions [m1 g R1]
F_MAXOVER = 2  # largest relative overlap 1 - r/sigma met at an execution
# exchange with the base (beads and floor), for the fluctuation-energy flux through the base:
F_BASE_DE = 3  # kinetic energy change of the particles in base collisions (<= 0) [m1 g R1]
F_BASE_DPX = 4  # x-momentum given to the particles in base collisions (< 0: drag) [m1 sqrt(g R1)]
F_BASE_VX = 5  # sum of the pre-collision u_x of the particles in executed base collisions
F_BASE_N = 6  # number of those collisions (float)
N_FSTATS = 7

# float geometry layout: L(3) lo(3) w(3) a(3) z_floor z_lid t_c bead_radius
G_L = 0
G_LO = 3
G_W = 6
G_A = 9
G_ZF = 12
G_ZL = 13
G_TC = 14
G_RB = 15
# int geometry layout: nc(3) periodic(3) has_floor has_lid
I_NC = 0
I_PER = 3
I_FLOOR = 6
I_LID = 7

_OVERLAP_TOL = 1e-9


# ----------------------------------------------------------------------------- state bundles
class Particles(NamedTuple):
    """Per-particle state: base states, properties, collision bookkeeping, cell coordinates."""

    pos: np.ndarray  # (N, 3) base positions P_i
    vel: np.ndarray  # (N, 3) base velocities V_i
    tl: np.ndarray  # (N,) local times t_i of the base states
    tcoll: np.ndarray  # (N,) time of the last collision (TC model)
    radius: np.ndarray  # (N,)
    mass: np.ndarray  # (N,)
    species: np.ndarray  # (N,) int64 in {0, 1}
    cnt: np.ndarray  # (N,) int64 collision counters (lazy invalidation)
    lastp: np.ndarray  # (N,) int64 last pair partner (-1: none)
    cell: np.ndarray  # (N, 3) int64 cell coordinates


class Events(NamedTuple):
    """Per-particle predictions and the event heap."""

    cand_t: np.ndarray  # (N,) time of the candidate collision
    cand_k: np.ndarray  # (N,) int64 its kind (K_*)
    cand_p: np.ndarray  # (N,) int64 its partner (particle or bead)
    cand_c: np.ndarray  # (N,) int64 the partner's counter at prediction
    cross_t: np.ndarray  # (N, 3) cell-face crossing times per axis
    cross_s: np.ndarray  # (N, 3) int64 their directions (+1/-1)
    ev_t: np.ndarray  # (N,) event time: min of candidate and crossings
    ev_kind: np.ndarray  # (N,) int64 -1: the candidate, d >= 0: a crossing along axis d
    heap: np.ndarray  # (N,) int64 min-heap of particles by ev_t
    hpos: np.ndarray  # (N,) int64 position of each particle in the heap


class Boundary(NamedTuple):
    """Geometry (``geo``/``igeo`` layouts G_*/I_*), base beads (CSR lists per (x, y) column of
    cells) and restitution coefficients."""

    geo: np.ndarray  # (16,) float geometry
    igeo: np.ndarray  # (8,) int geometry
    beads: np.ndarray  # (M, 3) bead positions
    bead_start: np.ndarray  # (ncx * ncy + 1,) int64 CSR offsets (length 1: no beads)
    bead_list: np.ndarray  # (M,) int64 beads sorted by column
    e_pair: np.ndarray  # (2, 2) pair restitution by species
    e_base: np.ndarray  # (2,) against the base (beads, floor)
    e_lid: np.ndarray  # (2,) against the lid


class Tally(NamedTuple):
    """Accumulated statistics: ``stats`` (int64, S_*) and ``fstats`` (float, F_*)."""

    stats: np.ndarray
    fstats: np.ndarray


# ----------------------------------------------------------------------------- heap
@njit(cache=True, _nrt=False, error_model="numpy")
def _sift_up(heap, hpos, key, p):
    i = heap[p]
    ki = key[i]
    while p > 0:
        q = (p - 1) >> 1
        j = heap[q]
        if key[j] <= ki:
            break
        heap[p] = j
        hpos[j] = p
        p = q
    heap[p] = i
    hpos[i] = p


@njit(cache=True, _nrt=False, error_model="numpy")
def _sift_down(heap, hpos, key, p, n):
    i = heap[p]
    ki = key[i]
    while True:
        c = 2 * p + 1
        if c >= n:
            break
        if c + 1 < n and key[heap[c + 1]] < key[heap[c]]:
            c += 1
        j = heap[c]
        if key[j] >= ki:
            break
        heap[p] = j
        hpos[j] = p
        p = c
    heap[p] = i
    hpos[i] = p


@njit(cache=True, _nrt=False, error_model="numpy")
def _heap_update(heap, hpos, key, i):
    p = hpos[i]
    if p > 0 and key[heap[(p - 1) >> 1]] > key[i]:
        _sift_up(heap, hpos, key, p)
    else:
        _sift_down(heap, hpos, key, p, heap.shape[0])


# ----------------------------------------------------------------------------- geometry
@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _exit_up(D, v, a):
    """Time until x(t) = x0 + v t + a t^2/2 crosses x0 + D upward (x' > 0); inf if never.

    D <= 0 means the particle is at or past the level (roundoff): it leaves now if moving
    up, else when it comes back up (a > 0), else never.
    """
    if D <= 0.0:
        if v > 0.0:
            return 0.0
        if a > 0.0:
            return -2.0 * v / a
        return INF
    disc = v * v + 2.0 * a * D
    if disc < 0.0:
        return INF
    sq = np.sqrt(disc)
    if v >= 0.0:
        s = v + sq
        if s <= 0.0:
            return INF
        return 2.0 * D / s
    # moving away (v < 0): only a > 0 brings it back; (sq - v)/a avoids the cancellation
    # of v + sq that would lose a return trip starting at the level (D ~ 0)
    if a <= 0.0:
        return INF
    return (sq - v) / a


@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _cell_lo_hi(grid, d, c):
    """Faces of cell c along axis d (+-inf at the outer faces of a bounded axis)."""
    lo = grid.lo[d] + c * grid.w[d]
    hi = lo + grid.w[d]
    if not grid.periodic[d]:
        if c == 0:
            lo = -INF
        if c == grid.n[d] - 1:
            hi = INF
    return lo, hi


@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _cross_dim(x, v, a, lo, hi):
    """Next exit time through the faces lo/hi of one axis and its direction (+1/-1)."""
    tu = INF
    if hi < INF:
        tu = _exit_up(hi - x, v, a)
    td = INF
    if lo > -INF:
        td = _exit_up(x - lo, -v, -a)
    if tu <= td:
        return tu, 1
    return td, -1


@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _wrap(dx, L, per):
    # one image shift suffices: every stored coordinate lies within one period of the box
    if per:
        if dx > 0.5 * L:
            return dx - L
        if dx < -0.5 * L:
            return dx + L
    return dx


# ----------------------------------------------------------------------------- predictions
@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _pair_time(dx, dy, dz, dvx, dvy, dvz, sig):
    """Time to contact of two spheres in linear relative motion, inf if none; 0 if they
    overlap (roundoff) and approach."""
    b = dx * dvx + dy * dvy + dz * dvz
    if b >= 0.0:
        return INF
    dv2 = dvx * dvx + dvy * dvy + dvz * dvz
    c = dx * dx + dy * dy + dz * dz - sig * sig
    disc = b * b - dv2 * c
    if disc < 0.0:
        return INF
    if c <= 0.0:
        return 0.0
    return c / (-b + np.sqrt(disc))


@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _bf(t, dx, dy, dz, vx, vy, vz, ax, ay, az, s2):
    px = dx + t * (vx + 0.5 * ax * t)
    py = dy + t * (vy + 0.5 * ay * t)
    pz = dz + t * (vz + 0.5 * az * t)
    qx = vx + ax * t
    qy = vy + ay * t
    qz = vz + az * t
    f = px * px + py * py + pz * pz - s2
    fp = 2.0 * (px * qx + py * qy + pz * qz)
    fpp = 2.0 * (qx * qx + qy * qy + qz * qz + px * ax + py * ay + pz * az)
    return f, fp, fpp


@njit(cache=True, _nrt=False, error_model="numpy")
def _fp_root(lo, hi, glo, dx, dy, dz, vx, vy, vz, ax, ay, az, s2):
    """Root of f' on [lo, hi] where f' changes sign (glo = f'(lo)); Newton-bisection."""
    t = 0.5 * (lo + hi)
    for _ in range(100):
        _, g, gp = _bf(t, dx, dy, dz, vx, vy, vz, ax, ay, az, s2)
        if (g > 0.0) == (glo > 0.0):
            lo = t
        else:
            hi = t
        if hi - lo <= 1e-14 * (1.0 + hi):
            break
        tn = t - g / gp if gp != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        t = tn
    return t


@njit(cache=True, _nrt=False, error_model="numpy")
def _f_root(lo, hi, dx, dy, dz, vx, vy, vz, ax, ay, az, s2):
    """First root of f, decreasing on [lo, hi] with f(lo) > 0 >= f(hi).

    Returns a time on the positive (no-overlap) side within ~1e-14 of the root.
    """
    t = lo
    for _ in range(100):
        f, fp, _ = _bf(t, dx, dy, dz, vx, vy, vz, ax, ay, az, s2)
        if f > 0.0:
            lo = t
        else:
            hi = t
        tol = 1e-14 * (1.0 + hi)
        if hi - lo <= tol:
            break
        tn = t - f / fp if fp < 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        if f > 0.0 and tn - t <= tol:
            # Newton from the positive side has converged; confirm the crossing is close.
            f2, _, _ = _bf(t + 2.0 * tol, dx, dy, dz, vx, vy, vz, ax, ay, az, s2)
            if f2 <= 0.0:
                return t
        t = tn
    return lo


@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _aabb_reject(dx, dy, dz, vx, vy, vz, ax, ay, az, tau, s2):
    """True if the trajectory's bounding box over [0, tau] stays farther than sigma from 0."""
    d2 = 0.0
    for k in range(3):
        if k == 0:
            x0, v, a = dx, vx, ax
        elif k == 1:
            x0, v, a = dy, vy, ay
        else:
            x0, v, a = dz, vz, az
        x1 = x0 + tau * (v + 0.5 * a * tau)
        mn = min(x0, x1)
        mx = max(x0, x1)
        if a != 0.0:
            tv = -v / a
            if 0.0 < tv < tau:
                xv = x0 - 0.5 * v * v / a
                mn = min(mn, xv)
                mx = max(mx, xv)
        if mn > 0.0:
            d2 += mn * mn
        elif mx < 0.0:
            d2 += mx * mx
        if d2 > s2:
            return True
    return False


@njit(cache=True, _nrt=False, error_model="numpy")
def _bead_time(dx, dy, dz, vx, vy, vz, ax, ay, az, sig, tau):
    """First contact time in [0, tau] of a particle in free flight under acceleration a with a
    fixed sphere at relative position -d (d = particle - bead), inf if none."""
    s2 = sig * sig
    if _aabb_reject(dx, dy, dz, vx, vy, vz, ax, ay, az, tau, s2):
        return INF
    f0, fp0, _ = _bf(0.0, dx, dy, dz, vx, vy, vz, ax, ay, az, s2)
    if f0 <= 0.0:
        if fp0 < 0.0:
            return 0.0
    # roots of f'' = 3 a^2 t^2 + 6 (v.a) t + 2 (v^2 + d.a): split [0, tau] into pieces on
    # which f' is monotone
    a2 = ax * ax + ay * ay + az * az
    va = vx * ax + vy * ay + vz * az
    r1 = 0.0
    r2 = 0.0
    if a2 > 0.0:
        v2 = vx * vx + vy * vy + vz * vz
        da = dx * ax + dy * ay + dz * az
        q = va * va - (2.0 / 3.0) * a2 * (v2 + da)
        if q > 0.0:
            sq = np.sqrt(q)
            r1 = (-va - sq) / a2
            r2 = (-va + sq) / a2
    r1 = min(max(r1, 0.0), tau)
    r2 = min(max(r2, 0.0), tau)
    bounds = (0.0, r1, r2, tau)
    prev = 0.0
    fprev = f0
    gp = fp0
    for k in range(3):
        p = bounds[k]
        q = bounds[k + 1]
        if q <= p:
            continue
        _, gq, _ = _bf(q, dx, dy, dz, vx, vy, vz, ax, ay, az, s2)
        if (gp > 0.0) != (gq > 0.0) and gp != 0.0 and gq != 0.0:
            c = _fp_root(p, q, gp, dx, dy, dz, vx, vy, vz, ax, ay, az, s2)
            fc, _, _ = _bf(c, dx, dy, dz, vx, vy, vz, ax, ay, az, s2)
            if fprev > 0.0 and fc <= 0.0:
                return _f_root(prev, c, dx, dy, dz, vx, vy, vz, ax, ay, az, s2)
            prev = c
            fprev = fc
        gp = gq
    fend, _, _ = _bf(tau, dx, dy, dz, vx, vy, vz, ax, ay, az, s2)
    if fprev > 0.0 and fend <= 0.0:
        return _f_root(prev, tau, dx, dy, dz, vx, vy, vz, ax, ay, az, s2)
    return INF


@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _state(i, t, P, V, TL, geo):
    dt = t - TL[i]
    ax = geo[G_A]
    ay = geo[G_A + 1]
    az = geo[G_A + 2]
    x = P[i, 0] + dt * (V[i, 0] + 0.5 * ax * dt)
    y = P[i, 1] + dt * (V[i, 1] + 0.5 * ay * dt)
    z = P[i, 2] + dt * (V[i, 2] + 0.5 * az * dt)
    return x, y, z, V[i, 0] + ax * dt, V[i, 1] + ay * dt, V[i, 2] + az * dt


@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _advance(i, t, P, V, TL, geo):
    x, y, z, vx, vy, vz = _state(i, t, P, V, TL, geo)
    P[i, 0] = x
    P[i, 1] = y
    P[i, 2] = z
    V[i, 0] = vx
    V[i, 1] = vy
    V[i, 2] = vz
    TL[i] = t


# ----------------------------------------------------------------------------- scans
@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _scan_cell(i, c, t, xi, yi, zi, vxi, vyi, vzi, best_t, best_p, ps, cells, bd):
    P = ps.pos
    V = ps.vel
    TL = ps.tl
    RAD = ps.radius
    LASTP = ps.lastp
    NXT = cells.nxt
    geo = bd.geo
    igeo = bd.igeo
    k = cells.head[c]
    Lx = geo[G_L]
    Ly = geo[G_L + 1]
    Lz = geo[G_L + 2]
    px = igeo[I_PER] != 0
    py = igeo[I_PER + 1] != 0
    pz = igeo[I_PER + 2] != 0
    ri = RAD[i]
    li = LASTP[i]
    while k >= 0:
        if k != i:
            xk, yk, zk, vxk, vyk, vzk = _state(k, t, P, V, TL, geo)
            dx = _wrap(xi - xk, Lx, px)
            dy = _wrap(yi - yk, Ly, py)
            dz = _wrap(zi - zk, Lz, pz)
            sig = ri + RAD[k]
            # mutual last partners still at contact are separating (linear relative motion):
            # skip them so that roundoff cannot make them collide again
            if not (
                li == k
                and LASTP[k] == i
                and dx * dx + dy * dy + dz * dz <= sig * sig * (1.0 + 2e-6)
            ):
                tt = _pair_time(dx, dy, dz, vxi - vxk, vyi - vyk, vzi - vzk, sig)
                if tt < best_t:
                    best_t = tt
                    best_p = k
        k = NXT[k]
    return best_t, best_p


@njit(cache=True, _nrt=False, error_model="numpy")
def _scan_beads(i, t, xi, yi, zi, vxi, vyi, vzi, tau, best_t, ps, bd, grid):
    """Scan the beads of the 9 columns around particle i for contacts within [t, t+tau];
    returns the earliest contact time below ``best_t`` and its bead (-1 if none)."""
    geo = bd.geo
    BP = bd.beads
    BSTART = bd.bead_start
    BLIST = bd.bead_list
    cx = ps.cell[i, 0]
    cy = ps.cell[i, 1]
    ox0, ox1 = C.axis_span(grid, 0, cx)
    oy0, oy1 = C.axis_span(grid, 1, cy)
    ncy = grid.n[1]
    Lx = geo[G_L]
    Ly = geo[G_L + 1]
    ax = geo[G_A]
    ay = geo[G_A + 1]
    az = geo[G_A + 2]
    sig = ps.radius[i] + geo[G_RB]
    best_b = -1
    for ox in range(ox0, ox1 + 1):
        jx = C.axis_wrap(grid, 0, cx + ox)
        for oy in range(oy0, oy1 + 1):
            col = jx * ncy + C.axis_wrap(grid, 1, cy + oy)
            for m in range(BSTART[col], BSTART[col + 1]):
                b = BLIST[m]
                dx = _wrap(xi - BP[b, 0], Lx, True)
                dy = _wrap(yi - BP[b, 1], Ly, True)
                dz = zi - BP[b, 2]
                win = min(tau, best_t - t)
                tt = _bead_time(dx, dy, dz, vxi, vyi, vzi, ax, ay, az, sig, win)
                if t + tt < best_t:
                    best_t = t + tt
                    best_b = b
    return best_t, best_b


@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _set_event(i, ev):
    CROSS_T = ev.cross_t
    m = 0
    tm = CROSS_T[i, 0]
    if CROSS_T[i, 1] < tm:
        m = 1
        tm = CROSS_T[i, 1]
    if CROSS_T[i, 2] < tm:
        m = 2
        tm = CROSS_T[i, 2]
    if ev.cand_t[i] <= tm:
        ev.ev_t[i] = ev.cand_t[i]
        ev.ev_kind[i] = -1
    else:
        ev.ev_t[i] = tm
        ev.ev_kind[i] = m


@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _schedule(i, ev):
    """Set particle i's event from its candidate and crossings and re-sort the heap."""
    _set_event(i, ev)
    _heap_update(ev.heap, ev.hpos, ev.ev_t, i)


@njit(cache=True, _nrt=False, error_model="numpy")
def _full_scan(i, t, ps, ev, bd, grid, cells):
    """Predict every event of particle i from time t: faces, planes, pairs, beads."""
    geo = bd.geo
    igeo = bd.igeo
    RAD = ps.radius
    CELL = ps.cell
    xi, yi, zi, vxi, vyi, vzi = _state(i, t, ps.pos, ps.vel, ps.tl, geo)
    tmin_cross = INF
    for d in range(3):
        x = xi if d == 0 else (yi if d == 1 else zi)
        v = vxi if d == 0 else (vyi if d == 1 else vzi)
        lo, hi = _cell_lo_hi(grid, d, CELL[i, d])
        tc, s = _cross_dim(x, v, geo[G_A + d], lo, hi)
        ev.cross_t[i, d] = t + tc
        ev.cross_s[i, d] = s
        tmin_cross = min(tmin_cross, t + tc)
    best_t = INF
    best_k = K_NONE
    best_p = -1
    az = geo[G_A + 2]
    if igeo[I_FLOOR] != 0:
        tt = t + _exit_up(zi - (geo[G_ZF] + RAD[i]), -vzi, -az)
        if tt < best_t:
            best_t = tt
            best_k = K_FLOOR
    if igeo[I_LID] != 0:
        tt = t + _exit_up((geo[G_ZL] - RAD[i]) - zi, vzi, az)
        if tt < best_t:
            best_t = tt
            best_k = K_LID
    cx = CELL[i, 0]
    cy = CELL[i, 1]
    cz = CELL[i, 2]
    ox0, ox1 = C.axis_span(grid, 0, cx)
    oy0, oy1 = C.axis_span(grid, 1, cy)
    oz0, oz1 = C.axis_span(grid, 2, cz)
    pt = INF
    pp = -1
    for ox in range(ox0, ox1 + 1):
        jx = C.axis_wrap(grid, 0, cx + ox)
        for oy in range(oy0, oy1 + 1):
            jy = C.axis_wrap(grid, 1, cy + oy)
            for oz in range(oz0, oz1 + 1):
                c = C.cell_index(grid, jx, jy, C.axis_wrap(grid, 2, cz + oz))
                pt, pp = _scan_cell(i, c, t, xi, yi, zi, vxi, vyi, vzi, pt, pp, ps, cells, bd)
    if t + pt < best_t:
        best_t = t + pt
        best_k = K_PAIR
        best_p = pp
    if bd.bead_start.shape[0] > 1 and cz <= 1 and not grid.periodic[2]:
        bt, bb = _scan_beads(i, t, xi, yi, zi, vxi, vyi, vzi, tmin_cross - t, best_t, ps, bd, grid)
        if bb >= 0:
            best_t = bt
            best_k = K_BEAD
            best_p = bb
    ev.cand_t[i] = best_t
    ev.cand_k[i] = best_k
    ev.cand_p[i] = best_p
    ev.cand_c[i] = ps.cnt[best_p] if best_k == K_PAIR else 0


@njit(cache=True, _nrt=False, error_model="numpy")
def _do_cross(i, d, t, ps, ev, bd, grid, cells):
    """Move particle i into the next cell along axis d and scan the newly adjacent cells."""
    P = ps.pos
    CELL = ps.cell
    geo = bd.geo
    s = ev.cross_s[i, d]
    nc = grid.n[d]
    per = grid.periodic[d]
    c = CELL[i, d] + s
    if per:
        if c >= nc:
            c -= nc
            P[i, d] -= geo[G_L + d]
        elif c < 0:
            c += nc
            P[i, d] += geo[G_L + d]
    CELL[i, d] = c
    C.remove(cells, i)
    C.insert(cells, i, C.cell_index(grid, CELL[i, 0], CELL[i, 1], CELL[i, 2]))
    xi, yi, zi, vxi, vyi, vzi = _state(i, t, P, ps.vel, ps.tl, geo)
    x = xi if d == 0 else (yi if d == 1 else zi)
    v = vxi if d == 0 else (vyi if d == 1 else vzi)
    lo, hi = _cell_lo_hi(grid, d, c)
    tc, sn = _cross_dim(x, v, geo[G_A + d], lo, hi)
    ev.cross_t[i, d] = t + tc
    ev.cross_s[i, d] = sn
    tmin_cross = min(ev.cross_t[i, 0], min(ev.cross_t[i, 1], ev.cross_t[i, 2]))
    # pairs in the newly adjacent slab (none when the axis has <= 3 periodic cells)
    best_t = ev.cand_t[i]
    slab = c + s
    if per:
        scan = nc > 3
        if slab < 0:
            slab += nc
        elif slab >= nc:
            slab -= nc
    else:
        scan = 0 <= slab < nc
    pt = INF
    pp = -1
    if scan:
        d1 = (d + 1) % 3
        d2 = (d + 2) % 3
        c1 = CELL[i, d1]
        c2 = CELL[i, d2]
        o10, o11 = C.axis_span(grid, d1, c1)
        o20, o21 = C.axis_span(grid, d2, c2)
        for o1 in range(o10, o11 + 1):
            j1 = C.axis_wrap(grid, d1, c1 + o1)
            for o2 in range(o20, o21 + 1):
                j2 = C.axis_wrap(grid, d2, c2 + o2)
                if d == 0:
                    cf = C.cell_index(grid, slab, j1, j2)
                elif d == 1:
                    cf = C.cell_index(grid, j2, slab, j1)
                else:
                    cf = C.cell_index(grid, j1, j2, slab)
                pt, pp = _scan_cell(i, cf, t, xi, yi, zi, vxi, vyi, vzi, pt, pp, ps, cells, bd)
    if t + pt < best_t:
        best_t = t + pt
        ev.cand_t[i] = best_t
        ev.cand_k[i] = K_PAIR
        ev.cand_p[i] = pp
        ev.cand_c[i] = ps.cnt[pp]
    if bd.bead_start.shape[0] > 1 and CELL[i, 2] <= 1 and not grid.periodic[2]:
        bt, bb = _scan_beads(i, t, xi, yi, zi, vxi, vyi, vzi, tmin_cross - t, best_t, ps, bd, grid)
        if bb >= 0:
            ev.cand_t[i] = bt
            ev.cand_k[i] = K_BEAD
            ev.cand_p[i] = bb
            ev.cand_c[i] = 0


@njit(cache=True, inline="always", _nrt=False, error_model="numpy")
def _tc_restitution(e, t, i, j, TCOLL, tc):
    if t - TCOLL[i] < tc:
        return 1.0, True
    if j >= 0 and t - TCOLL[j] < tc:
        return 1.0, True
    return e, False


# ----------------------------------------------------------------------------- main loop
@njit(cache=True, _nrt=False, error_model="numpy")
def run_events(t_stop, max_coll, ps, ev, bd, tally, grid, cells):
    """Process events in time order until the next one is later than ``t_stop`` or
    ``max_coll`` collisions have been executed.

    The state comes in bundles, all updated in place: ``ps`` (:class:`Particles`), ``ev``
    (:class:`Events`), ``bd`` (:class:`Boundary`), ``tally`` (:class:`Tally`) and the cell
    geometry ``grid`` and lists ``cells`` of :mod:`granseg.cells`.

    Returns
    -------
    t_last : float
        Time of the last processed event (``-inf`` if none).
    n_coll : int
        Collisions executed in this call.
    """
    P = ps.pos
    V = ps.vel
    TCOLL = ps.tcoll
    RAD = ps.radius
    MASS = ps.mass
    SP = ps.species
    CNT = ps.cnt
    LASTP = ps.lastp
    BP = bd.beads
    EPP = bd.e_pair
    EB = bd.e_base
    EL = bd.e_lid
    geo = bd.geo
    STATS = tally.stats
    FSTATS = tally.fstats
    n_coll = 0
    t_last = -INF
    Lx = geo[G_L]
    Ly = geo[G_L + 1]
    Lz = geo[G_L + 2]
    px = grid.periodic[0]
    py = grid.periodic[1]
    pz = grid.periodic[2]
    tc = geo[G_TC]
    while n_coll < max_coll:
        i = ev.heap[0]
        t = ev.ev_t[i]
        if t > t_stop:
            break
        t_last = t
        kind = ev.ev_kind[i]
        if kind >= 0:
            STATS[S_CROSS] += 1
            _do_cross(i, kind, t, ps, ev, bd, grid, cells)
            _schedule(i, ev)
            continue
        ck = ev.cand_k[i]
        if ck == K_PAIR:
            j = ev.cand_p[i]
            if CNT[j] != ev.cand_c[i]:
                STATS[S_STALE] += 1
                _full_scan(i, t, ps, ev, bd, grid, cells)
                _schedule(i, ev)
                continue
            _advance(i, t, P, V, ps.tl, geo)
            _advance(j, t, P, V, ps.tl, geo)
            dx = _wrap(P[i, 0] - P[j, 0], Lx, px)
            dy = _wrap(P[i, 1] - P[j, 1], Ly, py)
            dz = _wrap(P[i, 2] - P[j, 2], Lz, pz)
            r = np.sqrt(dx * dx + dy * dy + dz * dz)
            sig = RAD[i] + RAD[j]
            ov = 1.0 - r / sig
            if ov > _OVERLAP_TOL:
                STATS[S_OVERLAP] += 1
            if ov > FSTATS[F_MAXOVER]:
                FSTATS[F_MAXOVER] = ov
            nx = dx / r
            ny = dy / r
            nz = dz / r
            vn = (V[i, 0] - V[j, 0]) * nx + (V[i, 1] - V[j, 1]) * ny + (V[i, 2] - V[j, 2]) * nz
            if vn < 0.0:
                e, trig = _tc_restitution(EPP[SP[i], SP[j]], t, i, j, TCOLL, tc)
                if trig:
                    STATS[S_TC] += 1
                mi = MASS[i]
                mj = MASS[j]
                mu = mi * mj / (mi + mj)
                J = (1.0 + e) * mu * vn  # impulse magnitude (negative)
                V[i, 0] -= J / mi * nx
                V[i, 1] -= J / mi * ny
                V[i, 2] -= J / mi * nz
                V[j, 0] += J / mj * nx
                V[j, 1] += J / mj * ny
                V[j, 2] += J / mj * nz
                FSTATS[F_VIRIAL] += -J * r
                FSTATS[F_ELOSS] += 0.5 * mu * (1.0 - e * e) * vn * vn
            else:
                STATS[S_GRAZE] += 1
            STATS[S_PAIR] += 1
            TCOLL[i] = t
            TCOLL[j] = t
            CNT[i] += 1
            CNT[j] += 1
            LASTP[i] = j
            LASTP[j] = i
            n_coll += 1
            _full_scan(i, t, ps, ev, bd, grid, cells)
            _schedule(i, ev)
            _full_scan(j, t, ps, ev, bd, grid, cells)
            _schedule(j, ev)
            continue
        _advance(i, t, P, V, ps.tl, geo)
        if ck == K_BEAD:
            b = ev.cand_p[i]
            dx = _wrap(P[i, 0] - BP[b, 0], Lx, True)
            dy = _wrap(P[i, 1] - BP[b, 1], Ly, True)
            dz = P[i, 2] - BP[b, 2]
            r = np.sqrt(dx * dx + dy * dy + dz * dz)
            sig = RAD[i] + geo[G_RB]
            ov = 1.0 - r / sig
            if ov > _OVERLAP_TOL:
                STATS[S_OVERLAP] += 1
            if ov > FSTATS[F_MAXOVER]:
                FSTATS[F_MAXOVER] = ov
            nx = dx / r
            ny = dy / r
            nz = dz / r
            vn = V[i, 0] * nx + V[i, 1] * ny + V[i, 2] * nz
            if vn < 0.0:
                e, trig = _tc_restitution(EB[SP[i]], t, i, -1, TCOLL, tc)
                if trig:
                    STATS[S_TC] += 1
                FSTATS[F_BASE_VX] += V[i, 0]
                FSTATS[F_BASE_N] += 1.0
                V[i, 0] -= (1.0 + e) * vn * nx
                V[i, 1] -= (1.0 + e) * vn * ny
                V[i, 2] -= (1.0 + e) * vn * nz
                de = 0.5 * MASS[i] * (1.0 - e * e) * vn * vn
                FSTATS[F_ELOSS] += de
                FSTATS[F_BASE_DE] -= de
                FSTATS[F_BASE_DPX] -= MASS[i] * (1.0 + e) * vn * nx
            else:
                STATS[S_GRAZE] += 1
            STATS[S_BEAD] += 1
        elif ck == K_FLOOR or ck == K_LID:
            vz = V[i, 2]
            if (ck == K_FLOOR and vz < 0.0) or (ck == K_LID and vz > 0.0):
                e0 = EB[SP[i]] if ck == K_FLOOR else EL[SP[i]]
                e, trig = _tc_restitution(e0, t, i, -1, TCOLL, tc)
                if trig:
                    STATS[S_TC] += 1
                V[i, 2] = -e * vz
                de = 0.5 * MASS[i] * (1.0 - e * e) * vz * vz
                FSTATS[F_ELOSS] += de
                if ck == K_FLOOR:
                    FSTATS[F_BASE_DE] -= de
                    FSTATS[F_BASE_VX] += V[i, 0]
                    FSTATS[F_BASE_N] += 1.0
            if ck == K_FLOOR:
                STATS[S_FLOOR] += 1
            else:
                STATS[S_LID] += 1
        TCOLL[i] = t
        CNT[i] += 1
        LASTP[i] = -1
        n_coll += 1
        _full_scan(i, t, ps, ev, bd, grid, cells)
        _schedule(i, ev)
    return t_last, n_coll


@njit(cache=True, _nrt=False, error_model="numpy")
def sync_all(t, P, V, TL, geo, igeo):
    """Advance every base state to time t and wrap periodic coordinates into [lo, lo+L)."""
    n = P.shape[0]
    for i in range(n):
        _advance(i, t, P, V, TL, geo)
        for d in range(3):
            if igeo[I_PER + d] != 0:
                L = geo[G_L + d]
                lo = geo[G_LO + d]
                x = P[i, d] - lo
                x -= L * np.floor(x / L)
                if x >= L:
                    x -= L
                P[i, d] = x + lo


@njit(cache=True, _nrt=False, error_model="numpy")
def rebuild(t, ps, ev, bd, grid, cells):
    """Assign cells from positions (all base states at time t) and predict every event."""
    n = ps.pos.shape[0]
    C.build(grid, cells, ps.pos)
    for i in range(n):
        for d in range(3):
            ps.cell[i, d] = C.cell_coord(grid, d, ps.pos[i, d])
    for i in range(n):
        _full_scan(i, t, ps, ev, bd, grid, cells)
        _set_event(i, ev)
    for i in range(n):
        ev.heap[i] = i
        ev.hpos[i] = i
    for p in range(n // 2 - 1, -1, -1):
        _sift_down(ev.heap, ev.hpos, ev.ev_t, p, n)


@njit(cache=True, _nrt=False, error_model="numpy")
def overlap_report(P, RAD, BP, rb, geo, igeo):
    """Worst relative overlap 1 - r/sigma over all particle pairs and particle-bead pairs
    (O(N^2 + N M) brute force: a check independent of the cell lists), the number of pairs
    overlapping by more than 1e-9, and the lowest gap z - (z_floor + r) to the floor."""
    n = P.shape[0]
    worst = -INF
    count = 0
    L = (geo[G_L], geo[G_L + 1], geo[G_L + 2])
    per = (igeo[I_PER] != 0, igeo[I_PER + 1] != 0, igeo[I_PER + 2] != 0)
    for i in range(n):
        for j in range(i + 1, n):
            dx = _wrap(P[i, 0] - P[j, 0], L[0], per[0])
            dy = _wrap(P[i, 1] - P[j, 1], L[1], per[1])
            dz = _wrap(P[i, 2] - P[j, 2], L[2], per[2])
            ov = 1.0 - np.sqrt(dx * dx + dy * dy + dz * dz) / (RAD[i] + RAD[j])
            worst = max(worst, ov)
            if ov > _OVERLAP_TOL:
                count += 1
        for b in range(BP.shape[0]):
            dx = _wrap(P[i, 0] - BP[b, 0], L[0], True)
            dy = _wrap(P[i, 1] - BP[b, 1], L[1], True)
            dz = P[i, 2] - BP[b, 2]
            ov = 1.0 - np.sqrt(dx * dx + dy * dy + dz * dz) / (RAD[i] + rb)
            worst = max(worst, ov)
            if ov > _OVERLAP_TOL:
                count += 1
    floor_gap = INF
    if igeo[I_FLOOR] != 0:
        for i in range(n):
            floor_gap = min(floor_gap, P[i, 2] - (geo[G_ZF] + RAD[i]))
    return worst, count, floor_gap


@njit(cache=True)
def _cells_stamp():  # pragma: no cover - compiled
    """The granseg.cells version these kernels were compiled against."""
    return C.STAMP


C.refresh_dependents(globals())
