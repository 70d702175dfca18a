"""The linked cell list shared by the compiled engines and analyses (numba).

One implementation serves the Monte Carlo (:mod:`hardspheres._mc_kernels`), the event-driven
MD (:mod:`hardspheres._edmd_kernels`) and the Widom insertions (:mod:`analysis.comparison.widom`);
it lives in the neutral layer because ``analysis`` and ``hardspheres`` may not import each other.

The box ``[lo, lo + n w)`` along each axis is cut into ``n`` cells of width ``w``; an axis is
periodic or bounded (a bounded axis clips: coordinates below the box fall into cell 0, above
it into cell ``n - 1``). A grid is a :class:`Grid` of plain tuples and the lists a
:class:`CellList` of int64 arrays, both typed namedtuples that numba passes to compiled
functions at no cost:

- cell coordinates ``(cx, cy, cz)`` and the flat index ``(cz * ny + cy) * nx + cx`` (x
  fastest: the rows of a gravity-settled bed are contiguous in memory);
- doubly linked lists: ``head`` (one per cell), ``nxt``/``prv`` (one per particle; -1
  terminates), ``cell_of`` (the flat cell of each particle). Insertion is at the head.

Neighbours: along each axis the cells adjacent to cell c (c included) are
``axis_wrap(grid, d, c + o)`` for the offsets ``o`` from :func:`axis_span`, in increasing
order (-1, 0, +1), each cell once: a periodic axis of 2 cells gives ``c, c + 1 (mod 2)``, of
1 cell just ``c``; a bounded axis drops the cells outside. With cell widths at least the
interaction range, the partners of a particle lie in the product of the three axes'
neighbours of its cell. Callers loop over that product themselves, so that the loops stay
plain compiled loops with early exits; where the order matters (the EDMD keeps the first of
equal event times) it is x outer, z inner, with offsets increasing.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numba.core.dispatcher import Dispatcher

__all__ = [
    "STAMP",
    "refresh_dependents",
    "Grid",
    "CellList",
    "make_grid",
    "empty_cells",
    "cell_coord",
    "cell_index",
    "axis_span",
    "axis_wrap",
    "build",
    "insert",
    "remove",
    "sphere_overlaps",
    "pairs_within",
]

_JIT = dict(cache=True, _nrt=False, error_model="numpy")

#: Fingerprint of this file's source. numba's on-disk cache checks only the file that defines a
#: function, so kernels elsewhere that inline or call these functions would keep running code
#: built from an older version of this file; :func:`refresh_dependents` catches that.
STAMP = int.from_bytes(hashlib.sha256(Path(__file__).read_bytes()).digest()[:7], "little")


def refresh_dependents(namespace: dict[str, Any]) -> bool:
    """Recompile a module's cached kernels if they were built against another version of this
    file.

    The module defines ``_cells_stamp``, a ``@njit(cache=True)`` function returning
    :data:`STAMP` (frozen into its compiled code, like everything it uses from here), and calls
    this at the end of its import with its ``globals()``.

    Parameters
    ----------
    namespace : dict
        The module's globals.

    Returns
    -------
    bool
        True if the cached kernels were stale and have been flushed (recompiled on next use).
    """
    if namespace["_cells_stamp"]() == STAMP:
        return False
    for value in list(namespace.values()):
        if isinstance(value, Dispatcher):
            value.recompile()
    return True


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


def make_grid(
    n: Sequence[int], lo: Sequence[float], w: Sequence[float], periodic: Sequence[bool]
) -> Grid:
    """A :class:`Grid` with the types the compiled functions expect (int, float, bool).

    Parameters
    ----------
    n, lo, w, periodic : sequence of 3
        Cells per axis (>= 1), lower box edges, cell widths (> 0) and periodicity.

    Returns
    -------
    Grid
        The same numbers as plain tuples (one numba type for every grid).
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
    """A :class:`CellList` for ``n_particles`` on ``grid``, every list empty.

    Parameters
    ----------
    grid : Grid
        The cell geometry (sets the number of lists).
    n_particles : int
        Number of particles the lists will hold.

    Returns
    -------
    CellList
        Arrays filled with -1; :func:`build` fills them.
    """
    n_cells = grid.n[0] * grid.n[1] * grid.n[2]
    return CellList(
        np.full(n_cells, -1, dtype=np.int64),
        np.full(n_particles, -1, dtype=np.int64),
        np.full(n_particles, -1, dtype=np.int64),
        np.full(n_particles, -1, dtype=np.int64),
    )


