"""Acceptance tests of the transient segregation solver (theory.transient, docs/theory.md §4)."""

from __future__ import annotations

import numpy as np
import pytest

from granseg.stats import fit_relaxation
from theory import transport
from theory.fits import PolynomialTemperature
from theory.transient import (
    TransientBudgetExceeded,
    equilibrium_for_inventory,
    mean_height_gap,
    prescribed_bed_transient,
    segregation_transient,
    slowest_mode,
    uniform_grid,
)

RADII = [1.0, 0.7]
MASSES = [1.0, 0.343]


@pytest.fixture(scope="module")
def isothermal_run():
    grid = uniform_grid(0.0, 10.0, 24)
    n0 = np.full((2, grid.cells), 0.04)
    res = segregation_transient(grid, n0, RADII, MASSES, 1.0, t_end=400.0)
    return grid, res


def test_isothermal_long_time_state_is_the_equilibrium_profile(isothermal_run):
    grid, res = isothermal_run
    eq = equilibrium_for_inventory(grid, res.inventory[0], RADII, MASSES, 1.0)
    # isothermal: the discrete steady state is the exact ODE profile at the cell centres
    assert np.max(np.abs(res.n[-1] / eq - 1.0)) < 1e-8
    nu = 4 * np.pi / 3 * (res.n[-1].T @ np.array(RADII) ** 3)
    assert nu.max() > 0.3  # a dense bottom, not a dilute gas


def test_mass_of_each_species_conserved(isothermal_run):
    _, res = isothermal_run
    assert np.max(np.abs(res.inventory / res.inventory[0] - 1.0)) < 1e-10


def test_heavy_large_species_sinks_and_gap_relaxes_on_the_slowest_mode(isothermal_run):
    _, res = isothermal_run
    assert res.gap[0] == pytest.approx(0.0, abs=1e-12)
    assert res.gap[-1] < -1.5
    tau, ev = slowest_mode(res, RADII, MASSES, 1.0)
    fit = fit_relaxation(res.t, res.gap, t_min=2.0)
    # the gap's late approach is the slowest mode (a single exponential after the fast modes)
    assert fit.tau == pytest.approx(tau, rel=0.03)
    assert np.all(ev.real[2:] < 0.0)


def test_chute_long_time_state_converges_to_the_ode_profile_at_second_order():
    T = PolynomialTemperature((2.0, -0.08))
    errs = []
    for cells in (12, 24):
        grid = uniform_grid(0.0, 10.0, cells)
        n0 = np.full((2, cells), 0.04)
        res = segregation_transient(
            grid, n0, RADII, MASSES, T, beta_deg=25.0, t_end=300.0, t_eval=[0.0, 300.0]
        )
        eq = equilibrium_for_inventory(grid, res.inventory[0], RADII, MASSES, T, beta_deg=25.0)
        errs.append(np.max(np.abs(res.n[-1] / eq - 1.0)))
        assert np.max(np.abs(res.inventory[-1] / res.inventory[0] - 1.0)) < 1e-10
    assert errs[1] < 2e-5
    assert 3.0 < errs[0] / errs[1] < 5.0  # O(dz^2)


@pytest.mark.parametrize(
    "kw",
    [
        {"pressure_diffusion": False},
        pytest.param({"temperature_diffusion": False}, marks=pytest.mark.slow),
        pytest.param({"closure": "none"}, marks=pytest.mark.slow),
    ],
)
def test_ablations_reach_the_matching_ode_profiles(kw):
    T = PolynomialTemperature((2.0, -0.08))
    grid = uniform_grid(0.0, 8.0, 16)
    n0 = np.full((2, grid.cells), 0.03)
    if True:
        res = segregation_transient(
            grid, n0, RADII, MASSES, T, beta_deg=25.0, t_end=300.0, t_eval=[0.0, 300.0], **kw
        )
        eq = equilibrium_for_inventory(
            grid, res.inventory[0], RADII, MASSES, T, beta_deg=25.0, **kw
        )
        assert np.max(np.abs(res.n[-1] / eq - 1.0)) < 2e-4, kw  # O(dz^2), dz = 0.5


@pytest.mark.slow
def test_relaxation_time_independent_of_the_mechanical_stiffness():
    grid = uniform_grid(0.0, 10.0, 20)
    n0 = np.full((2, grid.cells), 0.04)
    taus = []
    for k in (1e3, 1e4):
        res = segregation_transient(
            grid, n0, RADII, MASSES, 1.0, t_end=300.0, t_eval=[0.0, 300.0], mechanical_stiffness=k
        )
        taus.append(slowest_mode(res, RADII, MASSES, 1.0)[0])
    assert taus[0] == pytest.approx(taus[1], rel=1e-3)


def _tracer(cells):
    """Dilute identical species in zero gravity: f obeys df/dt = D12 d2f/dz2 (docs/theory.md §4)."""
    L, nt = 10.0, 2e-6
    grid = uniform_grid(0.0, L, cells)
    z = grid.centres
    f0 = 0.5 + 0.3 * np.cos(np.pi * z / L) + 0.1 * np.cos(3 * np.pi * z / L)
    D = float(transport.binary_diffusivity([nt / 2, nt / 2], [1, 1], [1, 1], 1.0))
    k1 = (np.pi / L) ** 2 * D
    t_end = 0.3 / k1
    res = segregation_transient(
        grid,
        np.stack([nt * f0, nt * (1 - f0)]),
        [1.0, 1.0],
        [1.0, 1.0],
        1.0,
        gravity=0.0,
        t_end=t_end,
        t_eval=np.linspace(0.0, t_end, 4),
        rtol=1e-10,
        atol=1e-20,
    )
    f = res.n[:, 0] / res.n.sum(axis=1)
    exact = (
        0.5
        + 0.3 * np.exp(-k1 * res.t[:, None]) * np.cos(np.pi * z / L)
        + 0.1 * np.exp(-9 * k1 * res.t[:, None]) * np.cos(3 * np.pi * z / L)
    )
    return np.max(np.abs(f - exact)), res


