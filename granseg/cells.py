"""The linked cell list shared by the compiled engines and analyses (numba).

One implementation serves the Monte Carlo (:mod:`hardspheres._mc_kernels`), the event-driven
MD (:mod:`hardspheres._edmd_kernels`) and the Widom insertions (:mod:`analysis.widom`); it
lives in the neutral layer because ``analysis`` and ``hardspheres`` may not import each other.

The box ``[lo, lo + n w)`` along each axis is cut into ``n`` cells of width ``w``; an axis is
periodic or bounded (a bounded axis clips: coordinates below the box fall into cell 0, above
it into cell ``n - 1``). A grid is a :class:`Grid` of plain tuples and the lists a
:class:`CellList` of int64 arrays, both typed namedtuples that numba passes to compiled
functions at no cost:

- cell coordinates ``(cx, cy, cz)`` and the flat index ``(cx * ny + cy) * nz + cz``;
- doubly linked lists: ``head`` (one per cell), ``nxt``/``prv`` (one per particle; -1
  terminates), ``cell_of`` (the flat cell of each particle). Insertion is at the head.

Neighbours: :func:`axis_neighbours` gives the cells adjacent to a cell along one axis, in
increasing offset order (-1, 0, +1), each cell once: a periodic axis of 2 cells gives
``c, c + 1 (mod 2)``, of 1 cell just ``c``; a bounded axis drops the cells outside. With cell
widths at least the interaction range, the partners of a particle lie in the product of the
three axes' neighbours of its cell. Callers loop over that product themselves (x outer, z
inner, to keep one visiting order everywhere) so that the innermost loop stays a plain
compiled loop with early exits.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = [
    "Grid",
    "CellList",
    "make_grid",
    "empty_cells",
    "cell_coord",
    "cell_index",
    "axis_neighbours",
    "build",
    "insert",
    "remove",
    "sphere_overlaps",
    "pairs_within",
]

_JIT = dict(cache=True, _nrt=False, error_model="numpy")


class Grid(NamedTuple):
    """Cell geometry: per axis the cell count, the lower box edge, the cell width and whether
    the axis is periodic (3-tuples, x y z)."""

    n: tuple[int, int, int]
    lo: tuple[float, float, float]
    w: tuple[float, float, float]
    periodic: tuple[bool, bool, bool]


class CellList(NamedTuple):
    """Linked lists of the particles in each cell (all int64; -1 terminates a list)."""

    head: np.ndarray  # (n_cells,) first particle of each cell
    nxt: np.ndarray  # (N,) next particle in the same cell
    prv: np.ndarray  # (N,) previous particle in the same cell
    cell_of: np.ndarray  # (N,) flat cell index of each particle


def make_grid(n, lo, w, periodic) -> Grid:
    """A :class:`Grid` with the types the compiled functions expect (int, float, bool).

    Parameters
    ----------
    n, lo, w, periodic : sequence of 3
        Cells per axis (>= 1), lower box edges, cell widths (> 0) and periodicity.
    """
    if len(n) != 3 or min(int(k) for k in n) < 1 or min(float(x) for x in w) <= 0.0:
        raise ValueError(f"need 3 axes with >= 1 cell of positive width, got n={n}, w={w}")
    return Grid(
        tuple(int(k) for k in n),
        tuple(float(x) for x in lo),
        tuple(float(x) for x in w),
        tuple(bool(p) for p in periodic),
    )


def empty_cells(grid: Grid, n_particles: int) -> CellList:
    """A :class:`CellList` for ``n_particles`` on ``grid``, every list empty."""
    n_cells = grid.n[0] * grid.n[1] * grid.n[2]
    return CellList(
        np.full(n_cells, -1, dtype=np.int64),
        np.full(n_particles, -1, dtype=np.int64),
        np.full(n_particles, -1, dtype=np.int64),
        np.full(n_particles, -1, dtype=np.int64),
    )


@njit(inline="always", **_JIT)
def cell_coord(grid, d, x):  # pragma: no cover - compiled
    """Cell coordinate of x along axis d: floor((x - lo) / w), clipped to [0, n - 1]."""
    c = int(np.floor((x - grid.lo[d]) / grid.w[d]))
    if c < 0:
        return 0
    if c >= grid.n[d]:
        return grid.n[d] - 1
    return c


@njit(inline="always", **_JIT)
def cell_index(grid, cx, cy, cz):  # pragma: no cover - compiled
    """Flat index of the cell (cx, cy, cz)."""
    return (cx * grid.n[1] + cy) * grid.n[2] + cz


@njit(inline="always", **_JIT)
def axis_neighbours(grid, d, c):  # pragma: no cover - compiled
    """Cells adjacent to cell c along axis d (c included), in offset order -1, 0, +1.

    Returns ``(c0, c1, c2), m``: the first ``m`` entries are the cells, each once.
    """
    n = grid.n[d]
    if grid.periodic[d]:
        if n >= 3:
            return (c - 1 if c > 0 else n - 1, c, c + 1 if c < n - 1 else 0), 3
        if n == 2:
            return (c, 1 - c, -1), 2
        return (c, -1, -1), 1
    if c > 0:
        if c < n - 1:
            return (c - 1, c, c + 1), 3
        return (c - 1, c, -1), 2
    if c < n - 1:
        return (c, c + 1, -1), 2
    return (c, -1, -1), 1


@njit(inline="always", **_JIT)
def insert(cells, i, c):  # pragma: no cover - compiled
    """Put particle i at the head of cell c's list."""
    cells.cell_of[i] = c
    h = cells.head[c]
    cells.nxt[i] = h
    cells.prv[i] = -1
    if h >= 0:
        cells.prv[h] = i
    cells.head[c] = i


