"""The shared linked cell list (granseg.cells) against brute-force searches."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granseg import cells as C


def brute_pairs(pos, box, periodic, cutoff):
    """Pairs i < j closer than cutoff by the O(N^2) search (minimum image on periodic axes)."""
    d = pos[:, None, :] - pos[None, :, :]
    for k in range(3):
        if periodic[k]:
            d[..., k] -= box[k] * np.round(d[..., k] / box[k])
    close = np.triu((d * d).sum(-1) < cutoff * cutoff, 1)
    return set(zip(*(a.tolist() for a in np.nonzero(close)), strict=True))


def grid_for(box, periodic, cutoff):
    n = [max(1, int(b // cutoff)) for b in box]
    return C.make_grid(n, (0.0, 0.0, 0.0), [b / k for b, k in zip(box, n, strict=True)], periodic)


def cell_pairs(pos, grid, cutoff):
    cells = C.empty_cells(grid, len(pos))
    C.build(grid, cells, pos)
    got = C.pairs_within(grid, cells, pos, cutoff)
    assert len({tuple(p) for p in got.tolist()}) == len(got)  # each pair once
    return {tuple(p) for p in got.tolist()}


@pytest.mark.parametrize(
    "box, periodic",
    [
        ((10.0, 10.0, 10.0), (True, True, True)),
        ((10.0, 10.0, 10.0), (True, True, False)),
        ((5.0, 7.5, 2.5), (True, True, True)),  # 2, 3 and 1 cells: the short periodic axes
        ((5.0, 2.5, 9.0), (False, False, False)),
    ],
)
def test_pairs_equal_brute_force(box, periodic):
    rng = np.random.default_rng(7)
    cutoff = 2.5
    pos = rng.uniform(0.0, 1.0, (300, 3)) * np.array(box)
    want = brute_pairs(pos, box, periodic, cutoff)
    assert len(want) > 50  # dense enough to test something
    assert cell_pairs(pos, grid_for(box, periodic, cutoff), cutoff) == want


def test_bounded_axis_clips_points_outside_the_box():
    # particles below and above a bounded z range land in the outer cells and are still found
    pos = np.array([[1.0, 1.0, -0.5], [1.0, 1.0, 0.9], [1.0, 1.0, 10.4], [1.0, 1.0, 9.5]])
    grid = grid_for((10.0, 10.0, 10.0), (True, True, False), 2.0)
    assert cell_pairs(pos, grid, 2.0) == {(0, 1), (2, 3)}


def test_axis_span_visits_each_adjacent_cell_once():
    for n in range(1, 6):
        for per in (True, False):
            grid = C.make_grid((n, 1, 1), (0, 0, 0), (1, 1, 1), (per, True, True))
            for c in range(n):
                o0, o1 = C.axis_span(grid, 0, c)
                cs = [C.axis_wrap(grid, 0, c + o) for o in range(o0, o1 + 1)]
                want = (
                    {(c + o) % n for o in (-1, 0, 1)}
                    if per
                    else {c + o for o in (-1, 0, 1) if 0 <= c + o < n}
                )
                assert len(cs) == len(set(cs)) and set(cs) == want


def test_insert_remove_keep_consistent_lists():
    rng = np.random.default_rng(1)
    grid = grid_for((6.0, 6.0, 6.0), (True, True, False), 1.5)
    n_cells = int(np.prod(grid.n))
    pos = rng.uniform(0, 6, (50, 3))
    cells = C.empty_cells(grid, 50)
    C.build(grid, cells, pos)
    for _ in range(500):
        i, c = int(rng.integers(50)), int(rng.integers(n_cells))
        C.remove(cells, i)
        C.insert(cells, i, c)
    members = []
    for c in range(n_cells):
        j, prev, here = cells.head[c], -1, []
        while j >= 0:
            assert cells.prv[j] == prev and cells.cell_of[j] == c
            here.append(int(j))
            prev, j = j, cells.nxt[j]
        members += here
    assert sorted(members) == list(range(50))


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(2, 80),
    box=st.tuples(*[st.floats(2.0, 12.0)] * 3),
    periodic=st.tuples(*[st.booleans()] * 3),
    frac=st.floats(0.2, 1.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_pairs_equal_brute_force_property(n, box, periodic, frac, seed):
    cutoff = frac * min(box) / 1.0
    pos = np.random.default_rng(seed).uniform(0.0, 1.0, (n, 3)) * np.array(box)
    grid = grid_for(box, periodic, cutoff)
    assert cell_pairs(pos, grid, cutoff) == brute_pairs(pos, box, periodic, cutoff)


def test_sphere_overlaps_matches_brute_force():
    rng = np.random.default_rng(3)
    box_l, lid = 8.0, 6.0
    pos = np.column_stack([rng.uniform(0, box_l, (120, 2)), rng.uniform(0, lid, 120)])
    radius = rng.choice([0.3, 0.6], 120)
    grid = grid_for((box_l, box_l, lid), (True, True, False), 1.2)
    cells = C.empty_cells(grid, 120)
    C.build(grid, cells, pos)
    hits = 0
    for _ in range(2000):
        q = rng.uniform(0, 1, 3) * np.array([box_l, box_l, lid])
        r, skip = float(rng.choice([0.3, 0.6])), int(rng.integers(120))
        d = pos - q
        d[:, :2] -= box_l * np.round(d[:, :2] / box_l)
        ref = (d**2).sum(1) < (radius + r) ** 2
        ref[skip] = False
        got = C.sphere_overlaps(q[0], q[1], q[2], r, skip, -1, pos, radius, grid, cells, box_l)
        assert got == bool(ref.any())
        hits += got
    assert 100 < hits < 1900


def test_refresh_dependents_recompiles_kernels_built_against_another_version():
    from numba import njit

    @njit
    def kernel(x):
        return x + 1

    kernel(1)
    before = next(iter(kernel.overloads.values()))
    assert not C.refresh_dependents({"_cells_stamp": lambda: C.STAMP, "kernel": kernel})
    assert next(iter(kernel.overloads.values())) is before
    assert C.refresh_dependents({"_cells_stamp": lambda: C.STAMP + 1, "kernel": kernel})
    assert next(iter(kernel.overloads.values())) is not before
    assert kernel(1) == 2


def test_engine_and_widom_kernels_are_compiled_against_this_cell_list():
    from analysis.comparison import widom
    from hardspheres import _edmd_kernels, _mc_kernels

    for mod in (_mc_kernels, _edmd_kernels, widom):
        assert mod._cells_stamp() == C.STAMP
