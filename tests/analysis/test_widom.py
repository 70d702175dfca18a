"""Widom insertion (analysis.comparison.widom): exact geometric cases and the local
potential-distribution
theorem on a Monte Carlo bed (docs/theory.md §5, KMO Eq. 60)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.comparison.widom import (
    exclusion_averaged_densities,
    insertion_successes,
    path_reversal_lhs,
    second_virial_excess,
    widom_profile,
)
from granseg.frames import Frame

EDGES = np.arange(0.0, 30.01, 0.5)


def _frame(pos, radius, types, L=10.0, H=20.0):
    pos = np.asarray(pos, dtype=float)
    return Frame(
        step=0,
        box=np.array([[0, L], [0, L], [0, H]], float),
        ids=np.arange(len(pos)),
        types=np.asarray(types),
        radius=np.asarray(radius, float),
        pos=pos,
    )


def test_insertion_probability_next_to_one_sphere_is_the_cut_exclusion_volume():
    L, H = 10.0, 20.0
    pos = np.array([[5.0, 5.0, 5.0]])
    rng = np.random.default_rng(3)
    m = 200_000
    s = insertion_successes(pos, np.array([1.0]), L, H, 1.0, np.array([4.0, 6.0]), m, rng)
    # exclusion sphere of radius 2 cut by the slab |z - 5| <= 1: pi (s^2 u - u^3/3) |_{-1}^{1}
    excluded = math.pi * (4.0 * 2.0 - 2.0 / 3.0)
    p = 1.0 - excluded / (L * L * 2.0)
    assert s[0] / m == pytest.approx(p, abs=4 * math.sqrt(p * (1 - p) / m))


def test_periodic_images_and_walls_are_respected():
    L, H = 10.0, 20.0
    rng = np.random.default_rng(4)
    # a sphere straddling the periodic x boundary excludes the same volume as one in the middle
    a = insertion_successes(
        np.array([[0.2, 5.0, 5.0]]), np.array([1.0]), L, H, 1.0, np.array([3.0, 7.0]), 100_000, rng
    )
    b = insertion_successes(
        np.array([[5.0, 5.0, 5.0]]), np.array([1.0]), L, H, 1.0, np.array([3.0, 7.0]), 100_000, rng
    )
    assert abs(int(a[0]) - int(b[0])) < 4 * math.sqrt(100_000 * 0.1)
    # a slab below the test sphere's radius is unusable (-1)
    c = insertion_successes(
        np.array([[5.0, 5.0, 5.0]]), np.array([1.0]), L, H, 1.0, np.array([0.0, 0.5, 2.0]), 10, rng
    )
    assert c[0] == -1 and c[1] >= 0


def test_second_virial_of_a_uniform_fluid_and_of_a_cut_profile():
    edges = np.linspace(0.0, 40.0, 161)
    n = np.full((2, 160), 1e-3)
    mu = second_virial_excess(edges, n, (1.0, 0.5))
    # uniform (away from the ends): sum_j (4 pi/3)(R_i + R_j)^3 n_j
    v = [4 * math.pi / 3 * (1.0 + r) ** 3 * 1e-3 for r in (1.0, 0.5)]
    assert mu[0, 80] == pytest.approx(sum(v), rel=1e-12)
    # an exponential profile: averaged density exceeds the local one by 3(x cosh x - sinh x)/x^3
    z = 0.5 * (edges[1:] + edges[:-1])
    nexp = np.stack([1e-3 * np.exp(-z), 1e-9 * np.ones_like(z)])
    nbar = exclusion_averaged_densities(edges, nexp, (1.0, 1.0))
    x = 2.0
    factor = 3 * (x * math.cosh(x) - math.sinh(x)) / x**3
    assert nbar[0, 0, 80] / nexp[0, 80] == pytest.approx(
        factor, rel=5e-3
    )  # bins of 0.25: (k w)^2/24


@pytest.fixture(scope="module")
def mc_bed(tmp_path_factory):
    from analysis.reading.reader import read_frames
    from hardspheres.mc import run_mc  # a test may use an engine; the package does not

    d = tmp_path_factory.mktemp("widom")
    run_mc(
        d / "frames.dump",
        d / "sim.json",
        n1=60,
        n2=60,
        radius_ratio=0.7,
        density_ratio=1.0,
        temperature=1.0,
        box_width=16.0,
        lid_height=40.0,
        equilibration_sweeps=1000,
        production_sweeps=6000,
        frame_interval=20,
        checkpoint_interval=100000,
        swap_fraction=0.1,
        target_acceptance=0.4,
        seed=11,
        progress=False,
    )
    frames = list(read_frames(d / "frames.dump"))
    return widom_profile(frames, (1.0, 0.7), (1.0, 0.343), 1.0, 16.0, 40.0, EDGES, 300, seed=5)


def test_local_potential_distribution_theorem_holds_in_the_mc_bed(mc_bed):
    """T ln n_i + mu_i^E + m_i z is the same at every height (exact, layering included)."""
    wp = mc_bed
    for i in range(2):
        ok = np.isfinite(wp.mu_total[i]) & (wp.successes[i] > 200) & (wp.n[i] > 0)
        ok &= wp.n_se[i] / np.where(wp.n[i] > 0, wp.n[i], 1) < 0.1
        se = np.hypot(wp.n_se[i][ok] / wp.n[i][ok], wp.mu_excess_se[i][ok])
        y = wp.mu_total[i][ok]
        w = 1 / se**2
        mean = np.sum(w * y) / np.sum(w)
        assert ok.sum() >= 8
        assert np.all(np.abs(y - mean) < 5 * se), (i, y - mean, se)


def test_measured_excess_matches_the_second_virial_where_dilute(mc_bed):
    wp = mc_bed
    mu2 = second_virial_excess(EDGES, wp.n, (1.0, 0.7))
    nu = 4 * np.pi / 3 * (wp.n[0] + 0.343 * wp.n[1])
    dil = (nu < 0.02) & (wp.z > 3.0) & np.all(wp.successes > 1000, axis=0)
    assert dil.sum() >= 3
    for i in range(2):
        # exact to first order in density: residual O(nu^2) plus the statistical error
        err = np.abs(wp.mu_excess[i][dil] - mu2[i][dil])
        assert np.all(err < 4 * wp.mu_excess_se[i][dil] + 2 * mu2[i][dil] ** 2 + 0.005)


def test_path_lhs_of_eq61_is_a_slope():
    n1 = np.exp(np.linspace(-5, -2, 10))
    mu1 = 2.0 * np.log(n1) + 1.0
    mu2 = 0.5 * np.log(n1)
    lhs, se = path_reversal_lhs(n1, mu1, mu2, 0.343, 1.0)
    assert lhs == pytest.approx(0.343 * 2.0 - 0.5, abs=1e-12)