def test_dilute_tracer_diffusion_matches_the_cosine_mode_solution():
    err16, _ = _tracer(16)
    err32, res = _tracer(32)
    assert err32 < 4e-4  # of an amplitude 0.4
    assert 3.0 < err16 / err32 < 5.0  # discretisation error, second order
    assert np.max(np.abs(res.inventory / res.inventory[0] - 1.0)) < 1e-10


def test_prescribed_bed_at_the_hydrostatic_nu_reaches_the_ode_profile():
    grid = uniform_grid(0.0, 8.0, 16)
    radii, masses, T = [1.0, 1.0], [1.0, 0.5], 0.5
    eq = equilibrium_for_inventory(grid, [0.2, 0.2], radii, masses, T)
    nu = 4 * np.pi / 3 * eq.sum(axis=0)
    assert nu.max() > 0.3
    n1 = 0.5 * nu / (4 * np.pi / 3)  # mixed start at the same nu(z)
    res = prescribed_bed_transient(
        grid,
        nu,
        n1 * 0.2 / (n1.sum() * grid.dz),
        radii,
        masses,
        T,
        t_end=100.0,
        t_eval=[0.0, 100.0],
    )
    assert np.max(np.abs(res.inventory / res.inventory[0] - 1.0)) < 1e-10
    nu_end = 4 * np.pi / 3 * res.n[-1].sum(axis=0)
    assert np.max(np.abs(nu_end - nu)) < 1e-12
    # composition-only steady state at the equilibrium nu(z) is the full equilibrium (Eq. 21)
    assert np.max(np.abs(res.n[-1] / eq - 1.0)) < 2e-6
    tau, _ = slowest_mode(res, radii, masses, T, nu=nu)
    assert tau > 0.0


def test_budget_bounds_the_solve():
    grid = uniform_grid(0.0, 10.0, 20)
    with pytest.raises(TransientBudgetExceeded, match="max_rhs_evaluations"):
        segregation_transient(
            grid, np.full((2, 20), 0.04), RADII, MASSES, 1.0, t_end=300.0, max_rhs_evaluations=10
        )


def test_bad_input_is_refused():
    grid = uniform_grid(0.0, 10.0, 20)
    with pytest.raises(ValueError, match="n_initial"):
        segregation_transient(grid, np.full((2, 19), 0.04), RADII, MASSES, 1.0, t_end=1.0)
    with pytest.raises(ValueError, match="temperature"):
        segregation_transient(
            grid,
            np.full((2, 20), 0.04),
            RADII,
            MASSES,
            PolynomialTemperature((1.0, -0.2)),
            t_end=1.0,
        )
    with pytest.raises(ValueError, match="cells"):
        uniform_grid(0.0, 1.0, 2)


def test_gap_and_fit_helpers():
    assert float(mean_height_gap([0.5, 1.5], [[3.0, 1.0], [1.0, 3.0]])) == pytest.approx(-0.5)
    t = np.linspace(0.0, 60.0, 300)
    rng = np.random.default_rng(1)
    g = -2.0 + 2.0 * np.exp(-t / 9.0) + rng.normal(0, 0.01, t.size)
    fit = fit_relaxation(t, g)
    assert fit.tau == pytest.approx(9.0, abs=4 * fit.tau_se)
    assert fit.g_inf == pytest.approx(-2.0, abs=0.02)


def test_prescribed_bed_at_high_peclet_stays_physical_and_segregates_fully():
    """T small against the weight difference: the theory segregates on T/(dm g) = 0.02 R1, below
    the cell (Pe ~ 25); the hybrid upwind drift keeps every cell in 0 <= V1 n1 <= nu to the
    tolerance (the central form drove the bottom cell past pure species 1), conserves each
    species exactly and ends with the heavy species filling the bottom half (gap -H/2)."""
    grid = uniform_grid(0.0, 8.0, 16)
    nu = np.full(grid.cells, 0.5)
    v = 4 * np.pi / 3
    res = prescribed_bed_transient(
        grid, nu, 0.5 * nu / v, [1.0, 1.0], [1.0, 0.5], 0.01, t_end=2000.0, rtol=1e-6
    )
    share = v * res.n[:, 0] / nu
    # within the integrator's tolerance (rtol 1e-6); the central form overshot by 0.16-0.29
    assert share.min() > -1e-6 and share.max() < 1.0 + 1e-6
    assert np.max(np.abs(res.inventory / res.inventory[0] - 1.0)) < 1e-10
    assert res.settings["peclet_max"] > 2.0
    assert res.gap[-1] == pytest.approx(-4.0, abs=0.1)


def test_relaxation_fit_of_a_gap_settled_before_the_first_time_is_finite():
    """A gap that has relaxed long before t_min: tau far below t_min, no overflow; g0 unknown."""
    import math

    t = np.linspace(100.0, 400.0, 120)
    g = -0.5 + 1e-3 * np.sin(t)  # flat: settled within the kick
    fit = fit_relaxation(t, g, t_min=100.0)
    assert math.isfinite(fit.g_inf) and abs(fit.g_inf + 0.5) < 1e-2
    assert not fit.resolved and fit.tau is None  # no relaxation left in the data to fit
