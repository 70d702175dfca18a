r"""Standard errors of correlated time series: block averaging and Flyvbjerg–Petersen blocking.

Successive frames of a simulation are correlated, so the naive standard error
:math:`\sigma/\sqrt{N}` underestimates the uncertainty of a time average. Two estimators live here:

- :func:`block_average`: split the series into ``n_blocks`` contiguous blocks and take the standard
  error of the block means (the estimator used for the profiles, style.md §15),

  .. math::

      \bar x = \frac{1}{N}\sum_t x_t, \qquad
      \mathrm{SE} = \frac{1}{\sqrt{n_b}}
      \left[\frac{1}{n_b-1}\sum_{b=1}^{n_b}(\bar x_b - \langle \bar x_b\rangle)^2\right]^{1/2};

  it is unbiased once each block is much longer than the correlation time;
- :func:`blocking_analysis`: the Flyvbjerg–Petersen renormalisation (pairwise block averages,
  level by level) with the automatic choice of level of Jonsson (2018), which also gives the
  statistical inefficiency
  :math:`g = N\,\mathrm{Var}(\bar x)/\mathrm{Var}(x) \approx 1 + 2\tau_{int}`.

A third helper, :func:`delta_method`, propagates an input covariance through a vector function
to first order (finite-difference Jacobian, :math:`J\Sigma J^\mathsf{T}`); the theory curves,
computed from measured inputs, get their standard errors from it.

References
----------
H. Flyvbjerg and H. G. Petersen, J. Chem. Phys. 91, 461 (1989), doi:10.1063/1.457480.
M. Jonsson, Phys. Rev. E 98, 043304 (2018), doi:10.1103/PhysRevE.98.043304.
M. P. Allen and D. J. Tildesley, Computer Simulation of Liquids, 2nd ed. (2017), §8.4.
A. D. Sokal, in Functional Integration (Cargèse 1996), NATO ASI Series B 361, 131 (1997),
doi:10.1007/978-1-4899-0319-8_6 (the automatic window of :func:`integrated_autocorrelation_time`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

__all__ = [
    "BlockingResult",
    "RelaxationFit",
    "block_average",
    "block_index",
    "block_means",
    "block_se",
    "blocking_analysis",
    "delta_method",
    "fit_relaxation",
    "integrated_autocorrelation_time",
    "statistical_inefficiency",
]


def block_index(n: int, n_blocks: int) -> np.ndarray:
    """Block number of each of ``n`` consecutive samples for ``n_blocks`` contiguous blocks.

    Block sizes differ by at most one (the first ``n % n_blocks`` blocks are one longer, as in
    :func:`numpy.array_split`).

    Parameters
    ----------
    n : int
        Number of samples.
    n_blocks : int
        Number of blocks, 1 <= n_blocks <= n.

    Returns
    -------
    numpy.ndarray
        Block numbers, shape (n,), int, non-decreasing from 0 to n_blocks - 1.

    Examples
    --------
    >>> block_index(7, 3).tolist()
    [0, 0, 0, 1, 1, 2, 2]
    """
    if not 1 <= n_blocks <= n:
        raise ValueError(f"need 1 <= n_blocks <= n, got n_blocks={n_blocks}, n={n}")
    sizes = n // n_blocks + (np.arange(n_blocks) < n % n_blocks)
    return np.repeat(np.arange(n_blocks), sizes)


def block_means(x: np.ndarray, n_blocks: int, axis: int = 0) -> np.ndarray:
    """Means of ``n_blocks`` contiguous blocks of ``x`` along ``axis``.

    Parameters
    ----------
    x : array_like
        Samples; ``axis`` is time.
    n_blocks : int
        Number of blocks.
    axis : int
        Time axis.

    Returns
    -------
    numpy.ndarray
        Block means, with ``axis`` of length ``n_blocks``.
    """
    x = np.moveaxis(np.asarray(x, dtype=float), axis, 0)
    idx = block_index(x.shape[0], n_blocks)
    sums = np.zeros((n_blocks,) + x.shape[1:])
    np.add.at(sums, idx, x)
    counts = np.bincount(idx, minlength=n_blocks).reshape((n_blocks,) + (1,) * (x.ndim - 1))
    return np.moveaxis(sums / counts, 0, axis)


def block_se(block_values: np.ndarray, axis: int = 0) -> np.ndarray:
    """Standard error of the mean from per-block estimates, ignoring non-finite blocks.

    .. math::

        \\mathrm{SE} = \\mathrm{std}(\\{x_b\\}, \\mathrm{ddof}=1)/\\sqrt{n_b},

    with :math:`n_b` the number of finite block values (NaN where fewer than two).

    Parameters
    ----------
    block_values : array_like
        One estimate per block along ``axis`` (e.g. a ratio estimator evaluated on each block's
        sums; NaN for blocks where it is undefined, e.g. an empty bin).
    axis : int
        Block axis.

    Returns
    -------
    numpy.ndarray
        Standard errors (``axis`` removed).
    """
    v = np.asarray(block_values, dtype=float)
    ok = np.isfinite(v)
    nb = ok.sum(axis=axis)
    safe = np.where(ok, v, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = safe.sum(axis=axis, keepdims=True) / np.expand_dims(nb, axis)
        dev2 = np.where(ok, (safe - mean) ** 2, 0.0).sum(axis=axis)
        var = dev2 / (nb - 1)
        se = np.sqrt(np.maximum(var, 0.0) / nb)
    return np.where(nb >= 2, se, np.nan)


def block_average(x: np.ndarray, n_blocks: int, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Time average of ``x`` and its block-averaging standard error.

    Parameters
    ----------
    x : array_like
        Samples; ``axis`` is time.
    n_blocks : int
        Number of contiguous blocks (10-50 is usual; each block must be much longer than the
        correlation time for the error to be unbiased).
    axis : int
        Time axis.

    Returns
    -------
    mean : numpy.ndarray
        Mean over all samples.
    se : numpy.ndarray
        Standard error, std(block means, ddof=1)/sqrt(n_blocks) (see the module docstring).

    Examples
    --------
    >>> m, se = block_average(np.arange(8.0), 4)
    >>> float(m), round(float(se), 6)
    (3.5, 1.290994)
    """
    x = np.asarray(x, dtype=float)
    return x.mean(axis=axis), block_se(block_means(x, n_blocks, axis), axis=axis)


