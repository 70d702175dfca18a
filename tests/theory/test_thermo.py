"""Tests of theory.thermo: BMCSL identities, limits and reference values (docs/theory.md §3.7)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from theory import thermo

FOUR_PI_3 = 4.0 * np.pi / 3.0


def state_from_nu(nu: float, R: float, x1: float = 0.5) -> np.ndarray:
    """Number densities with volume fraction nu, radii (1, R) and number fraction x1."""
    n_tot = nu / (FOUR_PI_3 * (x1 + (1.0 - x1) * R**3))
    return np.array([x1 * n_tot, (1.0 - x1) * n_tot])


# hypothesis strategy: physical states, nu up to 0.6, size ratio 0.3..1, any composition
states = st.tuples(
    st.floats(1e-3, 0.6),  # nu
    st.floats(0.3, 1.0),  # R = R2/R1
    st.floats(0.02, 0.98),  # x1
    st.floats(0.05, 20.0),  # T
)
PROP = settings(max_examples=80, deadline=None)


# ---------------------------------------------------------------------------------------------
# docs/theory.md §3.7 reference values (T = 1, n1 = n2). They are printed with 5-6 significant
# digits
# (1e-5 relative or better); a computed value must round to the printed one, i.e. lie within
# half a unit of its last printed digit.
# ---------------------------------------------------------------------------------------------
REFERENCE = [
    # R, nu, n_i (as printed), g11, g12, g22, p, mu11, mu12, mu22, mu1/T, mu2/T
    ("1.0", "0.30", "0.035810", "2.47813", "2.47813", "2.47813", "0.284600",
     "157.026", "129.101", "157.026", "1.542188", "1.542188"),
    ("0.7", "0.20", "0.035552", "1.81814", "1.71089", "1.63760", "0.166007",
     "112.839", "44.985", "50.939", "-0.311891", "-1.667503"),
    ("0.5", "0.40", "0.084883", "3.97577", "3.10446", "2.70690", "1.006793",
     "289.738", "68.225", "27.113", None, None),
]  # fmt: skip


def assert_rounds_to(value: float, printed: str) -> None:
    """value rounds to the printed decimal string (tolerance: half a unit of the last digit)."""
    decimals = len(printed.split(".")[1])
    half_unit = 0.5 * 10.0 ** (-decimals)
    assert abs(value - float(printed)) <= half_unit * (1 + 1e-9), (value, printed)


@pytest.mark.parametrize("row", REFERENCE, ids=["R1", "R0.7", "R0.5"])
def test_reference_values_theory_md_3_7(row):
    R, nu = float(row[0]), float(row[1])
    n = state_from_nu(nu, R)
    radii = np.array([1.0, R])
    # the table's n_i are the nu-defined states, rounded
    assert_rounds_to(n[0], row[2])
    assert float(thermo.volume_fraction(n, radii)) == pytest.approx(nu, rel=1e-12)
    g = thermo.contact_values(n, radii)
    for value, printed in zip([g[0, 0], g[0, 1], g[1, 1]], row[3:6], strict=True):
        assert_rounds_to(value, printed)
    assert g[0, 1] == g[1, 0]
    assert_rounds_to(float(thermo.pressure(n, radii, 1.0)), row[6])
    J = thermo.chemical_potential_jacobian(n, radii, 1.0)
    for value, printed in zip([J[0, 0], J[0, 1], J[1, 1]], row[7:10], strict=True):
        assert_rounds_to(value, printed)
    if row[10] is not None:
        mu = thermo.chemical_potentials(n, radii, 1.0)
        assert_rounds_to(mu[0], row[10])
        assert_rounds_to(mu[1], row[11])


# ---------------------------------------------------------------------------------------------
# identities
# ---------------------------------------------------------------------------------------------
@PROP
@given(states)
def test_pressure_eq6_equals_bmcsl_moment_form(s):
    # Eq. 6 with the Eq. 7 contact values is the BMCSL equation of state (docs/theory.md §1.2, [V]);
    # two different algebraic routes, so agreement to round-off (1e-12) tests both
    nu, R, x1, T = s
    n, radii = state_from_nu(nu, R, x1), np.array([1.0, R])
    assert thermo.pressure(n, radii, T) == pytest.approx(thermo.pressure_bmcsl(n, radii, T), 1e-12)


@PROP
@given(states)
def test_free_energy_mu_equals_reed_gubbins_eq9(s):
    # docs/theory.md §1.3 [V]: Eq. 9 equals the free-energy derivative; the Reed-Gubbins brackets
    # cancel to O(nu^3)/nu^2, costing ~eps/nu^2 of relative accuracy, hence 1e-8 absolute
    nu, R, x1, T = s
    n, radii = state_from_nu(nu, R, x1), np.array([1.0, R])
    a = thermo.chemical_potentials(n, radii, T)
    b = thermo.chemical_potentials_reed_gubbins(n, radii, T)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-8 * T)


def _fd_mu_jacobian(n, radii, T, rel=1e-6):
    """Central finite differences of thermo.chemical_potentials, column k = d/dn_k."""
    J = np.empty((2, 2))
    for k in range(2):
        h = rel * n[k]
        e = np.zeros(2)
        e[k] = h
        mp = thermo.chemical_potentials(n + e, radii, T)
        mm = thermo.chemical_potentials(n - e, radii, T)
        J[:, k] = (mp - mm) / (2.0 * h)
    return J


@PROP
@given(states)
def test_jacobian_matches_central_differences(s):
    # analytic Phi_pq against central differences of mu_i (docs/theory.md §1.4: relative step
    # 1e-6 is
    # good to ~1e-8); tolerance 1e-6 of the largest element
    nu, R, x1, T = s
    n, radii = state_from_nu(nu, R, x1), np.array([1.0, R])
    J = thermo.chemical_potential_jacobian(n, radii, T)
    J_fd = _fd_mu_jacobian(n, radii, T)
    np.testing.assert_allclose(J, J_fd, rtol=0, atol=1e-6 * np.abs(J).max())


@PROP
@given(states)
def test_maxwell_symmetry(s):
    # (a) mu_12 = mu_21: exact for the analytic Jacobian, and (independently) for finite
    # differences of mu_i, which tests that mu_i is the gradient of one free energy
    nu, R, x1, T = s
    n, radii = state_from_nu(nu, R, x1), np.array([1.0, R])
    J = thermo.chemical_potential_jacobian(n, radii, T)
    assert J[0, 1] == pytest.approx(J[1, 0], rel=1e-13)
    J_fd = _fd_mu_jacobian(n, radii, T)
    assert J_fd[0, 1] == pytest.approx(J_fd[1, 0], rel=1e-6, abs=1e-7 * np.abs(J).max())


@PROP
@given(states)
def test_gibbs_duhem(s):
    # (b) dp/dn_k = sum_i n_i mu_ik at constant T, with p from Eq. 6 (central differences of p:
    # truncation and round-off ~1e-9 relative, tolerance 1e-7)
    nu, R, x1, T = s
    n, radii = state_from_nu(nu, R, x1), np.array([1.0, R])
    J = thermo.chemical_potential_jacobian(n, radii, T)
    for k in range(2):
        h = 1e-6 * n[k]
        e = np.zeros(2)
        e[k] = h
        dp = (thermo.pressure(n + e, radii, T) - thermo.pressure(n - e, radii, T)) / (2 * h)
        assert dp == pytest.approx(n @ J[:, k], rel=1e-7)


@PROP
@given(st.floats(1e-3, 0.6), st.floats(0.02, 0.98), st.floats(0.05, 20.0), st.floats(0.3, 2.0))
def test_equal_size_reduces_to_carnahan_starling(nu, x1, T, R):
    # docs/theory.md §1.5: for R1 = R2 BMCSL is exactly Carnahan-Starling (rtol 1e-12:
    # round-off only)
    n, radii = state_from_nu(nu, 1.0, x1) / R**3, np.array([R, R])
    ntot = n.sum()
    assert float(thermo.volume_fraction(n, radii)) == pytest.approx(nu, rel=1e-12)
    assert thermo.pressure(n, radii, T) == pytest.approx(
        thermo.pressure_carnahan_starling(ntot, R, T), rel=1e-12
    )
    np.testing.assert_allclose(
        thermo.contact_values(n, radii), thermo.contact_value_equal_size(nu), rtol=1e-12
    )
    np.testing.assert_allclose(
        thermo.chemical_potentials(n, radii, T),
        thermo.chemical_potentials_equal_size(n, R, T),
        rtol=1e-11,
        atol=1e-12 * T,
    )
    # mu^ex/T = F + nu Z exactly (Eq. 17-18)
    assert thermo.excess_chemical_potential_equal_size(nu) == pytest.approx(
        thermo.free_energy_function_equal_size(nu)
        + nu * thermo.compressibility_carnahan_starling(nu),
        rel=1e-13,
    )


@PROP
@given(st.floats(1e-3, 0.6), st.floats(0.02, 0.98), st.floats(0.05, 20.0), st.floats(0.3, 2.0))
def test_equal_size_jacobian_offset_G(nu, x1, T, R):
    # (d) equal sizes: mu_ik - T delta_ik / n_i is the same G for every (i, k) (docs/theory.md §1.5)
    n, radii = state_from_nu(nu, 1.0, x1) / R**3, np.array([R, R])
    J = thermo.chemical_potential_jacobian(n, radii, T)
    off = J - T * np.diag(1.0 / n)
    G = thermo.jacobian_offset_equal_size(n.sum(), R, T)
    np.testing.assert_allclose(off, np.full((2, 2), G), rtol=1e-10)


def test_ideal_limit_and_second_virial():
    # (c) nu -> 0: mu_ik -> T delta_ik / n_i, p -> nT. The leading corrections are the exact
    # second virial coefficients B_ik = (2 pi / 3) R_ik^3: p/(nT) - 1 = sum_ik x_i x_k B_ik n and
    # mu_i^ex / T = 2 sum_k B_ik n_k. At nu = 1e-8 the next order is ~1e-8 relative.
    T = 1.7
    radii = np.array([1.0, 0.45])
    n = state_from_nu(1e-8, 0.45, 0.3)
    B = (2.0 * np.pi / 3.0) * np.add.outer(radii, radii) ** 3
    x = n / n.sum()
    p = float(thermo.pressure(n, radii, T))
    assert p == pytest.approx(float(thermo.pressure_ideal(n, T)), rel=1e-7)
    assert (p / (n.sum() * T) - 1.0) / n.sum() == pytest.approx(x @ B @ x, rel=1e-6)
    mu_ex = thermo.excess_chemical_potentials(n, radii, T)
    np.testing.assert_allclose(mu_ex / T, 2.0 * B @ n, rtol=1e-6)
    np.testing.assert_allclose(
        thermo.chemical_potentials(n, radii, T) - thermo.chemical_potentials_ideal(n, T),
        mu_ex,
        rtol=1e-12,
        atol=1e-13 * T,  # the subtraction of two ln n ~ -20 leaves ~20 eps of round-off
    )
    J = thermo.chemical_potential_jacobian(n, radii, T)
    J_id = thermo.chemical_potential_jacobian_ideal(n, T)
    # relative deviation is O(nu): mu_ik n_i / T - delta_ik = 2 B_ik n_i
    np.testing.assert_allclose((J - J_id) / T, 2.0 * B, rtol=1e-6)


def test_zero_density_is_finite_where_it_should_be():
    # an empty system is the ideal gas: zero excess, zero pressure, g = 1
    radii = np.array([1.0, 0.6])
    n = np.zeros(2)
    assert float(thermo.pressure(n, radii, 1.0)) == 0.0
    np.testing.assert_array_equal(thermo.excess_chemical_potentials(n, radii, 1.0), 0.0)
    np.testing.assert_allclose(thermo.contact_values(n, radii), 1.0)


def test_series_and_closed_form_join_smoothly():
    # q, q', q'' switch from the power series to closed form at nu = 0.2; the two must agree
    # there to round-off of the closed form (~1e-13 relative at x = 0.2)
    radii = np.array([1.0, 0.7])
    lo = state_from_nu(0.2 * (1 - 1e-13), 0.7)
    hi = state_from_nu(0.2 * (1 + 1e-13), 0.7)
    for f in (thermo.chemical_potential_jacobian, thermo.excess_chemical_potentials):
        np.testing.assert_allclose(f(lo, radii, 1.0), f(hi, radii, 1.0), rtol=1e-11)


def test_vectorised_over_leading_axes():
    # a (3, 4) batch of states with a broadcast T gives exactly the state-by-state results
    rng = np.random.default_rng(1)
    radii = np.array([1.0, 0.55])
    nu = rng.uniform(0.01, 0.55, size=(3, 4))
    x1 = rng.uniform(0.1, 0.9, size=(3, 4))
    n = np.stack([state_from_nu(a, 0.55, b) for a, b in zip(nu.ravel(), x1.ravel(), strict=True)])
    n = n.reshape(3, 4, 2)
    T = rng.uniform(0.5, 2.0, size=(3, 4))
    fns = [
        (thermo.pressure, True),
        (thermo.chemical_potentials, True),
        (thermo.chemical_potential_jacobian, True),
        (thermo.excess_chemical_potentials, True),
        (thermo.contact_values, False),
        (thermo.moments, False),
    ]
    for f, takes_T in fns:
        batch = f(n, radii, T) if takes_T else f(n, radii)
        for idx in np.ndindex(3, 4):
            one = f(n[idx], radii, T[idx]) if takes_T else f(n[idx], radii)
            np.testing.assert_allclose(batch[idx], one, rtol=1e-14)


@pytest.mark.parametrize(
    "n, radii, match",
    [
        ([0.3, 0.0], [1.0, 1.0], "nu = 1.2"),  # nu = 4 pi / 3 * 0.3 > 1
        ([-0.01, 0.02], [1.0, 0.5], "non-negative"),
        ([0.01, 0.02, 0.03], [1.0, 0.5], "shape"),
        ([0.01, 0.02], [1.0, -0.5], "positive"),
    ],
)
def test_invalid_states_raise(n, radii, match):
    for f in (thermo.pressure, thermo.chemical_potentials, thermo.chemical_potential_jacobian):
        with pytest.raises(ValueError, match=match):
            f(n, radii, 1.0)
    with pytest.raises(ValueError, match=match):
        thermo.contact_values(n, radii)


def test_equal_size_forms_reject_nu_beyond_close_packing():
    with pytest.raises(ValueError, match="> 0.64"):
        thermo.contact_value_equal_size(1.0)
    with pytest.raises(ValueError, match="> 0.64"):
        thermo.contact_value_equal_size(0.65)
    with pytest.raises(ValueError, match="> 0.64"):
        thermo.pressure_carnahan_starling(0.3, 1.0, 1.0)
    assert np.isfinite(thermo.contact_value_equal_size(0.64))
