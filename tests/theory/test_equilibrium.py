"""Tests of theory.equilibrium: Eq. 11 and the chute ODE of Eqs. 27-30 (docs/theory.md §2, §3.6)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from theory import _kernels as K
from theory import closures, thermo
from theory import equilibrium as eq
from theory.fits import ConstantTemperature, LinearTemperature, PolynomialTemperature
from theory.transport import (
    sonine_brackets,
    sonine_right_hand_sides,
    transport_coefficients,
)

FOUR_PI_3 = 4.0 * np.pi / 3.0


def state_from_nu(nu: float, R: float, x1: float = 0.5) -> np.ndarray:
    n_tot = nu / (FOUR_PI_3 * (x1 + (1.0 - x1) * R**3))
    return np.array([x1 * n_tot, (1.0 - x1) * n_tot])


# ---------------------------------------------------------------------------------------------
# isothermal elastic case (Eq. 11)
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("rho, T", [(0.5, 1.0), (0.25, 2.0), (0.8, 0.5)])
def test_equal_size_slope_is_exact_at_high_density(rho, T):
    # seed Eq. 21: for equal sizes ln(n1/n2) is a straight line of slope -(1 - rho)/T at any nu
    # (docs/theory.md §2 [V]: -0.5000 at rho = 0.5, T = 1, nu ~ 0.42). The ODE is solved to
    # rtol 1e-10, so the slope is exact to ~1e-9.
    z0 = 4.0
    n0 = state_from_nu(0.42, 1.0)
    z = np.linspace(0.5, 40.5, 41)  # z0 = 4 is not among them (slope needs z != z0)
    n = eq.isothermal_profile(z, z0, n0, [1.0, 1.0], [1.0, rho], T)
    nu = thermo.volume_fraction(n.T, [1.0, 1.0])
    assert nu.max() > 0.42 and nu.min() < 0.32  # the profile spans dense and looser states
    slope = (np.log(n[0] / n[1]) - math.log(n0[0] / n0[1])) / (z - z0)
    np.testing.assert_allclose(slope, -(1.0 - rho) / T, rtol=1e-8)
    line = eq.number_ratio_line(z, z0, n0, [1.0, rho], T)
    np.testing.assert_allclose(np.log(n[0] / n[1]), line, rtol=0, atol=1e-8)


def test_dilute_limit_is_barometric():
    # Eq. 14: n_i = n_i0 exp(-m_i (z - z0)/T). At nu ~ 1e-9 the BMCSL corrections are ~1e-9.
    radii, masses, T, z0 = [1.0, 0.6], [1.0, 0.6**3], 1.3, 2.0
    n0 = state_from_nu(1e-9, 0.6, 0.4)
    z = np.array([0.0, 1.0, 2.5, 7.0, 15.0])
    n = eq.isothermal_profile(z, z0, n0, radii, masses, T)
    expected = n0[:, None] * np.exp(-np.outer(masses, z - z0) / T)
    np.testing.assert_allclose(n, expected, rtol=1e-7)
    # and the ideal-gas number-ratio line (Eq. 16) holds in this limit
    np.testing.assert_allclose(
        np.log(n[0] / n[1]), eq.number_ratio_line(z, z0, n0, masses, T), atol=1e-7
    )


def test_unequal_sizes_depart_from_the_ideal_line_at_high_density():
    # Eq. 21 is exact only for equal sizes: for R = 0.7 at nu ~ 0.3 the excess chemical
    # potentials differ, so the ODE's ln(n1/n2) must leave the ideal line (by more than 1e-2,
    # far above the 1e-10 solver error); a test that the ODE is not secretly ideal.
    z0, n0 = 3.0, state_from_nu(0.3, 0.7)
    z = np.array([0.0, 1.0, 2.0])
    n = eq.isothermal_profile(z, z0, n0, [1.0, 0.7], [1.0, 0.343], 1.0)
    dev = np.log(n[0] / n[1]) - eq.number_ratio_line(z, z0, n0, [1.0, 0.343], 1.0)
    assert np.abs(dev).max() > 1e-2


def test_rhs_equals_linear_solve_of_eq11():
    # Eqs. 29-30 (Cramer's rule on ln n) against a direct solve of sum_k mu_ik dn_k = -H_i
    n, radii, T, H = state_from_nu(0.35, 0.5, 0.3), np.array([1.0, 0.5]), 0.7, np.array([1, 0.2])
    J = thermo.chemical_potential_jacobian(n, radii, T)
    np.testing.assert_allclose(eq.equilibrium_rhs(n, radii, T, H), np.linalg.solve(J, -H), 1e-12)


def test_hydrostatic_balance_isothermal():
    # Eq. 5: dp/dz = -rho g, with p from thermo.pressure (Eq. 6) along the solved profile.
    # Central differences with h = 1e-3 have truncation ~h^2 ~ 1e-6 relative and ODE noise
    # ~1e-10/h ~ 1e-7, hence 2e-6.
    radii, masses = np.array([1.0, 0.5]), np.array([1.0, 0.125])
    z0, n0, h = 3.0, state_from_nu(0.4, 0.5), 1e-3
    zc = np.array([0.5, 2.0, 3.0, 6.0, 10.0])
    z = np.concatenate([zc - h, zc + h, zc])
    n = eq.isothermal_profile(z, z0, n0, radii, masses, 1.0)
    p = thermo.pressure(n.T, radii, 1.0)
    dpdz = (p[5:10] - p[:5]) / (2 * h)
    rho = masses @ n[:, 10:]
    np.testing.assert_allclose(dpdz, -rho, rtol=2e-6)


def test_order_of_z_is_kept_and_z0_need_not_be_in_z():
    radii, masses, z0 = [1.0, 0.7], [1.0, 0.343], 2.5
    n0 = state_from_nu(0.3, 0.7)
    z = np.array([7.0, 0.3, 2.5, 4.0, 0.3, 10.0, 1.0])
    n = eq.isothermal_profile(z, z0, n0, radii, masses, 1.0)
    order = np.argsort(z, kind="stable")
    n_sorted = eq.isothermal_profile(z[order], z0, n0, radii, masses, 1.0)
    np.testing.assert_allclose(n[:, order], n_sorted, rtol=1e-12)
    np.testing.assert_array_equal(n[:, 2], n0)  # z = z0 returns the boundary condition
    np.testing.assert_array_equal(n[:, 1], n[:, 4])  # duplicates agree
    # heights only above (or only below) z0 need only one branch
    up = eq.isothermal_profile([4.0, 7.0], z0, n0, radii, masses, 1.0)
    np.testing.assert_allclose(up, n[:, [3, 0]], rtol=1e-9)


def test_close_packing_raises_a_clear_error():
    # integrating down from a dense state reaches nu = 0.64: the error names z, n1, n2, nu
    # and suggests a higher z0 or lower densities
    radii, masses, z0 = [1.0, 0.7], [1.0, 0.343], 6.0
    n0 = state_from_nu(0.5, 0.7)
    with pytest.raises(eq.ProfileError, match=r"nu = 0\.64.*higher z0") as info:
        eq.isothermal_profile(np.array([0.0, 6.0, 9.0]), z0, n0, radii, masses, 0.1)
    err = info.value
    assert isinstance(err, ValueError)
    assert 0.0 < err.z < z0
    assert float(thermo.volume_fraction(err.n, radii)) == pytest.approx(0.64, rel=1e-6)
    assert "n1 =" in str(err) and "n2 =" in str(err)
    # a start above close packing is refused before any integration
    with pytest.raises(eq.ProfileError, match="higher z0"):
        eq.isothermal_profile([1.0], z0, state_from_nu(0.66, 0.7), radii, masses, 1.0)
    # the heights above the failure point still solve
    n = eq.isothermal_profile([err.z + 0.01, 9.0], z0, n0, radii, masses, 0.1)
    assert np.all(np.isfinite(n))


def test_invalid_inputs():
    with pytest.raises(ValueError, match="positive"):
        eq.isothermal_profile([1.0], 0.0, [0.01, 0.0], [1.0, 1.0], [1.0, 0.5], 1.0)
    with pytest.raises(ValueError, match="temperature"):
        eq.isothermal_profile([1.0], 0.0, [0.01, 0.01], [1.0, 1.0], [1.0, 0.5], 0.0)
    with pytest.raises(ValueError, match="closure"):
        eq.chute_profile([1.0], 0.0, [0.01, 0.01], [1, 1], [1, 0.5], 1.0, closure="bogus")


# ---------------------------------------------------------------------------------------------
# chute ODE (Eqs. 27-30)
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("closure", closures.kernel_closures())
def test_compiled_B_matches_both_forms_of_eq_27(closure):
    # docs/theory.md §3.6: B_i = n A_i/n_i + a_i0/(n_i t_i0) = (n/n_i)(A_i + s_i k_T). The ODE's
    # kernel (every closure of theory.closures with a kernel code) is compared with the first
    # form, built from A_i, a_i0, t_i0 of the public API, and with the second, with the
    # closure's k_T; for "enskog" k_T = alpha_1^T/alpha_1^D from a LAPACK solve of the Sonine
    # system (independent of the kernel's Cramer's rule); random states with both species
    # present (x1 in [0.02, 0.98]); round-off of a 3x3 solve, 1e-12
    rng = np.random.default_rng(7)
    for _ in range(60):
        R, mbar = rng.uniform(0.3, 1.0), rng.uniform(0.05, 1.5)
        n = state_from_nu(rng.uniform(1e-3, 0.6), R, rng.uniform(0.02, 0.98))
        radii, masses = [1.0, R], [1.0, mbar]
        consts, code = K.bracket_constants(1.0, mbar), closures.get(closure).code
        b = K.temperature_coefficients(n[0], n[1], 1.0, R, 1.0, mbar, consts, code)
        tc = transport_coefficients(n, radii, masses, 1.0, closure=closure)
        np.testing.assert_allclose(b, n.sum() * tc.A / n + tc.a0 / (n * tc.t0), rtol=1e-12)
        L = sonine_brackets(n, radii, masses, 1.0)
        r_T, r_D = sonine_right_hand_sides(n, radii, masses, 1.0)
        kT = np.linalg.solve(L, r_T)[0] / np.linalg.solve(L, r_D)[0]
        kT = kT if closure == "enskog" else float(tc.kT)
        np.testing.assert_allclose(b, n.sum() / n * (tc.A + np.array([1, -1]) * kT), rtol=1e-12)


def test_compiled_B_reference_values_theory_md_3_7():
    # docs/theory.md §3.7: B_1, B_2 = 4.83999, 3.10753 (R = 1, m = 0.5, nu = 0.3); 3.34340, 1.32600
    # (R = 0.7, nu = 0.2); 10.5155, 1.34554 (R = 0.5, nu = 0.4); printed to 6 digits (5e-6 rel)
    for R, m, nu, B in [
        (1.0, 0.5, 0.3, (4.83999, 3.10753)),
        (0.7, 0.343, 0.2, (3.34340, 1.32600)),
        (0.5, 0.125, 0.4, (10.5155, 1.34554)),
    ]:
        n = state_from_nu(nu, R)
        consts = K.bracket_constants(1, m)
        b = K.temperature_coefficients(n[0], n[1], 1.0, R, 1.0, m, consts, K.CLOSURE_ENSKOG)
        np.testing.assert_allclose(b, B, rtol=1e-5)


def test_isothermal_chute_equals_isothermal_profile():
    # dT/dz = 0 and beta = 0 is the isothermal problem of Eq. 11; the same numbers to 1e-8
    radii, masses, z0 = [1.0, 0.7], [1.0, 0.343], 3.0
    n0 = state_from_nu(0.4, 0.7)
    z = np.linspace(0.0, 30.0, 31)
    ref = eq.isothermal_profile(z, z0, n0, radii, masses, 1.3)
    for temperature in (1.3, ConstantTemperature(1.3), LinearTemperature(1.3, 0.0)):
        n = eq.chute_profile(z, z0, n0, radii, masses, temperature, beta_deg=0.0)
        np.testing.assert_allclose(n, ref, rtol=1e-8)
    # the ablation switches are no-ops without a temperature gradient and at beta = 0
    n = eq.chute_profile(z, z0, n0, radii, masses, 1.3, temperature_diffusion=False)
    np.testing.assert_allclose(n, ref, rtol=1e-8)


def _solve_with_fd(radii, masses, temperature, beta, z0, n0, zc, h=1e-3, **kw):
    z = np.concatenate([zc - h, zc + h, zc])
    n = eq.chute_profile(z, z0, n0, radii, masses, temperature, beta_deg=beta, **kw)
    k = zc.size
    return n[:, :k], n[:, k : 2 * k], n[:, 2 * k :]


@pytest.mark.parametrize(
    "R, mbar, temperature",
    [
        (0.7, 0.343, LinearTemperature(0.4, 0.05)),  # T rising upward (EDMD-like)
        (0.7, 0.343, PolynomialTemperature((2.0, -0.05, 0.001))),  # falling, curved
        (1.0, 0.5, LinearTemperature(0.5, 0.04)),
    ],
)
def test_momentum_balance_with_temperature_gradient(R, mbar, temperature):
    # docs/theory.md §3.6 [V]: sum_i n_i (Eq. 27)_i reproduces Eq. 23a, dp/dz = -rho g cos beta,
    # because sum_i A_i = p/(nT) and sum_i a_i0/t_i0 = 0. p from thermo.pressure at the local
    # T(z), differentiated by central differences (h = 1e-3: truncation ~1e-7, ODE noise
    # ~1e-10/h): 1e-6 relative.
    radii, masses, beta, z0 = np.array([1.0, R]), np.array([1.0, mbar]), 25.0, 3.0
    n0 = state_from_nu(0.35, R)
    zc, h = np.array([0.5, 2.0, 3.0, 5.0, 8.0, 12.0]), 1e-3
    lo, hi, mid = _solve_with_fd(radii, masses, temperature, beta, z0, n0, zc, h)
    p_lo = thermo.pressure(lo.T, radii, temperature(zc - h)[0])
    p_hi = thermo.pressure(hi.T, radii, temperature(zc + h)[0])
    dpdz = (p_hi - p_lo) / (2 * h)
    rho = masses @ mid
    np.testing.assert_allclose(dpdz, -rho * math.cos(math.radians(beta)), rtol=1e-6)


@pytest.mark.parametrize("pressure_diffusion", [True, False])
def test_equal_size_number_ratio_equation(pressure_diffusion):
    # docs/theory.md §3.6: equal sizes, d ln(n1/n2)/dz = -[(1 - m) cos beta + (B1 - B2) dT/dz]/T,
    # with B_i from theory.transport at the solved local state (an independent route to B);
    # without pressure diffusion the (1 - m) cos beta term is absent. FD tolerance as above.
    radii, masses, beta, z0 = np.array([1.0, 1.0]), np.array([1.0, 0.5]), 25.0, 2.0
    temperature = PolynomialTemperature((0.6, 0.05, -0.0008))
    n0 = state_from_nu(0.4, 1.0)
    zc, h = np.array([0.5, 2.0, 4.0, 7.0, 11.0]), 1e-3
    lo, hi, mid = _solve_with_fd(
        radii, masses, temperature, beta, z0, n0, zc, h, pressure_diffusion=pressure_diffusion
    )
    dlnr = (np.log(hi[0] / hi[1]) - np.log(lo[0] / lo[1])) / (2 * h)
    T, dT = temperature(zc)
    B = transport_coefficients(mid.T, radii, masses, T).B
    grav = (1.0 - masses[1]) * math.cos(math.radians(beta)) if pressure_diffusion else 0.0
    expected = -(grav + (B[:, 0] - B[:, 1]) * dT) / T
    np.testing.assert_allclose(dlnr, expected, rtol=1e-6)
    # temperature diffusion is not zero for equal sizes here (docs/theory.md §10 item 1): B1 != B2
    assert np.all(B[:, 0] - B[:, 1] > 0.1)


def test_no_temperature_diffusion_equal_sizes_closed_form():
    # B_i = 0 and equal sizes: d ln(n1/n2)/dz = -(1 - m) cos beta / T(z); for T = a + b z
    # ln(n1/n2) = ln(n10/n20) - (1 - m) cos beta ln(T(z)/T(z0)) / b exactly (ODE rtol 1e-10)
    a, b, m, beta, z0 = 0.5, 0.03, 0.5, 25.0, 2.0
    n0 = state_from_nu(0.4, 1.0)
    z = np.linspace(0.0, 20.0, 11)
    n = eq.chute_profile(
        z, z0, n0, [1, 1], [1, m], LinearTemperature(a, b), beta_deg=beta,
        temperature_diffusion=False,
    )  # fmt: skip
    cosb = math.cos(math.radians(beta))
    expected = math.log(n0[0] / n0[1]) - (1 - m) * cosb * np.log((a + b * z) / (a + b * z0)) / b
    np.testing.assert_allclose(np.log(n[0] / n[1]), expected, atol=1e-8)


def test_no_pressure_diffusion_at_constant_temperature_is_uniform():
    # with neither gravity (ablated) nor a temperature gradient, H_i = 0: n_i(z) = n_i0
    n0 = state_from_nu(0.3, 0.7)
    z = np.array([0.0, 5.0, 20.0])
    n = eq.chute_profile(z, 3.0, n0, [1, 0.7], [1, 0.343], 1.0, pressure_diffusion=False)
    np.testing.assert_allclose(n, np.repeat(n0[:, None], 3, axis=1), rtol=1e-12)


@pytest.mark.parametrize("closure", closures.kernel_closures())
def test_reference_transport_hook_gives_the_same_profile(closure):
    # the optional transport= hook (here the NumPy reference itself) reproduces the compiled
    # path, for every closure with a kernel code; species 1 stays >= 2 % of the mixture on
    # this range, where the two B's agree to ~1e-13, so the profiles agree to the solver
    # tolerance (1e-8)
    radii, masses, z0 = [1.0, 0.7], [1.0, 0.343], 3.0
    n0 = state_from_nu(0.35, 0.7)
    temp = LinearTemperature(0.8, 0.03)
    z = np.array([0.5, 2.0, 5.0, 8.0])
    kw = {"beta_deg": 25.0, "closure": closure}
    a = eq.chute_profile(z, z0, n0, radii, masses, temp, **kw)
    b = eq.chute_profile(z, z0, n0, radii, masses, temp, transport=transport_coefficients, **kw)
    np.testing.assert_allclose(a, b, rtol=1e-8)


def test_generic_callable_equals_compiled_polynomial_path():
    # polynomial profiles run a fully compiled right-hand side; any other callable goes through
    # Python. Same equations, so the same profile to the solver tolerance (1e-8).
    radii, masses, z0 = [1.0, 0.6], [1.0, 0.6**3], 2.0
    n0 = state_from_nu(0.38, 0.6)
    quad = PolynomialTemperature((0.7, 0.02, 0.001))
    z = np.array([0.3, 1.0, 4.0, 9.0])
    a = eq.chute_profile(z, z0, n0, radii, masses, quad, beta_deg=25.0)
    b = eq.chute_profile(
        z, z0, n0, radii, masses, lambda x: (0.7 + 0.02 * x + 0.001 * x**2, 0.02 + 0.002 * x),
        beta_deg=25.0,
    )  # fmt: skip
    np.testing.assert_allclose(a, b, rtol=1e-8)


def test_negative_temperature_is_refused():
    # T = 1 - 0.1 z reaches 0 at z = 10, inside the requested range: refused before solving,
    # for polynomial profiles (exact minimum) and generic callables (sampled)
    for temperature in (LinearTemperature(1.0, -0.1), lambda x: (1.0 - 0.1 * x, -0.1)):
        with pytest.raises(ValueError, match=r"T = .* <= 0.*integration range"):
            eq.chute_profile(
                [0.0, 30.0], 3.0, state_from_nu(0.2, 1.0), [1, 1], [1, 0.5], temperature,
                beta_deg=25.0,
            )  # fmt: skip


@settings(max_examples=25, deadline=None)
@given(
    st.floats(0.5, 1.0),  # R
    st.floats(0.05, 1.0),  # density ratio
    st.floats(0.05, 0.45),  # nu at z0
    st.floats(0.3, 2.0),  # T(z0)
    st.floats(-0.02, 0.05),  # dT/dz
    st.floats(0.0, 30.0),  # beta
)
def test_momentum_balance_property(R, rho, nu0, T0, b, beta):
    # hypothesis version of the Eq. 23a identity over random states and linear T profiles
    radii, masses, z0 = np.array([1.0, R]), np.array([1.0, rho * R**3]), 2.0
    temperature = LinearTemperature(T0 - b * z0, b)
    n0 = state_from_nu(nu0, R)
    zc, h = np.array([1.0, 2.5, 6.0]), 1e-3
    try:
        lo, hi, mid = _solve_with_fd(radii, masses, temperature, beta, z0, n0, zc, h)
    except eq.ProfileError:
        return  # reached close packing below z0: a valid refusal, not a balance failure
    dpdz = (
        thermo.pressure(hi.T, radii, temperature(zc + h)[0])
        - thermo.pressure(lo.T, radii, temperature(zc - h)[0])
    ) / (2 * h)
    rho_z = masses @ mid
    np.testing.assert_allclose(dpdz, -rho_z * math.cos(math.radians(beta)), rtol=2e-6)