@dataclass
class BlockingResult:
    """Result of :func:`blocking_analysis`.

    Attributes
    ----------
    mean : float
        Sample mean.
    se : float
        Standard error of the mean at the chosen level.
    statistical_inefficiency : float
        :math:`g = N\\,\\mathrm{Var}(\\bar x)/s^2` with :math:`s^2` the sample variance (ddof=1);
        1 for independent samples, about :math:`1 + 2\\tau_{int}` otherwise.
    level : int
        Chosen blocking level (block size ``2**level``).
    converged : bool
        False when no level passed Jonsson's test (the series is too short for its correlation
        time); ``se`` is then the largest estimate among the levels with at least 8 blocks,
        probably still an underestimate.
    levels : pandas.DataFrame
        Per level: ``level``, ``block_size``, ``n_blocks``, ``var_mean`` (the Flyvbjerg–Petersen
        estimate of Var(mean)), ``var_mean_err`` and Jonsson's statistic ``M``.
    """

    mean: float
    se: float
    statistical_inefficiency: float
    level: int
    converged: bool
    levels: pd.DataFrame


def blocking_analysis(x: np.ndarray, quantile: float = 0.99) -> BlockingResult:
    """Flyvbjerg–Petersen blocking with Jonsson's automatic choice of level.

    At level :math:`j` the series (length :math:`n_j`) is replaced by averages of neighbouring
    pairs. The estimate of the variance of the mean at level :math:`j` is
    :math:`c_0^{(j)}/(n_j-1)` (:math:`c_0` the variance with ddof=0); it grows with :math:`j` and
    plateaus once blocks are longer than the correlation time. The level is the first :math:`j`
    for which

    .. math::

        M_j = \\sum_{k\\ge j} n_k \\left(\\hat\\gamma_1^{(k)} / \\hat\\gamma_0^{(k)}\\right)^2
        < \\chi^2_{q}(\\text{df} = j + 1),

    with :math:`\\hat\\gamma_1` the lag-1 autocovariance about the global mean; under the
    hypothesis of uncorrelated blocks each term is :math:`\\chi^2_1`-distributed. The degrees of
    freedom ``j + 1`` are those of Jonsson's published code: stricter than the number of terms of
    :math:`M_j` at the first levels, where a single correlated level is otherwise lost among many
    uncorrelated ones (with the number of terms, an AR(1) series with g = 19 gives g = 16-18,
    with ``j + 1`` it gives 18-19). An odd element at the end of a level is dropped (Flyvbjerg &
    Petersen 1989).

    Parameters
    ----------
    x : array_like
        Time series, shape (N,), N >= 4.
    quantile : float
        Quantile of the chi-square test (Jonsson uses 0.99).

    Returns
    -------
    BlockingResult
        Mean, standard error, statistical inefficiency, chosen level and the level table.

    References
    ----------
    Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989); Jonsson, Phys. Rev. E 98, 043304 (2018).
    """
    x = np.asarray(x, dtype=float).ravel()
    n = x.size
    if n < 4:
        raise ValueError("blocking analysis needs at least 4 samples")
    mu = x.mean()
    y = x - mu
    rows = []
    size = 1
    while y.size >= 2:
        m = y.size
        c0 = np.mean((y - y.mean()) ** 2)
        # Jonsson's test statistic: variance and lag-1 covariance both about the global mean
        # (a level's own mean differs from it once odd elements have been dropped)
        s0 = np.mean(y * y)
        g1 = np.sum(y[:-1] * y[1:]) / m
        rows.append(
            (
                len(rows),
                size,
                m,
                c0 / (m - 1),
                c0 / (m - 1) * np.sqrt(2.0 / (m - 1)),
                m * (g1 / s0) ** 2 if s0 > 0 else 0.0,
            )
        )
        if m % 2:
            y = y[:-1]
        y = 0.5 * (y[0::2] + y[1::2])
        size *= 2
    levels = pd.DataFrame(
        rows, columns=["level", "block_size", "n_blocks", "var_mean", "var_mean_err", "term"]
    )
    terms = levels["term"].to_numpy()
    M = np.cumsum(terms[::-1])[::-1]
    df = np.arange(1, len(terms) + 1)
    levels["M"] = M
    levels = levels.drop(columns="term")
    from scipy.stats import chi2  # imported here: scipy.stats costs ~1 s at start-up

    passed = np.nonzero(M < chi2.ppf(quantile, df))[0]
    converged = passed.size > 0
    if converged:
        j = int(passed[0])
    else:  # conservative: the largest estimate among levels with at least 8 blocks
        cand = levels.index[levels["n_blocks"] >= 8]
        j = int(levels["var_mean"].loc[cand].idxmax()) if len(cand) else len(levels) - 1
    var_mean = float(levels["var_mean"].iloc[j])
    s2 = x.var(ddof=1)
    g = n * var_mean / s2 if s2 > 0 else 1.0
    return BlockingResult(
        mean=float(mu),
        se=float(np.sqrt(var_mean)),
        statistical_inefficiency=float(g),
        level=j,
        converged=converged,
        levels=levels,
    )