@njit(inline="always", **_JIT)
def cell_coord(grid: Grid, d: int, x: float) -> int:  # pragma: no cover - compiled
    """Cell coordinate of x along axis d: floor((x - lo) / w), clipped to [0, n - 1]."""
    c = int((x - grid.lo[d]) / grid.w[d])  # truncation = floor here: negatives clip to 0
    if c < 0:
        return 0
    if c >= grid.n[d]:
        return grid.n[d] - 1
    return c


@njit(inline="always", **_JIT)
def cell_index(grid: Grid, cx: int, cy: int, cz: int) -> int:  # pragma: no cover - compiled
    """Flat index of the cell (cx, cy, cz)."""
    return (cz * grid.n[1] + cy) * grid.n[0] + cx


@njit(inline="always", **_JIT)
def axis_span(grid: Grid, d: int, c: int) -> tuple[int, int]:  # pragma: no cover - compiled
    """Offsets ``o0 <= o <= o1`` of the cells adjacent to cell c along axis d (c included).

    Parameters
    ----------
    grid : Grid
        The cell geometry.
    d : int
        Axis (0, 1, 2).
    c : int
        Cell coordinate along the axis.

    Returns
    -------
    o0, o1 : int
        First and last offset (within -1 to +1): a bounded axis drops the offsets leading
        out of the box; a periodic axis of 2 cells gives 0, 1 and of 1 cell just 0, so that
        ``axis_wrap(grid, d, c + o)`` visits each neighbour cell once, in increasing offset.
    """
    n = grid.n[d]
    if grid.periodic[d]:
        if n >= 3:
            return -1, 1
        return 0, n - 1
    return (-1 if c > 0 else 0), (1 if c < n - 1 else 0)


@njit(inline="always", **_JIT)
def axis_wrap(grid: Grid, d: int, j: int) -> int:  # pragma: no cover - compiled
    """Cell coordinate ``j`` (within one period of the box) brought into [0, n) on a periodic
    axis; unchanged on a bounded one."""
    if grid.periodic[d]:
        n = grid.n[d]
        if j < 0:
            return j + n
        if j >= n:
            return j - n
    return j


@njit(inline="always", **_JIT)
def insert(cells: CellList, i: int, c: int) -> None:  # pragma: no cover - compiled
    """Put particle i at the head of cell c's list."""
    cells.cell_of[i] = c
    h = cells.head[c]
    cells.nxt[i] = h
    cells.prv[i] = -1
    if h >= 0:
        cells.prv[h] = i
    cells.head[c] = i


@njit(inline="always", **_JIT)
def remove(cells: CellList, i: int) -> None:  # pragma: no cover - compiled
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
def build(grid: Grid, cells: CellList, pos: np.ndarray) -> None:  # pragma: no cover - compiled
    """Fill ``cells`` from scratch with the particles at ``pos`` (N, 3), in index order (so
    each list runs from the highest index down)."""
    cells.head[:] = -1
    for i in range(pos.shape[0]):
        cx = cell_coord(grid, 0, pos[i, 0])
        cy = cell_coord(grid, 1, pos[i, 1])
        cz = cell_coord(grid, 2, pos[i, 2])
        insert(cells, i, cell_index(grid, cx, cy, cz))


@njit(inline="always", **_JIT)
def _image(dx, box_l, half):  # pragma: no cover - compiled
    """Minimum image of a difference within one period (|dx| < box_l)."""
    if dx > half:
        return dx - box_l
    if dx < -half:
        return dx + box_l
    return dx


