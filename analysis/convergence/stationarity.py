r"""Steady-state detection and the convergence gate of simulation time series.

A run is used for profiles only over a window that the gate (:func:`assess_convergence`) has
checked: it watches the per-frame kinetic energy, mean u_x, centre-of-mass height above the base,
the species mean-height gap z̄1 − z̄2 and the ln(n1/n2) slope (:func:`frame_observables`), measures
the relaxation time of the gap from the mixed start (:func:`granseg.stats.fit_relaxation`) and the
correlation time of every series (:func:`correlation_time`), and records why a run is not converged.
Its building blocks:

1. **Truncation point: MSER** (marginal standard error rule, White 1997; MSER-5 with batch means of
   5 frames, White, Cobb & Spratt 2000). For a candidate truncation :math:`d` the rule minimises

   .. math::

       \mathrm{MSER}(d) = \frac{1}{(n-d)^2}\sum_{t=d}^{n-1}\bigl(x_t - \bar x_{d}\bigr)^2 , \qquad
       \bar x_d = \frac{1}{n-d}\sum_{t=d}^{n-1} x_t ,

   i.e. the squared standard error of the mean of the retained data as if it were uncorrelated:
   dropping a biased transient lowers it, dropping stationary data raises it. The search is
   restricted to the first half of the series (beyond that MSER is unstable, and a run whose
   transient fills more than half of it is too short).
2. **Stationarity: drift test.** Fit :math:`x_t = a + b\,t` by least squares to the retained data
   and compare the slope with its standard error, corrected for correlation with the statistical
   inefficiency :math:`g` of the residuals (:func:`granseg.stats.blocking_analysis`):

   .. math::

       \mathrm{SE}(b) = \left[\frac{g\,\hat\sigma_r^2}{\sum_t (t-\bar t)^2}\right]^{1/2}, \qquad z =
       |b|/\mathrm{SE}(b) ;

   the series is stationary when :math:`z < z_{max}` (default 4: a false refusal rate of about 1e-4
   for a Gaussian statistic, so a refusal means a real drift such as the growing mean velocity of a
   runaway chute flow, docs/theory.md §11), or when the total drift over the window is below a
   relative tolerance that the caller may allow. The drift test looks for trends over the whole
   window; a transient that decays early in a long series is MSER's job, and the drift test alone
   may not see it.

References
----------
K. P. White, Simulation 69, 323 (1997); K. P. White, M. J. Cobb and S. C. Spratt, Proc. 2000 Winter
Simulation Conference, 755 (2000), doi:10.1109/WSC.2000.899870.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from granseg.stats import blocking_analysis

__all__ = [
    "detect_steady_state",
    "DriftTest",
    "drift_test",
    "is_stationary",
    "mser_truncation",
    "correlation_time",
    "block_se_curve",
]


def _mser(x: np.ndarray, max_fraction: float) -> int:
    n = x.size
    tail = np.cumsum(x[::-1])[::-1]  # sum_{t>=d} x_t
    tail2 = np.cumsum((x * x)[::-1])[::-1]  # sum_{t>=d} x_t^2
    m = n - np.arange(n)
    ss = np.maximum(tail2 - tail * tail / m, 0.0)
    crit = ss / m**2
    dmax = max(1, int(np.floor(max_fraction * n)))
    return int(np.argmin(crit[: dmax + 1]))


def detect_steady_state(series: np.ndarray, batch_size: int = 5, max_fraction: float = 0.5) -> int:
    """Index where a time series becomes stationary, by MSER-``batch_size`` (see module doc).

    Parameters
    ----------
    series : array_like
        Time series, shape (n,) (e.g. kinetic energy per frame).
    batch_size : int
        Non-overlapping batch means of this many samples are analysed (5 is MSER-5; 1 is MSER).
    max_fraction : float
        Largest truncation considered, as a fraction of the series.

    Returns
    -------
    int
        First index of the stationary part (a multiple of ``batch_size``), 0 when there is no
        transient. Check the rest with :func:`is_stationary`: a series that never settles has a
        truncation point too.

    Examples
    --------
    >>> x = np.r_[np.full(50, 10.0), np.tile([0.0, 1.0], 200)]
    >>> detect_steady_state(x)
    50
    """
    x = np.asarray(series, dtype=float).ravel()
    if not np.isfinite(x).all():
        raise ValueError("series contains non-finite values")
    if batch_size < 1:
        raise ValueError("batch_size must be >= 1")
    nb = x.size // batch_size
    if nb < 4:
        raise ValueError(f"series too short for MSER-{batch_size}: {x.size} samples")
    batches = x[: nb * batch_size].reshape(nb, batch_size).mean(axis=1)
    return _mser(batches, max_fraction) * batch_size


@dataclass
class DriftTest:
    """Linear-drift statistic of a time series (see :func:`drift_test`).

    Attributes
    ----------
    slope : float
        Least-squares slope b per sample.
    slope_se : float
        Its standard error, corrected by the statistical inefficiency of the residuals.
    z : float
        |slope| / slope_se (inf for a noiseless drift, 0 for a constant series).
    statistical_inefficiency : float
        g of the residuals.
    drift : float
        slope × (n - 1): the fitted change over the window.
    mean : float
        Mean of the series.
    n : int
        Number of samples.
    """

    slope: float
    slope_se: float
    z: float
    statistical_inefficiency: float
    drift: float
    mean: float
    n: int


def drift_test(series: np.ndarray) -> DriftTest:
    """Least-squares drift of a time series with a correlation-corrected standard error.

    .. math::

        b = \\frac{\\sum_t (t-\\bar t)(x_t-\\bar x)}{\\sum_t (t-\\bar t)^2},\\qquad \\mathrm{SE}(b)
        = \\left[\\frac{g\\,\\hat\\sigma_r^2}{\\sum_t (t-\\bar t)^2}\\right]^{1/2},

    with :math:`\\hat\\sigma_r^2` the residual variance (ddof = 2) and :math:`g` the statistical
    inefficiency of the residuals (Flyvbjerg–Petersen blocking; the largest estimate from Jonsson's
    level on among levels with at least 16 blocks, a conservative plateau value). For a slowly
    varying weight :math:`t-\\bar t` this is the asymptotic variance of the least-squares slope
    under correlated noise.

    Parameters
    ----------
    series : array_like
        Time series, shape (n,), n >= 8.

    Returns
    -------
    DriftTest
        Slope, its standard error, the z statistic and the fitted total drift.
    """
    x = np.asarray(series, dtype=float).ravel()
    n = x.size
    if n < 8:
        raise ValueError("drift test needs at least 8 samples")
    t = np.arange(n, dtype=float)
    tc = t - t.mean()
    stt = tc @ tc
    b = tc @ (x - x.mean()) / stt
    r = x - x.mean() - b * tc
    s2 = r @ r / (n - 2)
    scale = max(np.abs(x).max(), 1e-300)
    if s2 <= (1e-13 * scale) ** 2:  # noiseless: any resolvable slope is a drift
        g = 1.0
        se = 0.0
        z = 0.0 if abs(b) * n <= 1e-12 * scale else np.inf
    else:
        # conservative g: the largest blocking estimate from Jonsson's level on, among levels with
        # at least 16 blocks (his level alone underestimates g by O(tau/L), which would inflate z
        # for strongly correlated series)
        res = blocking_analysis(r)
        lv = res.levels
        ok = (lv["level"] >= res.level) & (lv["n_blocks"] >= 16)
        var_mean = lv["var_mean"][ok].max() if ok.any() else res.se**2
        g = max(n * var_mean / r.var(ddof=1), 1.0)
        se = float(np.sqrt(g * s2 / stt))
        z = abs(b) / se
    return DriftTest(
        slope=float(b),
        slope_se=se,
        z=float(z),
        statistical_inefficiency=float(g),
        drift=float(b * (n - 1)),
        mean=float(x.mean()),
        n=n,
    )


def is_stationary(series: np.ndarray, z_max: float = 4.0, rel_tol: float = 0.0) -> bool:
    """Whether a (truncated) time series shows no significant linear drift.

    Stationary when the drift statistic of :func:`drift_test` is below ``z_max``, or when the fitted
    drift over the window is smaller than ``rel_tol`` times the mean's magnitude (a physically
    negligible drift that a long run resolves statistically).

    Parameters
    ----------
    series : array_like
        Time series after the transient (see :func:`detect_steady_state`).
    z_max : float
        Largest accepted |slope|/SE(slope) [-].
    rel_tol : float
        Accepted relative drift |b|(n-1)/|mean| [-]; 0 (default) for the pure statistical test.

    Returns
    -------
    bool

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> is_stationary(rng.normal(size=1000)), is_stationary(np.arange(1000.0))
    (True, False)
    """
    d = drift_test(series)
    return bool(d.z < z_max or abs(d.drift) < rel_tol * abs(d.mean))


def mser_truncation(
    series: np.ndarray, batch_size: int = 5, max_fraction: float = 0.5
) -> tuple[int, bool]:
    """MSER-``batch_size`` truncation index and whether it sits at its cap.

    A minimum of the MSER statistic at the largest truncation allowed (``max_fraction`` of the
    series) means the statistic was still falling: the series has not reached a steady state within
    the window searched (White 1997).

    Parameters
    ----------
    series : array_like
        Time series.
    batch_size : int
        Batch length of MSER-``batch_size``.
    max_fraction : float
        Largest truncation considered, as a fraction of the series.

    Returns
    -------
    index : int
        First index of the retained part.
    at_cap : bool
        True when MSER chose the largest truncation considered.
    """
    x = np.asarray(series, dtype=float).ravel()
    nb = x.size // batch_size
    if nb < 4:
        raise ValueError(f"series too short for MSER-{batch_size}: {x.size} samples")
    batches = x[: nb * batch_size].reshape(nb, batch_size).mean(axis=1)
    d = _mser(batches, max_fraction)
    dmax = max(1, int(np.floor(max_fraction * nb)))
    return d * batch_size, bool(d >= dmax)


def correlation_time(series: np.ndarray, dt: float = 1.0) -> tuple[float, bool]:
    r"""Integrated autocorrelation time from the statistical inefficiency.

    .. math::

        \tau_{corr} = \frac{g - 1}{2}\,\Delta t, \qquad g = N\,\mathrm{Var}(\bar x)/s^2 \approx 1 +
        2\sum_{k\ge 1}\rho_k ,

    with :math:`g` from Flyvbjerg–Petersen blocking (:func:`granseg.stats.blocking_analysis`) and
    :math:`\Delta t` the sampling interval (Allen & Tildesley 2017, §8.4).

    Parameters
    ----------
    series : array_like
        Time series sampled every ``dt``.
    dt : float
        Sampling interval.

    Returns
    -------
    tau : float
        τ_corr in the unit of ``dt`` (0 for uncorrelated samples).
    resolved : bool
        False when blocking found no plateau (the series is too short for its correlation time; τ is
        then a lower bound).
    """
    res = blocking_analysis(np.asarray(series, dtype=float))
    g = max(res.statistical_inefficiency, 1.0)
    return 0.5 * (g - 1.0) * dt, res.converged


def block_se_curve(series: np.ndarray, dt: float = 1.0, min_blocks: int = 4) -> pd.DataFrame:
    """Standard error of the mean against block length (the block-averaging plateau).

    For block lengths of 1, 2, 4, ... samples (at least ``min_blocks`` blocks), the standard error
    of the mean from the means of contiguous blocks, SE(b) = std(block means, ddof=1)/sqrt(n_b). It
    rises with b and levels off once blocks are longer than the correlation time; the plateau is the
    honest error.

    Parameters
    ----------
    series : array_like
        Time series sampled every ``dt``.
    dt : float
        Sampling interval.
    min_blocks : int
        Fewest blocks for a point.

    Returns
    -------
    pandas.DataFrame
        ``block_frames``, ``block_length`` (b·dt), ``n_blocks``, ``se``.
    """
    x = np.asarray(series, dtype=float).ravel()
    rows = []
    b = 1
    while x.size // b >= min_blocks:
        nb = x.size // b
        means = x[: nb * b].reshape(nb, b).mean(axis=1)
        rows.append((b, b * dt, nb, float(means.std(ddof=1) / np.sqrt(nb))))
        b *= 2
    return pd.DataFrame(rows, columns=["block_frames", "block_length", "n_blocks", "se"])
