"""Tests of theory.fits: temperature profiles, polynomial and effective-temperature fits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from theory import equilibrium as eq
from theory import fits

FOUR_PI_3 = 4.0 * np.pi / 3.0


def state_from_nu(nu: float, R: float, x1: float = 0.5) -> np.ndarray:
    n_tot = nu / (FOUR_PI_3 * (x1 + (1.0 - x1) * R**3))
    return np.array([x1 * n_tot, (1.0 - x1) * n_tot])


# ---------------------------------------------------------------------------------------------
# profiles
# ---------------------------------------------------------------------------------------------
def test_polynomial_profile_value_derivative_and_minimum():
    p = fits.PolynomialTemperature((2.0, -0.4, 0.02))
    z = np.linspace(0.0, 20.0, 9)
    T, dT = p(z)
    np.testing.assert_allclose(T, 2.0 - 0.4 * z + 0.02 * z**2, rtol=1e-14)
    np.testing.assert_allclose(dT, -0.4 + 0.04 * z, rtol=1e-13, atol=1e-15)
    # the minimum of the parabola is at z = 10, T = 0 (analytic)
    tmin, where = p.minimum_on(0.0, 20.0)
    assert where == pytest.approx(10.0, rel=1e-12) and tmin == pytest.approx(0.0, abs=1e-12)
    assert fits.ConstantTemperature(1.5)(3.0)[1] == 0.0
    assert [float(v) for v in fits.LinearTemperature(1.0, 0.25)(4.0)] == [2.0, 0.25]


# ---------------------------------------------------------------------------------------------
# polynomial fit of T(z)
# ---------------------------------------------------------------------------------------------
def test_polynomial_fit_matches_numpy_polyfit():
    # an independent implementation: np.polyfit (highest power first) with the same weights;
    # 'unscaled' covariance for absolute errors, the default chi2/(N - deg - 1) scaling without
    rng = np.random.default_rng(3)
    z = np.linspace(0.5, 20.0, 25)
    se = rng.uniform(0.01, 0.03, z.size)
    T = 0.4 + 0.03 * z - 4e-4 * z**2 + rng.normal(0.0, se)
    fit = fits.fit_temperature_polynomial(z, T, se)
    c_np, cov_np = np.polyfit(z, T, 2, w=1.0 / se, cov="unscaled")
    np.testing.assert_allclose(fit.coefficients, c_np[::-1], rtol=1e-9)
    np.testing.assert_allclose(fit.covariance, cov_np[::-1, ::-1], rtol=1e-8)
    fit_u = fits.fit_temperature_polynomial(z, T)
    c_u, cov_u = np.polyfit(z, T, 2, cov=True)
    np.testing.assert_allclose(fit_u.coefficients, c_u[::-1], rtol=1e-9)
    np.testing.assert_allclose(fit_u.covariance, cov_u[::-1, ::-1], rtol=1e-8)
    assert fit.dof == z.size - 3 and fit.domain == (0.5, 20.0)


def test_polynomial_fit_recovers_known_answer_within_stated_errors():
    # 400 synthetic data sets with Gaussian noise of known sigma: each coefficient must lie
    # within its stated 1-sigma error in 68.3 % of the fits (binomial sd 2.3 %; allow 0.61-0.76)
    rng = np.random.default_rng(11)
    true = np.array([0.6, 0.02, -3e-4])
    z = np.linspace(1.0, 25.0, 30)
    sigma = 0.02
    inside = np.zeros(3)
    for _ in range(400):
        T = np.polynomial.polynomial.polyval(z, true) + rng.normal(0.0, sigma, z.size)
        fit = fits.fit_temperature_polynomial(z, T, np.full(z.size, sigma))
        inside += np.abs(fit.coefficients - true) < fit.standard_errors
    frac = inside / 400
    assert np.all((frac > 0.61) & (frac < 0.76)), frac
    # noise-free data are reproduced exactly (round-off, 1e-10)
    exact = fits.fit_temperature_polynomial(z, np.polynomial.polynomial.polyval(z, true))
    np.testing.assert_allclose(exact.coefficients, true, rtol=1e-10)
    # the band at the data is the propagated error of the fitted T
    Tz, Tse = fit.band(z)
    np.testing.assert_allclose(Tz, fit.profile.value(z), rtol=1e-13)
    assert np.all(Tse > 0) and np.all(Tse < sigma)  # averaging over 30 points shrinks it


def test_polynomial_fit_refuses_nonpositive_temperature():
    z = np.linspace(0.0, 10.0, 21)
    T = 0.05 + (z - 5.0) ** 2 * 0.01 - 0.1  # negative around z = 5
    with pytest.raises(ValueError, match=r"fit_temperature_polynomial.*<= 0.*\[0, 10\]"):
        fits.fit_temperature_polynomial(z, T)
    with pytest.raises(ValueError, match="cannot fit"):
        fits.fit_temperature_polynomial([0.0, 1.0, 2.0], [1.0, 1.0, 1.0], degree=2)


# ---------------------------------------------------------------------------------------------
# effective temperature from a slope
# ---------------------------------------------------------------------------------------------
def test_effective_temperature_from_theory_slope():
    # equal sizes at constant T (Eq. 27 with dT/dz = 0): the solved ln(n1/n2) has slope
    # -(1 - rho) cos beta / T exactly; fitting it and inverting must return T (to 1e-8, the
    # ODE tolerance), and only with cos beta included (docs/theory.md §7 Fig. 10 [U])
    rho, beta, T = 0.5, 24.0, 0.07
    n0 = state_from_nu(0.35, 1.0)
    z = np.linspace(2.0, 6.0, 9)
    n = eq.chute_profile(z, 3.0, n0, [1, 1], [1, rho], fits.ConstantTemperature(T), beta_deg=beta)
    line = fits.fit_ln_ratio_line(z, np.log(n[0] / n[1]))
    t_eff = fits.effective_temperature_from_slope(line.slope, line.slope_se, rho, beta)
    assert t_eff.value == pytest.approx(T, rel=1e-8)
    assert t_eff.include_cos_beta
    without = fits.effective_temperature_from_slope(line.slope, line.slope_se, rho, beta, False)
    assert without.value == pytest.approx(T / math.cos(math.radians(beta)), rel=1e-8)
    # the profile it returns feeds the ODE back to the same slope
    n_back = eq.chute_profile(z, 3.0, n0, [1, 1], [1, rho], t_eff.profile, beta_deg=beta)
    np.testing.assert_allclose(n_back, n, rtol=1e-6)


def test_effective_temperature_error_propagation():
    # first-order propagation sigma_T = T sigma_M / |M| against a Monte Carlo of the slope
    # (relative sigma 1 %: second-order bias ~1e-4; 20000 draws: sd of the sd estimate 0.5 %)
    M, sM, rho, beta = -0.35, 0.0035, 0.5, 24.0
    t = fits.effective_temperature_from_slope(M, sM, rho, beta)
    assert t.standard_error == pytest.approx(t.value * sM / abs(M), rel=1e-14)
    draws = np.random.default_rng(5).normal(M, sM, 20000)
    T_mc = -(1 - rho) * math.cos(math.radians(beta)) / draws
    assert np.std(T_mc) == pytest.approx(t.standard_error, rel=0.03)


def test_effective_temperature_refuses_wrong_sign():
    # light particles enriched at the bottom (positive slope for rho < 1): T would be < 0
    with pytest.raises(ValueError, match=r"effective_temperature_from_slope.*<= 0"):
        fits.effective_temperature_from_slope(0.2, 0.01, 0.5, 24.0)
    with pytest.raises(ValueError, match="nonzero slope"):
        fits.effective_temperature_from_slope(-0.2, 0.01, 1.0, 24.0)


def test_line_fit_matches_polyfit():
    rng = np.random.default_rng(2)
    z = np.linspace(0.0, 10.0, 12)
    se = np.full(z.size, 0.05)
    y = 1.0 - 0.3 * z + rng.normal(0, 0.05, z.size)
    fit = fits.fit_ln_ratio_line(z, y, se)
    c, cov = np.polyfit(z, y, 1, w=1 / se, cov="unscaled")
    assert fit.slope == pytest.approx(c[0], rel=1e-10)
    assert fit.slope_se == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-8)
    assert fit.intercept == pytest.approx(c[1], rel=1e-10)


# ---------------------------------------------------------------------------------------------
# linear effective temperature fitted through the chute theory
# ---------------------------------------------------------------------------------------------
R, MBAR, BETA, Z0 = 0.9, 0.9**3, 24.0, 3.0
RADII, MASSES = [1.0, R], [1.0, MBAR]
N0 = state_from_nu(0.4, R)
A_TRUE, B_TRUE = 0.4, 0.03
ZDATA = np.linspace(3.5, 15.0, 16)


def _theory_ln_ratio(a, b, z=ZDATA):
    n = eq.chute_profile(z, Z0, N0, RADII, MASSES, fits.LinearTemperature(a, b), beta_deg=BETA)
    return np.log(n[0] / n[1])


def test_linear_effective_temperature_noise_free_recovery():
    # data generated by the theory itself with T = 0.4 + 0.03 z: the fit must return (a, b)
    # to the accuracy of the profile solves (rtol 1e-10 -> ~1e-7 on a, b after the Jacobian)
    y = _theory_ln_ratio(A_TRUE, B_TRUE)
    fit = fits.fit_linear_effective_temperature(
        ZDATA, y, np.full(ZDATA.size, 0.02), Z0, N0, RADII, MASSES, BETA
    )
    assert fit.a == pytest.approx(A_TRUE, rel=1e-6)
    assert fit.b == pytest.approx(B_TRUE, rel=1e-6)
    assert fit.chi2 < 1e-8
    np.testing.assert_allclose(fit.ln_ratio, y, atol=1e-7)
    assert fit.domain == (Z0, 15.0)


def test_linear_effective_temperature_recovers_known_answer_within_errors():
    # 10 noisy data sets (sigma = 0.02, seeded): each fit is within 3 stated sigma of the truth,
    # and the normalised errors have an RMS near 1 (20 values: a chi2_20/20 lies in
    # [0.4, 1.9] with 99.8 % probability, so RMS in [0.63, 1.38]), which tests the covariance
    rng = np.random.default_rng(17)
    y_true = _theory_ln_ratio(A_TRUE, B_TRUE)
    se = np.full(ZDATA.size, 0.02)
    pulls = []
    for _ in range(10):
        y = y_true + rng.normal(0.0, 0.02, ZDATA.size)
        fit = fits.fit_linear_effective_temperature(ZDATA, y, se, Z0, N0, RADII, MASSES, BETA)
        pulls += [(fit.a - A_TRUE) / fit.a_se, (fit.b - B_TRUE) / fit.b_se]
        assert fit.covariance[0, 1] == fit.covariance[1, 0]
        assert fit.b > 0  # the paper's Fig. 20 fit: T rising with height
    pulls = np.array(pulls)
    assert np.all(np.abs(pulls) < 3.0), pulls
    rms = math.sqrt(np.mean(pulls**2))
    assert 0.63 < rms < 1.38, rms


def test_linear_effective_temperature_refuses_nonphysical_fit():
    # equal sizes without temperature diffusion: d ln(n1/n2)/dz = -(1 - m) cos beta / T(z).
    # Data flat up to z = 9.3 and then dropping by 8 before z = 10 can only be approached by
    # T -> 0 at the top end: the optimum sits on the T > 0 bound and the fit must refuse it.
    z = np.linspace(3.5, 10.0, 10)
    y = np.where(z < 9.5, 0.0, -8.0)
    with pytest.raises(ValueError, match=r"fit_linear_effective_temperature.*T <= .*domain"):
        fits.fit_linear_effective_temperature(
            z, y, np.full(z.size, 0.02), 3.0, state_from_nu(0.3, 1.0), [1, 1], [1, 0.5], BETA,
            temperature_diffusion=False, initial=(1.0, 0.0), t_floor=0.01,
        )  # fmt: skip