def statistical_inefficiency(x: np.ndarray) -> float:
    """Statistical inefficiency of a time series from :func:`blocking_analysis`.

    .. math::

        g = N\\,\\mathrm{Var}(\\bar x)/s^2 \\approx 1 + 2\\sum_{k\\ge1}\\rho_k ,

    e.g. :math:`g = (1+\\varphi)/(1-\\varphi)` for an AR(1) process with coefficient
    :math:`\\varphi`. The effective number of independent samples is :math:`N/g`.

    Parameters
    ----------
    x : array_like
        Time series, shape (N,).

    Returns
    -------
    float
        g [-].
    """
    return blocking_analysis(x).statistical_inefficiency


def integrated_autocorrelation_time(x: np.ndarray, c: float = 5.0) -> tuple[float, int]:
    r"""Integrated autocorrelation time of a series with Sokal's automatic window.

    .. math::

        \tau_{int}(W) = 1 + 2\sum_{k=1}^{W}\hat\rho_k, \qquad
        W = \min\{W : W \ge c\,\tau_{int}(W)\},

    with :math:`\hat\rho_k` the sample autocorrelation (FFT, about the sample mean, biased
    normalisation). In this convention (that of emcee) :math:`\tau_{int}` is the statistical
    inefficiency: :math:`(1+\varphi)/(1-\varphi)` for an AR(1) process with coefficient
    :math:`\varphi`, and :math:`N/\tau_{int}` the number of effectively independent samples. It
    is twice Sokal's :math:`\tau_{int}` and :math:`1 + 2\tau_{corr}/\Delta t` of
    :func:`analysis.convergence.stationarity.correlation_time`, which gets g by blocking instead.

    Parameters
    ----------
    x : array_like
        Time series, shape (N,), N >= 2.
    c : float
        Window constant (Sokal recommends 4-10; 5 here).

    Returns
    -------
    tau_int : float
        τ_int in samples (below 1 for an anticorrelated series; NaN for a
        constant series).
    window : int
        The chosen W; ``N - 1`` when no W satisfies the rule (the series is shorter than about
        c τ_int, and τ_int is then an underestimate).

    Examples
    --------
    >>> tau, w = integrated_autocorrelation_time(np.tile([1.0, -1.0], 50))
    >>> tau < 1.0
    True
    """
    x = np.asarray(x, dtype=float).ravel()
    n = x.size
    if n < 2:
        raise ValueError("integrated_autocorrelation_time needs at least 2 samples")
    y = x - x.mean()
    nfft = 1 << int(2 * n - 1).bit_length()
    f = np.fft.rfft(y, nfft)
    acov = np.fft.irfft(f * np.conjugate(f), nfft)[:n]
    if acov[0] <= 0:
        return float("nan"), 0
    rho = acov / acov[0]
    taus = 2.0 * np.cumsum(rho) - 1.0  # taus[W] = 1 + 2 sum_{k=1}^{W} rho_k
    ok = np.arange(n) >= c * taus
    window = int(np.argmax(ok)) if ok.any() else n - 1
    return float(taus[window]), window