@njit(inline="always", cache=True)
def sphere_overlaps(
    x: float,
    y: float,
    z: float,
    ri: float,
    skip1: int,
    skip2: int,
    pos: np.ndarray,
    radius: np.ndarray,
    grid: Grid,
    cells: CellList,
    box_l: float,
) -> bool:  # pragma: no cover - compiled
    """True if a sphere of radius ri at (x, y, z) overlaps any particle but skip1 and skip2.

    For a box periodic in x and y with period ``box_l`` (coordinates in [0, box_l]) and
    bounded in z, as in the Monte Carlo and the Widom insertions. Overlap means
    ``d^2 < (r_i + r_j)^2`` with the minimum-image distance (contact is no overlap); the
    cells must be at least ``ri + max(radius)`` wide. The test order (z, then x, then y,
    with early exits) is part of the Monte Carlo's bit-identical results.

    Parameters
    ----------
    x, y, z, ri : float
        Centre and radius of the test sphere.
    skip1, skip2 : int
        Particles left out (the moving ones; -1 for none).
    pos, radius : numpy.ndarray
        Particle centres (N, 3) and radii (N,), binned in ``cells`` on ``grid``.
    grid : Grid
        The cell geometry.
    cells : CellList
        The lists of ``pos``.
    box_l : float
        Period in x and y.

    Returns
    -------
    bool
        Whether any particle overlaps.
    """
    half = 0.5 * box_l
    cx = cell_coord(grid, 0, x)
    cy = cell_coord(grid, 1, y)
    cz = cell_coord(grid, 2, z)
    ox0, ox1 = axis_span(grid, 0, cx)
    oy0, oy1 = axis_span(grid, 1, cy)
    oz0, oz1 = axis_span(grid, 2, cz)
    head = cells.head
    nxt = cells.nxt
    for oz in range(oz0, oz1 + 1):
        jz = cz + oz
        for oy in range(oy0, oy1 + 1):
            jy = axis_wrap(grid, 1, cy + oy)
            for ox in range(ox0, ox1 + 1):
                j = head[cell_index(grid, axis_wrap(grid, 0, cx + ox), jy, jz)]
                while j >= 0:
                    if j != skip1 and j != skip2:
                        dz = z - pos[j, 2]
                        sig = ri + radius[j]
                        sig2 = sig * sig
                        dz2 = dz * dz
                        if dz2 < sig2:
                            dx = _image(x - pos[j, 0], box_l, half)
                            dxz = dx * dx + dz2
                            if dxz < sig2:
                                dy = _image(y - pos[j, 1], box_l, half)
                                if dxz + dy * dy < sig2:
                                    return True
                    j = nxt[j]
    return False


@njit(cache=True)
def pairs_within(
    grid: Grid, cells: CellList, pos: np.ndarray, cutoff: float
) -> np.ndarray:  # pragma: no cover - compiled
    """All pairs (i < j) closer than ``cutoff`` (minimum image on periodic axes).

    Parameters
    ----------
    grid : Grid
        The cell geometry; cell widths must be at least ``cutoff``.
    cells : CellList
        The lists, built for ``pos``.
    pos : numpy.ndarray, shape (N, 3)
        Particle centres.
    cutoff : float
        Pair distance below which a pair is listed.

    Returns
    -------
    numpy.ndarray, shape (M, 2), int64
        The pairs, each once, in no particular order.
    """
    box = (grid.n[0] * grid.w[0], grid.n[1] * grid.w[1], grid.n[2] * grid.w[2])
    c2 = cutoff * cutoff
    out = []
    for i in range(pos.shape[0]):
        c = cells.cell_of[i]
        cx = c % grid.n[0]
        cy = (c // grid.n[0]) % grid.n[1]
        cz = c // (grid.n[0] * grid.n[1])
        ox0, ox1 = axis_span(grid, 0, cx)
        oy0, oy1 = axis_span(grid, 1, cy)
        oz0, oz1 = axis_span(grid, 2, cz)
        for ox in range(ox0, ox1 + 1):
            jx = axis_wrap(grid, 0, cx + ox)
            for oy in range(oy0, oy1 + 1):
                jy = axis_wrap(grid, 1, cy + oy)
                for oz in range(oz0, oz1 + 1):
                    j = cells.head[cell_index(grid, jx, jy, axis_wrap(grid, 2, cz + oz))]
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
