"""Block averaging and Flyvbjerg–Petersen blocking against exact AR(1) results."""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from granseg.stats import (
    block_average,
    block_index,
    block_means,
    block_se,
    blocking_analysis,
    integrated_autocorrelation_time,
    statistical_inefficiency,
)

PHI = 0.9


def _ar1(rng, shape, phi=PHI):
    """x_t = phi x_{t-1} + eps_t, unit innovations, started in the stationary distribution."""
    eps = rng.normal(size=shape)
    eps[..., 0] /= np.sqrt(1 - phi**2)
    return lfilter([1.0], [1.0, -phi], eps, axis=-1)


def _block_mean_cov(L, nb, phi=PHI):
    """Exact covariance matrix of the means of nb contiguous AR(1) blocks of length L.

    Cov(x_s, x_t) = phi^|s-t| / (1 - phi^2); the block sum over pairs at block distance d is
    sum_k (L - |k|) phi^|dL + k| for k = -(L-1) .. L-1.
    """
    k = np.arange(-(L - 1), L)
    w = L - np.abs(k)
    c = np.array([np.sum(w * phi ** np.abs(d * L + k)) for d in range(nb)]) / L**2
    c /= 1 - phi**2
    return c[np.abs(np.subtract.outer(np.arange(nb), np.arange(nb)))]


def test_block_index_and_means_partition_the_series():
    idx = block_index(103, 10)
    sizes = np.bincount(idx)
    assert sizes.sum() == 103 and sizes.max() - sizes.min() == 1
    assert np.all(np.diff(idx) >= 0)  # contiguous blocks
    x = np.arange(103.0)
    bm = block_means(x, 10)
    np.testing.assert_allclose((bm * sizes).sum(), x.sum(), rtol=1e-14)


def test_block_se_ignores_nan_blocks_and_needs_two():
    v = np.array([[1.0, 3.0], [np.nan, 2.0], [np.nan, np.nan]]).T  # (blocks=2, 3)
    se = block_se(v)
    assert np.isclose(se[0], 1.0)  # std([1,3], ddof=1)/sqrt(2) = 1
    assert np.isnan(se[1]) and np.isnan(se[2])


def test_block_se_on_ar1_matches_exact_expectation_and_asymptotic_se():
    # E[SE^2] of the block estimator is known exactly from the block-mean covariance C:
    # E[s^2] = (tr C - 1'C1/nb)/(nb - 1), and E[SE^2] = E[s^2]/nb.
    rng = np.random.default_rng(1)
    reps, n, nb = 200, 20000, 20
    x = _ar1(rng, (reps, n))
    se = np.array([block_average(xi, nb)[1] for xi in x])
    C = _block_mean_cov(n // nb, nb)
    expected = (np.trace(C) - C.sum() / nb) / (nb - 1) / nb
    mean_se2, err = np.mean(se**2), np.std(se**2, ddof=1) / np.sqrt(reps)
    assert abs(mean_se2 - expected) < 3 * err  # 3 standard errors of the replicate mean
    # and the exact expectation is within 2 % of the asymptotic Var(mean) = g s^2 / N with
    # g = (1+phi)/(1-phi) = 19 and s^2 = 1/(1-phi^2): the bias is O(tau/L) = O(10/1000)
    asymptotic = (1 + PHI) / (1 - PHI) / (1 - PHI**2) / n
    assert abs(expected / asymptotic - 1) < 0.02
    assert abs(mean_se2 / asymptotic - 1) < 0.02 + 3 * err / asymptotic


def test_flyvbjerg_petersen_statistical_inefficiency_of_ar1():
    rng = np.random.default_rng(2)
    x = _ar1(rng, 2**17)
    res = blocking_analysis(x)
    assert res.converged
    L = 2**res.level
    # exact g of blocks of length L for AR(1): g_L = g - 2 phi (1 - phi^L) / (L (1 - phi)^2)
    g_L = (1 + PHI) / (1 - PHI) - 2 * PHI * (1 - PHI**L) / (L * (1 - PHI) ** 2)
    m = res.levels["n_blocks"].iloc[res.level]
    rel = np.sqrt(2.0 / (m - 1))  # relative sd of a variance from m blocks
    assert abs(res.statistical_inefficiency / g_L - 1) < 3 * rel
    # and close to the asymptotic g = 19: finite-block bias 1 - g_L/g < 8 % plus 3 sd of ~6 %
    assert abs(res.statistical_inefficiency / 19.0 - 1) < 0.25
    # the variance estimates grow with the level until the plateau (correlated data)
    vm = res.levels["var_mean"].to_numpy()
    assert np.all(np.diff(vm[: res.level + 1]) > 0)


def test_statistical_inefficiency_of_white_noise_is_one():
    rng = np.random.default_rng(3)
    g = statistical_inefficiency(rng.normal(size=2**15))
    assert abs(g - 1) < 0.1  # 3 sd of a variance from ~2^12 blocks at the chosen level


def test_integrated_autocorrelation_time_of_ar1_with_sokal_window():
    # tau_int = 1 + 2 sum rho_k = (1 + phi)/(1 - phi): 9 for phi = 0.8, 19 for phi = 0.9, 1 for
    # white noise. With N = 2e5 the estimate's relative sd is sqrt(2 (2W + 1)/N) = 3 % at
    # W ~ 5 tau = 45 (6 % at phi = 0.9): within 10 %. The window satisfies W >= 5 tau_int(W).
    rng = np.random.default_rng(3)
    for phi in (0.0, 0.8, 0.9):
        x = _ar1(rng, 200_000, phi=phi)
        tau, window = integrated_autocorrelation_time(x)
        exact = (1 + phi) / (1 - phi)
        assert abs(tau / exact - 1) < 0.10, (phi, tau)
        assert window >= 5 * tau and window < 5 * exact + 10
        # the same quantity as blocking's statistical inefficiency g
        assert abs(tau / statistical_inefficiency(x) - 1) < 0.15