def delta_method(
    f: Callable[[np.ndarray], np.ndarray],
    x: np.ndarray,
    cov: np.ndarray,
    rel_step: float = 1e-4,
    full: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""First-order (delta-method) propagation of an input covariance through a vector function.

    The Jacobian is taken by central finite differences,

    .. math::

        J_{:,j} = \frac{f(x + h_j e_j) - f(x - h_j e_j)}{2 h_j}, \qquad
        h_j = \epsilon\,\max(|x_j|, \sigma_j), \qquad \sigma_j = \sqrt{\Sigma_{jj}},

    and the output covariance is :math:`J\,\Sigma\,J^\mathsf{T}`. The step is relative to the
    input (or to its standard error for an input near zero, e.g. a small polynomial
    coefficient); an input with :math:`x_j = \sigma_j = 0` is held fixed (its column of J is 0).
    The truncation error of a central difference is :math:`O(h^2)` (third derivative of f), the
    round-off error :math:`O(\delta/h)` for a function computed to relative accuracy
    :math:`\delta`: with the default :math:`\epsilon = 10^{-4}` and an ODE solved to
    :math:`10^{-10}`, both are about :math:`10^{-6}` relative. The result is exact for a linear
    ``f`` and first order otherwise: it needs the inputs' errors small on the scale over which
    ``f`` bends.

    An output that is not finite at ``x`` or at a shifted input gets a NaN row of J, hence NaN in
    its row and column of the covariance.

    Parameters
    ----------
    f : callable
        ``f(x) -> array`` of shape (m,), the same length for every input.
    x : array_like, shape (p,)
        Inputs (the central values).
    cov : array_like, shape (p, p)
        Covariance Σ of the inputs (symmetric, positive semi-definite).
    rel_step : float
        :math:`\epsilon` above.
    full : bool
        Return the full output covariance (m, m); else only its diagonal, the variances (m,),
        without forming the m × m matrix.

    Returns
    -------
    y : numpy.ndarray, shape (m,)
        ``f(x)``.
    jac : numpy.ndarray, shape (m, p)
        The Jacobian J.
    cov_y : numpy.ndarray, shape (m, m), or (m,) when ``full`` is False
        :math:`J\Sigma J^\mathsf{T}` (or its diagonal).

    Examples
    --------
    >>> y, jac, var = delta_method(
    ...     lambda v: np.array([v[0] * v[1]]), [2.0, 3.0], np.diag([0.1**2, 0.2**2]), full=False
    ... )
    >>> round(float(np.sqrt(var[0])), 10)  # sqrt((3 * 0.1)^2 + (2 * 0.2)^2)
    0.5
    """
    x = np.asarray(x, dtype=float).ravel()
    cov = np.asarray(cov, dtype=float)
    p = x.size
    if cov.shape != (p, p):
        raise ValueError(f"delta_method: cov must have shape ({p}, {p}), got {cov.shape}")
    if not rel_step > 0.0:
        raise ValueError(f"delta_method: rel_step must be positive, got {rel_step}")
    y = np.asarray(f(x), dtype=float).ravel()
    jac = np.zeros((y.size, p))
    sigma = np.sqrt(np.maximum(np.diag(cov), 0.0))
    for j in range(p):
        h = rel_step * max(abs(x[j]), sigma[j])
        if h == 0.0:
            continue
        up, down = x.copy(), x.copy()
        up[j] += h
        down[j] -= h
        fu = np.asarray(f(up), dtype=float).ravel()
        fd = np.asarray(f(down), dtype=float).ravel()
        if fu.shape != y.shape or fd.shape != y.shape:
            raise ValueError("delta_method: f must return the same number of outputs for every x")
        jac[:, j] = (fu - fd) / (up[j] - down[j])
    jac[~np.isfinite(y)] = np.nan
    if full:
        return y, jac, jac @ cov @ jac.T
    return y, jac, np.einsum("ij,jk,ik->i", jac, cov, jac)


#: Fewest points of a series within 3 τ of its first point (where e^-3 ≈ 5 % of the approach is
#: left) for :func:`fit_relaxation` to count τ as resolved: a three-parameter exponential through
#: fewer points of its approach is not a measurement of τ.
MIN_APPROACH_POINTS = 5


@dataclass
class RelaxationFit:
    """Fit of gap(t) = g_inf + (g0 - g_inf) exp(-t/tau) (see :func:`fit_relaxation`).

    ``tau`` and ``tau_se`` are None when the relaxation is not resolved (``message`` says why).
    """

    g_inf: float
    g0: float
    tau: float | None
    tau_se: float | None
    resolved: bool
    message: str

    def predict(self, t: np.ndarray) -> np.ndarray:
        """The fitted curve at times ``t`` (constant g_inf without a resolved τ)."""
        t = np.asarray(t, dtype=float)
        if self.tau is None:
            return np.full_like(t, self.g_inf)
        return self.g_inf + (self.g0 - self.g_inf) * np.exp(-t / self.tau)


def fit_relaxation(
    t: np.ndarray, x: np.ndarray, z_amplitude: float = 4.0, *, t_min: float | None = None
) -> RelaxationFit:
    r"""Relaxation time of a series from the mixed start: least-squares exponential approach.

    .. math::

        x(t) = x_\infty + (x_0 - x_\infty)\,e^{-t/\tau},

    fitted (:func:`scipy.optimize.curve_fit`) to the whole series with :math:`t` counted from
    the start of the run (:math:`t = 0`, the mixed state), so a file whose first frame comes
    after an equilibration period still gives :math:`x_0` at :math:`t = 0`. The fitted τ's
    standard error is scaled by the square root of the residuals' statistical inefficiency
    (correlated noise). The relaxation counts as resolved when the amplitude
    :math:`|x_0 - x_\infty|` exceeds ``z_amplitude`` standard errors and the fitted τ is shorter
    than the series, and at least :data:`MIN_APPROACH_POINTS` points lie within 3 τ of the first
    point; otherwise there is no measurable relaxation in the data (``tau`` None): either the
    series starts already relaxed, or it is still drifting linearly.

    This is the project's one fit of τ_seg: the convergence gate's (on the simulated gap,
    :func:`analysis.convergence.gate.assess_convergence`), the dynamics' measured and predicted τ
    (:func:`analysis.comparison.dynamics.compare_dynamics`) and the transient theory's. Its choices,
    each needed for a measured gap: the origin is the mixed start (an offset start only
    reparametrises the amplitude, τ is the same); several starting τ with bounds
    (a single local least-squares start can stop in a local minimum of a noisy series); the
    standard error corrected for the serial correlation of the frames (an uncorrected
    residual-variance SE is too small by √g); and no τ where the data hold no resolved
    relaxation (a flat or still-drifting gap would otherwise give an arbitrary number).

    Parameters
    ----------
    t : array_like
        Times from the start of the run.
    x : array_like
        Series (e.g. the species gap).
    z_amplitude : float
        Amplitude, in standard errors, for a resolved relaxation.
    t_min : float, optional
        Points before this time (and non-finite points) are left out; the times are still
        counted from the mixed start.

    Returns
    -------
    RelaxationFit
    """
    from scipy.optimize import curve_fit

    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t_min is not None or not (np.isfinite(t).all() and np.isfinite(x).all()):
        keep = np.isfinite(t) & np.isfinite(x) & (t >= (-np.inf if t_min is None else t_min))
        t, x = t[keep], x[keep]
    if t.size < 5 or not t[-1] > t[0]:
        raise ValueError(f"fit_relaxation needs at least 5 finite points over a span; got {t.size}")
    span = float(t[-1])
    tail = x[t >= t[0] + 0.8 * (t[-1] - t[0])]
    g_inf0 = float(tail.mean())

    def model(tt, g_inf, amp, tau):
        return g_inf + amp * np.exp(-tt / tau)

    best = None
    for tau0 in (0.05 * span, 0.2 * span, 0.5 * span):
        amp0 = (x[: max(3, x.size // 20)].mean() - g_inf0) / max(np.exp(-t[0] / tau0), 1e-12)
        try:
            p, cov = curve_fit(
                model,
                t,
                x,
                p0=(g_inf0, amp0, tau0),
                bounds=([-np.inf, -np.inf, 1e-6 * span], [np.inf, np.inf, 100.0 * span]),
                maxfev=5000,
            )
        except (RuntimeError, ValueError):
            continue
        rss = float(np.sum((x - model(t, *p)) ** 2))
        if best is None or rss < best[2]:
            best = (p, cov, rss)
    if best is None:
        return RelaxationFit(g_inf0, float(x[0]), None, None, False, "fit did not converge")
    p, cov, _ = best
    resid = x - model(t, *p)
    g = statistical_inefficiency(resid) if resid.size >= 8 else 1.0
    se = np.sqrt(np.maximum(np.diag(cov), 0.0) * max(g, 1.0))
    g_inf, amp, tau = (float(v) for v in p)
    if not np.isfinite(se).all():
        reason = "fit covariance undefined (no measurable relaxation)"
    elif abs(amp) < z_amplitude * se[1]:
        reason = f"relaxation amplitude {amp:.3g} ± {se[1]:.2g} not resolved"
    elif tau > span:
        reason = (
            f"fitted tau {tau:.3g} exceeds the series ({span:.3g}): still relaxing, no plateau "
            "to fit"
        )
    elif (sampled := int(np.count_nonzero(t < t[0] + 3.0 * tau))) < MIN_APPROACH_POINTS:
        reason = (
            f"fitted tau {tau:.3g}: only {sampled} points within 3 tau of the first (need "
            f"{MIN_APPROACH_POINTS}): the approach lies before or between the samples"
        )
    else:
        reason = None
    if reason is not None:
        return RelaxationFit(g_inf, g_inf + amp, None, None, False, reason)
    return RelaxationFit(g_inf, g_inf + amp, tau, float(se[2]), True, "ok")