@njit(inline="always", **_JIT)
def remove(cells, i):  # pragma: no cover - compiled
    """Unlink particle i from the list of its cell ``cell_of[i]``."""
    p = cells.prv[i]
    q = cells.nxt[i]
    if p >= 0:
        cells.nxt[p] = q
    else:
        cells.head[cells.cell_of[i]] = q
    if q >= 0:
        cells.prv[q] = p


@njit(**_JIT)
def build(grid, cells, pos):  # pragma: no cover - compiled
    """Fill ``cells`` from scratch with the particles at ``pos`` (N, 3), in index order (so
    each list runs from the highest index down)."""
    cells.head[:] = -1
    for i in range(pos.shape[0]):
        cx = cell_coord(grid, 0, pos[i, 0])
        cy = cell_coord(grid, 1, pos[i, 1])
        cz = cell_coord(grid, 2, pos[i, 2])
        insert(cells, i, cell_index(grid, cx, cy, cz))


@njit(cache=True)
def sphere_overlaps(x, y, z, ri, skip1, skip2, pos, radius, grid, cells, box_l):  # pragma: no cover
    """True if a sphere of radius ri at (x, y, z) overlaps any particle but skip1 and skip2.

    For a box periodic in x and y with period ``box_l`` (coordinates in [0, box_l]) and
    bounded in z, as in the Monte Carlo and the Widom insertions. Overlap means
    ``d^2 < (r_i + r_j)^2`` with the minimum-image distance (contact is no overlap); the
    cells must be at least ``ri + max(radius)`` wide.
    """
    half = 0.5 * box_l
    xs, mx = axis_neighbours(grid, 0, cell_coord(grid, 0, x))
    ys, my = axis_neighbours(grid, 1, cell_coord(grid, 1, y))
    zs, mz = axis_neighbours(grid, 2, cell_coord(grid, 2, z))
    head = cells.head
    nxt = cells.nxt
    for a in range(mx):
        for b in range(my):
            base = cell_index(grid, xs[a], ys[b], 0)
            for e in range(mz):
                j = head[base + zs[e]]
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
def pairs_within(grid, cells, pos, cutoff):  # pragma: no cover - compiled
    """All pairs (i < j) closer than ``cutoff`` (minimum image on periodic axes), found
    through the cell list, which must be built for ``pos``; cell widths must be at least
    ``cutoff``. Returns an (M, 2) int64 array in no particular order."""
    box = (grid.n[0] * grid.w[0], grid.n[1] * grid.w[1], grid.n[2] * grid.w[2])
    c2 = cutoff * cutoff
    out = []
    for i in range(pos.shape[0]):
        c = cells.cell_of[i]
        cz = c % grid.n[2]
        cy = (c // grid.n[2]) % grid.n[1]
        cx = c // (grid.n[2] * grid.n[1])
        xs, mx = axis_neighbours(grid, 0, cx)
        ys, my = axis_neighbours(grid, 1, cy)
        zs, mz = axis_neighbours(grid, 2, cz)
        for a in range(mx):
            for b in range(my):
                for e in range(mz):
                    j = cells.head[cell_index(grid, xs[a], ys[b], zs[e])]
                    while j >= 0:
                        if j > i:
                            r2 = 0.0
                            for d in range(3):
                                dx = pos[i, d] - pos[j, d]
                                if grid.periodic[d]:
                                    dx -= box[d] * np.round(dx / box[d])
                                r2 += dx * dx
                            if r2 < c2:
                                out.append((i, j))
                        j = cells.nxt[j]
    res = np.empty((len(out), 2), dtype=np.int64)
    for k in range(len(out)):
        res[k, 0] = out[k][0]
        res[k, 1] = out[k][1]
    return res
