"""Tests of theory.fluxes: diffusion fluxes and flux reversal (docs/theory.md §4, §5)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from theory import fluxes as fx
from theory import thermo
from theory import transport as tr

FOUR_PI_3 = 4.0 * np.pi / 3.0
SETTINGS = settings(max_examples=60, deadline=None)


def state_from_nu(nu: float, R: float, x1: float) -> np.ndarray:
    """Number densities (n1, n2) of a mixture with volume fraction nu and number fraction x1."""
    ntot = nu / (FOUR_PI_3 * (x1 + (1.0 - x1) * R**3))
    return ntot * np.array([x1, 1.0 - x1])


REL_GRADIENT = st.one_of(st.just(0.0), st.floats(0.01, 1.0), st.floats(-1.0, -0.01))


@st.composite
def states_and_gradients(draw, nu_max: float = 0.5):
    """Random physical state (nu <= 0.5, R in [0.3, 1], m in [0.05, 1]) and random gradients."""
    R = draw(st.floats(0.3, 1.0))
    m = draw(st.floats(0.05, 1.0))
    nu = draw(st.floats(1e-6, nu_max))
    x1 = draw(st.floats(0.02, 0.98))
    T = draw(st.floats(0.1, 10.0))
    n = state_from_nu(nu, R, x1)
    # gradients on the scale of the state: relative gradients 0 or 0.01 <= |.| <= 1 (tiny
    # nonzero ones would underflow the finite-difference reference below)
    rel = np.array([draw(REL_GRADIENT) for _ in range(3)])
    grad_n = rel[:2] * n
    grad_T = rel[2] * T
    return n, np.array([1.0, R]), np.array([1.0, m]), T, grad_n, grad_T


def fd_pressure_gradient(n, radii, T, grad_n, grad_T, h=1e-5):
    """Directional central difference of thermo.pressure: independent of the Jacobian."""
    up = thermo.pressure(n + h * grad_n, radii, T + h * grad_T)
    down = thermo.pressure(n - h * grad_n, radii, T - h * grad_T)
    return (up - down) / (2.0 * h)


def flux_scale(n, radii, masses, T, grad_p, grad_T, grad_f):
    """|P| times the largest uncancelled term of the three fluxes (the round-off scale).

    P = n^2 m1 m2 D12/rho; terms: (n1 S1/Lambda, rho1/rho) grad p/(nT), (k_T, A1,
    p n1 S1/(nT Lambda)) grad ln T and (n1/(nT)) (n(mu11 - mu12), n_f S1/n) grad f.
    """
    tc = tr.transport_coefficients(n, radii, masses, T)
    jac = thermo.chemical_potential_jacobian(n, radii, T)
    p = thermo.pressure(n, radii, T)
    ntot, rho = n.sum(), n @ masses
    lam, s1 = n @ jac @ n, jac[0] @ n
    nf = -(ntot**2) * (n @ (jac[:, 0] - jac[:, 1])) / lam
    P = ntot**2 * masses.prod() * tc.D12 / rho
    terms = [
        n[0] * s1 / lam * abs(grad_p) / (ntot * T),
        n[0] * masses[0] / rho * abs(grad_p) / (ntot * T),
        abs(tc.kT * grad_T / T),
        tc.A[0] * abs(grad_T / T),
        p * n[0] * s1 / (ntot * T * lam) * abs(grad_T / T),
        n[0] / (ntot * T) * ntot * abs(jac[0, 0] - jac[0, 1]) * abs(grad_f),
        n[0] / (ntot * T) * abs(nf * s1 / ntot) * abs(grad_f),
    ]
    return P * max(terms) + 1e-300


# ---------------------------------------------------------------------------------------------
# the (p, T, f) decomposition
# ---------------------------------------------------------------------------------------------
@settings(max_examples=80, deadline=None)
@given(states_and_gradients())
def test_decomposition_sums_to_direct_flux(sg):
    # docs/theory.md §4 (and §9: the (p, T, f) flux decomposition equals the direct d_1,
    # rel 2e-9).
    # Gradients (grad_p, grad_f) come from an independent route: a finite difference of the
    # pressure (error ~1e-10 relative for h = 1e-5) and grad f = (n2 grad n1 - n1 grad n2)/n^2.
    # Terms cancel (a state near equilibrium, or identical species), so the tolerance is 1e-8
    # of the largest uncancelled term (flux_scale).
    n, radii, masses, T, grad_n, grad_T = sg
    direct = fx.mass_flux(n, radii, masses, T, grad_n, grad_T)
    grad_p = fd_pressure_gradient(n, radii, T, grad_n, grad_T)
    grad_f = (n[1] * grad_n[0] - n[0] * grad_n[1]) / n.sum() ** 2
    scale = flux_scale(n, radii, masses, T, grad_p, grad_T, grad_f)
    parts = fx.flux_components(n, radii, masses, T, grad_p, grad_T, grad_f)
    assert abs(sum(parts) - direct) <= 1e-8 * scale
    # closure="none" decomposes too
    parts0 = fx.flux_components(n, radii, masses, T, grad_p, grad_T, grad_f, closure="none")
    direct0 = fx.mass_flux(n, radii, masses, T, grad_n, grad_T, closure="none")
    assert abs(sum(parts0) - direct0) <= 1e-8 * scale


@SETTINGS
@given(states_and_gradients())
def test_gradient_conversions_round_trip(sg):
    # (grad n_i, grad T) -> (grad p, grad f) -> grad n_i is the identity
    # (docs/theory.md §4, Eq. 33);
    # grad p is checked against the finite difference of the pressure (FD error ~1e-10 of the
    # separate density and temperature terms, which can cancel: tolerance 1e-9 of their sum).
    n, radii, masses, T, grad_n, grad_T = sg
    grad_p = fx.pressure_gradient(n, radii, T, grad_n, grad_T)
    dp_dn = n @ thermo.chemical_potential_jacobian(n, radii, T)
    terms = np.abs(dp_dn * grad_n).sum() + abs(thermo.pressure(n, radii, T) * grad_T / T)
    np.testing.assert_allclose(
        grad_p,
        fd_pressure_gradient(n, radii, T, grad_n, grad_T),
        rtol=1e-8,
        atol=1e-9 * terms + 1e-300,
    )
    grad_f = (n[1] * grad_n[0] - n[0] * grad_n[1]) / n.sum() ** 2
    back = fx.number_density_gradients(n, radii, T, grad_p, grad_T, grad_f)
    np.testing.assert_allclose(back, grad_n, rtol=1e-9, atol=1e-11 * n.max())


@SETTINGS
@given(states_and_gradients())
def test_diffusion_forces_sum_to_zero(sg):
    # docs/theory.md §3.3: d_1 + d_2 = 0 through Gibbs-Duhem and A1 + A2 = p/(nT). Round-off
    # (1e-12) relative to the largest magnitude of the separate terms of Eq. 25.
    n, radii, masses, T, grad_n, grad_T = sg
    d = fx.diffusion_force(n, radii, masses, T, grad_n, grad_T)
    jac = thermo.chemical_potential_jacobian(n, radii, T)
    A = tr.temperature_force_coefficients(n, radii, masses, T)
    grad_p = fx.pressure_gradient(n, radii, T, grad_n, grad_T)
    ntot, rho = n.sum(), n @ masses
    terms = np.concatenate(
        [
            np.abs(n * masses / (ntot * rho * T) * grad_p),
            np.abs((n / (ntot * T))[:, None] * jac * grad_n[None, :]).ravel(),
            np.abs(A * grad_T / T),
        ]
    )
    assert abs(d[0] + d[1]) <= 1e-12 * (terms.max() + 1e-300)


@SETTINGS
@given(states_and_gradients())
def test_mass_flux_definition(sg):
    # j_1 = -(n^2 m1 m2/rho) D12 [d_1 + k_T grad ln T] with D12 = [D12]_2 (docs/theory.md §4); the
    # species-1 diffusion velocity is v_1 = j_1/rho_1 and v_1 - v_2 follows from rho_1 v_1 +
    # rho_2 v_2 = 0: check v_1 - v_2 = -(n^2/(n1 n2)) D12 (d_1 + k_T grad ln T)
    # (docs/theory.md §3.5).
    n, radii, masses, T, grad_n, grad_T = sg
    j1 = fx.mass_flux(n, radii, masses, T, grad_n, grad_T)
    rho_i = n * masses
    v1, v2 = j1 / rho_i[0], -j1 / rho_i[1]
    tc = tr.transport_coefficients(n, radii, masses, T)
    d1 = fx.diffusion_force(n, radii, masses, T, grad_n, grad_T)[0]
    expected = -(n.sum() ** 2 / n.prod()) * tc.D12 * (d1 + tc.kT * grad_T / T)
    np.testing.assert_allclose(v1 - v2, expected, rtol=1e-12, atol=1e-300)


# ---------------------------------------------------------------------------------------------
# ideal-gas and equal-size limits (Eqs. 47-53)
# ---------------------------------------------------------------------------------------------
@SETTINGS
@given(
    st.floats(0.3, 1.0),
    st.floats(0.05, 1.0),
    st.floats(0.02, 0.98),
    st.floats(0.1, 10.0),
    st.lists(REL_GRADIENT, min_size=3, max_size=3),
)
def test_ideal_limit(R, m, x1, T, g):
    # Eqs. 47-49: the general forms tend to the Hirschfelder-Curtiss-Bird ideal forms as nu -> 0.
    # The differences are first order in nu; a scan over R, m, x1 measured them at <= 45 nu
    # times the largest uncancelled term (flux_scale), the same at nu = 1e-7 and 1e-8. At
    # nu = 1e-8 that is <= 4.5e-7, so: 1e-6 relative, or 1e-6 of flux_scale where a component
    # is itself a cancellation (equal masses: no ideal pressure diffusion; small k_T).
    nu = 1e-8
    n = state_from_nu(nu, R, x1)
    radii, masses = np.array([1.0, R]), np.array([1.0, m])
    p = thermo.pressure(n, radii, T)
    args = (n, radii, masses, T, g[0] * p, g[1] * T, g[2])
    scale = flux_scale(*args)
    for a, b in zip(fx.flux_components(*args), fx.flux_components_ideal(*args), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6 * scale)


def test_ideal_limit_is_first_order_in_nu():
    # The general-minus-ideal difference shrinks linearly with nu (a tenfold smaller nu gives a
    # tenfold smaller difference, to 1 %): the ideal forms are the exact nu -> 0 limit.
    radii, masses = np.array([1.0, 0.5]), np.array([1.0, 0.4])
    devs = []
    for nu in (1e-4, 1e-5):
        n = state_from_nu(nu, 0.5, 0.3)
        p = thermo.pressure(n, radii, 1.0)
        a = fx.flux_components(n, radii, masses, 1.0, p, 1.0, 0.5)
        b = fx.flux_components_ideal(n, radii, masses, 1.0, p, 1.0, 0.5)
        devs.append(np.abs(np.array(a) - np.array(b)) / np.abs(np.array(b)))
    np.testing.assert_allclose(devs[0] / devs[1], 10.0, rtol=1e-2)


@SETTINGS
@given(
    st.floats(1e-6, 0.6),
    st.floats(0.05, 1.0),
    st.floats(0.02, 0.98),
    st.floats(0.1, 10.0),
    st.floats(0.3, 1.0),
    st.lists(REL_GRADIENT, min_size=3, max_size=3),
)
def test_equal_size_forms_exact(nu, m, x1, T, R, g):
    # Eqs. 50-53: for equal sizes n1 S1/Lambda = f and n_f = 0 at any nu, so the general forms
    # equal the equal-size forms exactly (round-off of the analytic Jacobian: 1e-10 relative,
    # or 1e-12 of the uncancelled terms where a component vanishes).
    n = state_from_nu(nu, 1.0, x1) / R**3  # two species of radius R at volume fraction nu
    radii, masses = np.array([R, R]), np.array([1.0, m])
    p = thermo.pressure(n, radii, T)
    args = (n, radii, masses, T, g[0] * p, g[1] * T, g[2])
    general = fx.flux_components(*args)
    equal = fx.flux_components_equal_size(*args)
    scale = flux_scale(*args)  # identical species: j^p, j^T vanish by cancellation
    for a, b in zip(general, equal, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12 * scale)
    # Eq. 53 verbatim: j_1^f = -(D12 m1 m2 n^2/rho) grad f, with D12 = [D12]_2
    D12 = tr.binary_diffusivity(n, radii, masses, T)
    np.testing.assert_allclose(
        equal[2], -D12 * masses.prod() * n.sum() ** 2 / (n @ masses) * g[2], rtol=1e-12, atol=1e-300
    )


def test_equal_size_forms_refuse_unequal_radii():
    with pytest.raises(ValueError, match="equal radii"):
        fx.flux_components_equal_size([0.01, 0.01], [1.0, 0.9], [1.0, 0.5], 1.0, 1.0)


# ---------------------------------------------------------------------------------------------
# directions of the fluxes (paper Sec. III.C; docs/theory.md §4)
# ---------------------------------------------------------------------------------------------
@SETTINGS
@given(st.floats(0.3, 1.0), st.floats(0.05, 0.99), st.floats(0.02, 0.98))
def test_heavier_to_high_pressure_and_low_T_ideal(R, m, x1):
    # Ideal limit: j^p along grad p for m1 > m2 (heavy to high pressure); j^T against grad T
    # (k_T > 0: heavy to the cold side), as the paper states after Eq. 49.
    n = state_from_nu(1e-7, R, x1)
    jp, jT, _ = fx.flux_components(n, [1.0, R], [1.0, m], 1.0, 1.0, 1.0, 0.0)
    assert jp > 0.0
    assert jT < 0.0


@SETTINGS
@given(st.floats(1e-6, 0.6), st.floats(0.05, 0.99), st.floats(0.02, 0.98))
def test_heavier_to_high_pressure_equal_sizes(nu, m, x1):
    # Eq. 52: j_1^p ~ (m1 - m2) grad p at any nu for equal sizes.
    n = state_from_nu(nu, 1.0, x1)
    jp, _, _ = fx.flux_components(n, [1.0, 1.0], [1.0, m], 1.0, 1.0)
    assert jp > 0.0


@SETTINGS
@given(st.floats(1e-6, 0.6), st.floats(0.3, 0.99), st.floats(0.02, 0.98))
def test_larger_to_high_pressure_equal_density(nu, R, x1):
    # Equal material density (m2 = R^3) with BMCSL: no pressure-flux reversal at any
    # composition for nu <= 0.6 (docs/theory.md §5 states it for n2 -> 0; a grid scan at finite x1
    # found the bracket n1 S1/Lambda - rho1/rho negative everywhere, minimum |.| ~ 5e-5).
    n = state_from_nu(nu, R, x1)
    jp, _, _ = fx.flux_components(n, [1.0, R], [1.0, R**3], 1.0, 1.0)
    assert jp > 0.0


# ---------------------------------------------------------------------------------------------
# flux reversal (Eqs. 59-62)
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("R", [0.5, 0.7, 0.9])
def test_no_isothermal_flux_reversal_with_bmcsl(R):
    # docs/theory.md §5: with BMCSL mu^E the left side of Eq. 61 is negative for all nu <= 0.6 and
    # R = 0.5, 0.7, 0.9 (equal material density), so the theory never predicts reversal
    # ("the theory does not show a reversal", KMO Sec. IV.B).
    nu = np.linspace(1e-4, 0.6, 61)
    n1 = nu / FOUR_PI_3
    radii, masses = [1.0, R], [1.0, R**3]
    assert not np.any(fx.predicts_flux_reversal(n1, radii, masses))
    lhs, rhs = fx.flux_reversal_criterion(n1, radii, masses)
    assert np.all(lhs < 0.0)
    np.testing.assert_allclose(rhs, 1.0 - R**3, rtol=1e-15)
    bracket = fx.flux_reversal_bracket(n1, radii, masses)
    assert np.all(bracket > 0.0)
    # bracket = m1 (rhs - lhs): the two forms of the criterion agree (round-off)
    np.testing.assert_allclose(bracket, rhs - lhs, rtol=1e-12)


@pytest.mark.parametrize("R", [0.5, 0.7, 0.9])
@pytest.mark.parametrize("nu", [0.05, 0.3, 0.55])
def test_bracket_derivatives_match_analytic_jacobian(R, nu):
    # The central differences of mu^E in n1 equal the analytic Jacobian's excess part
    # mu_i1 - T delta_i1/n1 (docs/theory.md §1.4; Maxwell: d mu_2^E/dn1 = d mu_1^E/dn2). Central
    # difference with rel. step 1e-5: truncation ~1e-10, round-off ~1e-11 relative; 1e-7 allowed.
    n1 = nu / FOUR_PI_3
    n2 = 1e-9  # the analytic Jacobian needs n2 > 0 for its 1/n2 diagonal
    jac = thermo.chemical_potential_jacobian([n1, n2], [1.0, R], 1.0)
    d1, d2 = jac[0, 0] - 1.0 / n1, jac[1, 0]
    masses = [1.0, R**3]
    expected = 1.0 - R**3 + n1 * d2 - R**3 * n1 * d1
    got = fx.flux_reversal_bracket(n1, [1.0, R], masses, n2=n2)
    np.testing.assert_allclose(got, expected, rtol=1e-7)


@pytest.mark.parametrize("R", [0.5, 0.7, 0.9])
@pytest.mark.parametrize("nu", [0.1, 0.4])
def test_bracket_is_small_n2_limit_of_pressure_flux(R, nu):
    # docs/theory.md §5: j_1^p -> [n rho2 D12/(rho n1 (dp/dn1)_T)] {bracket} grad p to first
    # order in
    # n2. With n2/n1 = 1e-6 the neglected terms are O(n2/n1): 1e-5 relative.
    n1 = nu / FOUR_PI_3
    n = np.array([n1, 1e-6 * n1])
    radii, masses = np.array([1.0, R]), np.array([1.0, R**3])
    jp, _, _ = fx.flux_components(n, radii, masses, 1.0, 1.0)
    D12 = tr.binary_diffusivity(n, radii, masses, 1.0)
    dp_dn1 = (
        thermo.pressure([n1 * (1 + 1e-6), 0.0], radii, 1.0)
        - thermo.pressure([n1 * (1 - 1e-6), 0.0], radii, 1.0)
    ) / (2e-6 * n1)
    rho, rho2 = n @ masses, n[1] * masses[1]
    pref = n.sum() * rho2 * D12 / (rho * n1 * dp_dn1)
    expected = pref * fx.flux_reversal_bracket(n1, radii, masses)
    np.testing.assert_allclose(jp, expected, rtol=1e-5)


def test_criterion_with_supplied_excess_chemical_potentials():
    # A user-supplied mu^E (e.g. from measured insertion probabilities): mu_1^E = c T n1,
    # mu_2^E = 0 gives lhs = mbar c n1 exactly (linear, so the central difference is exact to
    # round-off), bracket = m1 - m2 - m2 c n1, and reversal iff mbar c n1 > 1 - mbar (Eq. 61).
    def mu_excess(n, radii, T, c=50.0):
        n = np.asarray(n)
        return np.stack([c * np.asarray(T) * n[..., 0], np.zeros(n.shape[:-1])], axis=-1)

    masses = [1.0, 0.343]
    mbar = 0.343
    n1 = np.array([0.01, 0.03, 0.05])  # mbar c n1 = 0.17, 0.51, 0.86 vs 1 - mbar = 0.657
    lhs, rhs = fx.flux_reversal_criterion(n1, [1.0, 0.7], masses, 2.0, mu_excess)
    np.testing.assert_allclose(lhs, mbar * 50.0 * n1, rtol=1e-8)
    np.testing.assert_allclose(
        fx.flux_reversal_bracket(n1, [1.0, 0.7], masses, 2.0, mu_excess),
        1.0 - mbar - mbar * 50.0 * n1,
        rtol=1e-8,
    )
    assert fx.predicts_flux_reversal(n1, [1.0, 0.7], masses, 2.0, mu_excess).tolist() == [
        False,
        False,
        True,
    ]


def test_bracket_is_temperature_independent_and_dilute_limit():
    # Eq. 61 "is independent of temperature" (mu^E ~ T for hard spheres); at nu -> 0 the bracket
    # is m1 - m2 (mu^E -> 0). Round-off and O(nu) ~ 1e-8.
    n1 = np.array([1e-8, 0.05, 0.1])
    b1 = fx.flux_reversal_bracket(n1, [1.0, 0.7], [1.0, 0.343], 1.0)
    b2 = fx.flux_reversal_bracket(n1, [1.0, 0.7], [1.0, 0.343], 7.5)
    np.testing.assert_allclose(b1, b2, rtol=1e-9)
    np.testing.assert_allclose(b1[0], 1.0 - 0.343, rtol=1e-6)


# ---------------------------------------------------------------------------------------------
# vectorisation and validation
# ---------------------------------------------------------------------------------------------
def test_batch_equals_loop():
    # A (2, 3) batch of states, temperatures and gradients equals the per-state loop.
    rng = np.random.default_rng(3)
    radii, masses = np.array([1.0, 0.7]), np.array([1.0, 0.343])
    n = np.stack(
        [
            state_from_nu(a, 0.7, b)
            for a, b in zip(rng.uniform(0.01, 0.5, 6), rng.uniform(0.1, 0.9, 6), strict=True)
        ]
    ).reshape(2, 3, 2)
    T = rng.uniform(0.5, 2.0, (2, 3))
    grad_n = rng.uniform(-1, 1, (2, 3, 2)) * n
    grad_T = rng.uniform(-1, 1, (2, 3))
    gp, gf = rng.uniform(-1, 1, (2, 3)), rng.uniform(-1, 1, (2, 3))
    j = fx.mass_flux(n, radii, masses, T, grad_n, grad_T)
    d = fx.diffusion_force(n, radii, masses, T, grad_n, grad_T)
    comps = fx.flux_components(n, radii, masses, T, gp, grad_T, gf)
    ideal = fx.flux_components_ideal(n, radii, masses, T, gp, grad_T, gf)
    for idx in np.ndindex(2, 3):
        np.testing.assert_allclose(
            j[idx],
            fx.mass_flux(n[idx], radii, masses, T[idx], grad_n[idx], grad_T[idx]),
            rtol=1e-13,
        )
        np.testing.assert_allclose(
            d[idx],
            fx.diffusion_force(n[idx], radii, masses, T[idx], grad_n[idx], grad_T[idx]),
            rtol=1e-13,
            atol=1e-16,
        )
        one = fx.flux_components(n[idx], radii, masses, T[idx], gp[idx], grad_T[idx], gf[idx])
        onei = fx.flux_components_ideal(
            n[idx], radii, masses, T[idx], gp[idx], grad_T[idx], gf[idx]
        )
        for a, b in zip(comps + ideal, one + onei, strict=True):
            np.testing.assert_allclose(a[idx], b, rtol=1e-13)


def test_invalid_inputs_raise():
    n, radii, masses = [0.01, 0.02], [1.0, 0.5], [1.0, 0.125]
    with pytest.raises(ValueError, match="closure"):
        fx.mass_flux(n, radii, masses, 1.0, [0.0, 0.0], 1.0, closure="bogus")
    with pytest.raises(ValueError, match="grad_n"):
        fx.mass_flux(n, radii, masses, 1.0, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="grad_p"):
        fx.flux_components(n, radii, masses, 1.0, [1.0, 2.0])
    with pytest.raises(ValueError, match="positive"):
        fx.number_density_gradients([0.01, 0.0], radii, 1.0, 1.0)
    with pytest.raises(ValueError, match="temperature"):
        fx.pressure_gradient(n, radii, -1.0, [0.0, 0.0])
    with pytest.raises(ValueError, match="n1"):
        fx.flux_reversal_bracket(0.0, radii, masses)
    with pytest.raises(ValueError, match="rel_step"):
        fx.flux_reversal_bracket(0.01, radii, masses, rel_step=0.5)
