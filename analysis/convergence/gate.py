"""The steady-state gate of a run: the analysed window, τ_seg, the reasons a run is refused.

:func:`assess_convergence` watches the per-frame series :data:`OBSERVABLES` (kinetic energy, mean
u_x, centre-of-mass height above the base, the species gap z̄1 − z̄2 and the ln(n1/n2) slope;
computed by :func:`analysis.observables.frame.observable_series`), truncates the transient (MSER,
:mod:`analysis.convergence.stationarity`), fits the gap's relaxation time τ_seg from the mixed start
(:func:`granseg.stats.fit_relaxation`), tests every series for drift and records why a run is not
converged. :func:`window_check` flags a window shorter than ten integrated autocorrelation times of
the gap. Details and defaults: docs/convergence.md.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis.convergence.stationarity import (
    block_se_curve,
    correlation_time,
    drift_test,
    mser_truncation,
)
from granseg.stats import RelaxationFit, block_average, blocking_analysis, fit_relaxation

__all__ = [
    "RELATIVE_OK",
    "OBSERVABLES",
    "ConvergenceReport",
    "SHORT_WINDOW_TAUS",
    "window_check",
    "relaxation_mean_se",
    "assess_convergence",
]

#: Watched series with a physical zero (energy, mean speed over the fixed base, height above
#: the base): a drift below ``rel_tol`` of the mean may pass. The gap and the slope have a zero
#: too, but their steady values can be ≈ 0, so they get the statistical tests only.
RELATIVE_OK = ("ke", "ux", "z_com")


#: Per-frame columns of :func:`analysis.observables.frame.observable_series` (besides ``step`` and
#: ``t``).
OBSERVABLES = ("ke", "ux", "z_com", "gap", "slope")


@dataclass
class ConvergenceReport:
    """Decision of :func:`assess_convergence` on one run.

    Attributes
    ----------
    converged : bool
        All watched series stationary in the window, no truncation at its cap, the window
        several τ_seg long and long enough for ``min_blocks`` blocks of ``block_taus`` τ_corr.
    t_start, t_end : float
        The analysed window (time unit of ``t``).
    reasons : list of str
        Why not converged (empty when converged).
    tau_seg : float or None
        Relaxation time of the gap from the mixed start (None when not resolved).
    tau_corr : dict str -> float
        Integrated autocorrelation time of each watched series in the window.
    needed_time : float or None
        Estimate of the further simulated time needed (0 when converged; None when no
        estimate exists).
    details : dict
        Per-series statistics, the blocking choice, gap and slope means with errors, the
        block-SE curve of the gap and the relaxation fit (all in :meth:`to_dict`).
    """

    converged: bool
    t_start: float
    t_end: float
    reasons: list[str]
    tau_seg: float | None
    tau_corr: dict[str, float]
    needed_time: float | None
    details: dict

    @property
    def n_blocks(self) -> int:
        """Blocks for the standard errors of the analysed window."""
        return int(self.details["n_blocks"])

    @property
    def index_start(self) -> int:
        """Index of the first frame of the analysed window."""
        return int(self.details["index_start"])

    def to_dict(self) -> dict:
        """JSON-safe dictionary of the report (NaN and inf become None)."""
        return _json_safe(
            {
                "converged": self.converged,
                "t_start": self.t_start,
                "t_end": self.t_end,
                "reasons": list(self.reasons),
                "tau_seg": self.tau_seg,
                "tau_corr": dict(self.tau_corr),
                "needed_time": self.needed_time,
                **self.details,
            }
        )


def _json_safe(obj):
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [_json_safe(v) for v in obj.tolist()]
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        v = float(obj)
        return v if np.isfinite(v) else None
    return obj


def _thirds(x: np.ndarray) -> dict[str, float]:
    """Means of the first and last thirds, their blocking SEs and (last − first) / combined SE."""
    k = x.size // 3
    nan = float("nan")
    if k < 4:
        return {"mean_first": nan, "se_first": nan, "mean_last": nan, "se_last": nan, "z": nan}
    a, b = x[:k], x[-k:]
    sa, sb = blocking_analysis(a).se, blocking_analysis(b).se
    s = np.hypot(sa, sb)
    diff = b.mean() - a.mean()
    if s == 0:
        z = 0.0 if diff == 0 else float(np.sign(diff) * np.inf)
    else:
        z = float(diff / s)
    return {
        "mean_first": float(a.mean()),
        "se_first": float(sa),
        "mean_last": float(b.mean()),
        "se_last": float(sb),
        "z": z,
    }


def _thirds_z(x: np.ndarray) -> float:
    """(mean of last third − mean of first third) / combined blocking SE."""
    return _thirds(x)["z"]


#: A window shorter than this many integrated autocorrelation times of the gap is flagged short.
SHORT_WINDOW_TAUS = 10.0


def window_check(
    gap: np.ndarray,
    dt: float = 1.0,
    short_taus: float = SHORT_WINDOW_TAUS,
    c: float = 5.0,
    tau_seg: float | None = None,
) -> dict:
    r"""Whether an analysed window is long enough to check itself, from its gap series.

    The integrated autocorrelation time :math:`\tau_{int}` of the per-frame gap z̄1 − z̄2 over
    the window (:func:`granseg.stats.integrated_autocorrelation_time`: Sokal's automatic window,
    the smallest W with :math:`W \ge c\,\tau_{int}(W)`; :math:`\tau_{int} = 1 + 2\sum\rho_k`,
    so window/τ_int is the number of effectively independent frames). The window is
    ``short_window`` when it spans fewer than ``short_taus`` τ_int: too few independent samples
    for its block errors and drift test to be trusted. As a steadiness check, the means of the
    window's first and last thirds with their blocking (autocorrelation-corrected) standard
    errors and their difference in units of the combined SE (the gate's ``thirds_z`` of the gap).

    The window's own estimate of τ_int is biased low when the window is short, since the mean is
    estimated from the same frames: for AR(1) series the median estimated window/τ_int is about
    15 at a true 5 and 21 at a true 10, so ``short_window`` fires only on windows that are far
    too short. As a cross-check that does not share this bias, the τ_int of an exponential
    autocorrelation with the gate's relaxation time τ_seg (Onsager regression, as in
    :func:`relaxation_mean_se`), :math:`(1+q)/(1-q)` with :math:`q = e^{-\Delta t/\tau_{seg}}`,
    and the window in its units are recorded beside it (``short_window_tau_seg``). The window
    is ``short_window`` when **either** estimate says so (``short_window_by`` names which): a
    window long in its own biased estimate but shorter than ``short_taus`` τ_int of the
    relaxation the gate measured has too few independent samples all the same.

    Parameters
    ----------
    gap : array_like
        Gap of each frame of the window (non-finite frames are dropped).
    dt : float
        Time between frames.
    short_taus : float
        Windows shorter than this many τ_int are short.
    c : float
        Sokal's window constant.
    tau_seg : float, optional
        The gate's relaxation time of the gap (time unit of ``dt``), for the cross-check.

    Returns
    -------
    dict
        ``gap_tau_int`` (``frames``, ``time``, ``sokal_window_frames``, ``sokal_c``,
        ``window_resolved``: False when no W satisfies the rule, τ_int then a lower bound, and
        the window is short; ``from_tau_seg_frames``), ``window_frames``,
        ``window_over_tau_int``, ``short_window`` (either estimate), ``short_window_by``,
        ``short_window_own_tau_int``, ``short_window_taus``,
        ``window_over_tau_int_from_tau_seg``, ``short_window_tau_seg`` (None without τ_seg) and
        ``window_thirds`` (``gap_first``, ``gap_first_se``, ``gap_last``, ``gap_last_se``,
        ``difference``, ``difference_in_se``).
    """
    from granseg.stats import integrated_autocorrelation_time

    x = np.asarray(gap, dtype=float).ravel()
    x = x[np.isfinite(x)]
    n = int(x.size)
    nan = float("nan")
    tau, w = integrated_autocorrelation_time(x, c) if n >= 2 else (nan, 0)
    resolved = bool(n >= 2 and w < n - 1)
    ratio = n / tau if np.isfinite(tau) and tau > 0 else nan
    # a window whose τ_int cannot be resolved, or is not measurable, cannot check itself either
    short = bool(not resolved or not np.isfinite(ratio) or ratio < short_taus)
    tau_seg_frames = ratio_seg = short_seg = None
    if tau_seg is not None and tau_seg > 0 and dt > 0:
        q = np.exp(-dt / tau_seg)
        tau_seg_frames = float((1.0 + q) / (1.0 - q)) if q < 1 else float("inf")
        ratio_seg = n / tau_seg_frames
        short_seg = bool(ratio_seg < short_taus)
    by = [name for name, flag in (("own tau_int", short), ("tau_seg", short_seg)) if flag]
    th = _thirds(x)
    return _json_safe(
        {
            "gap_tau_int": {
                "frames": tau,
                "time": tau * dt,
                "sokal_window_frames": int(w),
                "sokal_c": c,
                "window_resolved": resolved,
                "definition": "1 + 2 sum_k rho_k of the per-frame gap over the analysed window",
                "from_tau_seg_frames": tau_seg_frames,
            },
            "window_frames": n,
            "window_over_tau_int": ratio,
            "short_window": bool(by),
            "short_window_by": by,
            "short_window_own_tau_int": short,
            "short_window_taus": short_taus,
            "window_over_tau_int_from_tau_seg": ratio_seg,
            "short_window_tau_seg": short_seg,
            "window_thirds": {
                "gap_first": th["mean_first"],
                "gap_first_se": th["se_first"],
                "gap_last": th["mean_last"],
                "gap_last_se": th["se_last"],
                "difference": th["mean_last"] - th["mean_first"],
                "difference_in_se": th["z"],
            },
        }
    )


def _usable_series(
    t: np.ndarray, obs, watched: Sequence[str], t_min: float | None, reasons: list[str]
) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray, list[str]]:
    """The times and watched columns of the usable frames (finite, from ``t_min`` on).

    Returns ``(t, cols, finite, unwatched)``: ``finite`` marks the kept frames of the input,
    ``unwatched`` the columns dropped for being all NaN.
    """
    t = np.asarray(t, dtype=float).ravel()
    cols = {c: np.asarray(obs[c], dtype=float).ravel() for c in watched if c in obs}
    for c in ("gap", "slope"):
        if c in watched and c not in cols:
            reasons.append(f"no '{c}' series: segregation not watched")
    for c, x in cols.items():
        if x.shape != t.shape:
            raise ValueError(f"obs['{c}'] has {x.size} values for {t.size} times")
    if t.size and np.any(np.diff(t) <= 0):
        raise ValueError("times must increase strictly")
    unwatched = [c for c, x in cols.items() if not np.isfinite(x).any()]
    for c in unwatched:
        del cols[c]
    finite = np.ones(t.size, dtype=bool) if t_min is None else t >= t_min
    for x in cols.values():
        finite &= np.isfinite(x)
    return t[finite], {c: x[finite] for c, x in cols.items()}, finite, unwatched


def _too_few_frames(
    t: np.ndarray, min_blocks: int, reasons: list[str], details: dict
) -> ConvergenceReport:
    """The refusal of a run with fewer than 40 usable frames (or no watched series)."""
    n = t.size
    reasons.append(f"only {n} usable frames (need 40)")
    details.update(index_start=0, n_blocks=min_blocks, block_length=None)
    span = float(t[-1] - t[0]) if n > 1 else 0.0
    return ConvergenceReport(
        False,
        float(t[0]) if n else 0.0,
        float(t[-1]) if n else 0.0,
        reasons,
        None,
        {},
        span if span > 0 else None,
        details,
    )


def _window_start(
    t: np.ndarray,
    cols: dict[str, np.ndarray],
    max_truncation: float,
    z_max: float,
    transient_taus: float,
    reasons: list[str],
) -> tuple[int, dict[str, dict], RelaxationFit | None]:
    """Step 1: the first frame of the window, from MSER per series and τ_seg of the gap.

    Returns ``(i_start, series, fit)``: ``series`` holds each column's MSER index and cap flag.
    """
    series: dict[str, dict] = {}
    d_mser = 0
    for c, x in cols.items():
        d, at_cap = mser_truncation(x, max_fraction=max_truncation)
        series[c] = {"mser_index": d, "mser_at_cap": at_cap}
        d_mser = max(d_mser, d)
        if at_cap:
            reasons.append(
                f"{c}: MSER truncation at its cap ({max_truncation:.0%} of the run): "
                "no steady state yet"
            )
    fit = fit_relaxation(t, cols["gap"], z_amplitude=z_max) if "gap" in cols else None
    tau_seg = fit.tau if fit is not None and fit.resolved else None
    i_start = d_mser
    t_cap = t[0] + max_truncation * (t[-1] - t[0])
    if tau_seg is not None:
        t_relaxed = transient_taus * tau_seg
        if t_relaxed > t_cap:
            reasons.append(
                f"gap: {transient_taus:g} tau_seg = {t_relaxed:.4g} lies beyond the "
                f"largest truncation ({t_cap:.4g}): run too short"
            )
        i_start = max(i_start, int(np.searchsorted(t, t_relaxed)))
    i_start = min(i_start, int(np.searchsorted(t, t_cap, side="right")) - 1, t.size - 40)
    return i_start, series, fit


def _fit_record(fit: RelaxationFit | None) -> dict | None:
    if fit is None:
        return None
    return {
        "g_inf": fit.g_inf,
        "g0": fit.g0,
        "tau": fit.tau,
        "tau_se": fit.tau_se,
        "resolved": fit.resolved,
        "message": fit.message,
    }


def _stationarity(
    cols: dict[str, np.ndarray],
    window: slice,
    dt: float,
    z_max: float,
    rel_tol: float,
    series: dict[str, dict],
    reasons: list[str],
) -> dict[str, float]:
    """Step 2: drift test and correlation time of every series in the window; returns τ_corr."""
    tau_corr: dict[str, float] = {}
    for c, x in cols.items():
        w = x[window]
        dtest = drift_test(w)
        zth = _thirds_z(w)
        tau_c, resolved = correlation_time(w, dt)
        tau_corr[c] = tau_c
        rel_ok = c in RELATIVE_OK and abs(dtest.drift) < rel_tol * abs(dtest.mean)
        ok_drift = dtest.z < z_max or rel_ok
        series[c].update(
            mean=dtest.mean,
            drift=dtest.drift,
            drift_z=dtest.z,
            thirds_z=zth,
            tau_corr=tau_c,
            tau_corr_resolved=resolved,
            relative_tolerance_used=bool(rel_ok and dtest.z >= z_max),
            stationary=bool(ok_drift),
        )
        if not ok_drift:
            reasons.append(
                f"{c}: drifts by {dtest.drift:.4g} over the window "
                f"(|b|/SE = {dtest.z:.3g} >= {z_max:g})"
            )
        if not resolved:
            reasons.append(f"{c}: correlation time not resolved by blocking (window too short)")
    return tau_corr


def _window_length(
    t_start: float,
    t_end: float,
    tau_seg: float | None,
    min_production_taus: float,
    transient_taus: float,
    reasons: list[str],
) -> float:
    """Step 3: the window against ``min_production_taus`` τ_seg; returns the end it needs."""
    length = t_end - t_start
    need_end = t_end
    if tau_seg is not None:
        if length < min_production_taus * tau_seg:
            reasons.append(
                f"window {length:.4g} < {min_production_taus:g} tau_seg = "
                f"{min_production_taus * tau_seg:.4g}"
            )
        need_end = max(
            need_end, max(t_start, transient_taus * tau_seg) + min_production_taus * tau_seg
        )
    return need_end


def _blocks(
    length: float,
    n_win: int,
    dt: float,
    tau_corr: dict[str, float],
    block_taus: float,
    min_blocks: int,
    details: dict,
    reasons: list[str],
) -> tuple[int, float | None]:
    """Step 4: blocks of at least ``block_taus`` × the slowest τ_corr.

    Returns ``(n_blocks, needed_length)``: the window length the blocks need when it holds
    fewer than ``min_blocks`` (else None).
    """
    slowest = max(tau_corr.values()) if tau_corr else 0.0
    block_len = max(block_taus * slowest, dt)
    n_fit = int(np.floor((length + dt) / block_len))
    needed = None
    if n_fit >= min_blocks:
        n_blocks = n_fit
        details["blocking"] = (
            f"{n_blocks} blocks of >= {block_taus:g} x the slowest tau_corr ({slowest:.3g})"
        )
    else:
        n_blocks = min_blocks
        details["blocking"] = (
            f"window holds {n_fit} blocks of {block_taus:g} tau_corr "
            f"({slowest:.3g}); fell back to {min_blocks} blocks (errors "
            "underestimated)"
        )
        reasons.append(
            f"window holds only {n_fit} blocks of {block_taus:g} x tau_corr "
            f"= {block_len:.3g} (need {min_blocks})"
        )
        needed = min_blocks * block_len
    n_blocks = min(n_blocks, n_win // 2)
    details.update(
        n_blocks=n_blocks,
        block_length=length / n_blocks if n_blocks else None,
        min_block_length=block_len,
        slowest_series=max(tau_corr, key=tau_corr.get) if tau_corr else None,
    )
    return n_blocks, needed


def relaxation_mean_se(series: np.ndarray, tau: float, length: float) -> float:
    r"""Standard error of a window mean whose fluctuations decay with the relaxation time τ.

    For a stationary series with autocorrelation :math:`\sigma^2 e^{-|t|/\tau}` (an
    Ornstein–Uhlenbeck process) observed over a window of length :math:`L`,

    .. math::

        \mathrm{Var}(\bar x) = \frac{2\sigma^2\tau}{L}
            \left[1 - \frac{\tau}{L}\left(1 - e^{-L/\tau}\right)\right],

    which tends to :math:`2\sigma^2\tau/L` for :math:`L \gg \tau` and to :math:`\sigma^2`
    for :math:`L \ll \tau` (Zwanzig & Ailawadi, Phys. Rev. 182, 280, 1969). By Onsager's
    regression hypothesis the fluctuations of the segregation (the species' mean-height gap and
    the ln(n1/n2) slope) decay with the same τ_seg as the macroscopic approach from the mixed
    start, so τ = τ_seg; :math:`\sigma^2` is the sample variance over the window (a lower bound
    when the window is not much longer than τ).

    Parameters
    ----------
    series : array_like
        The window's samples.
    tau : float
        Relaxation time, in the unit of ``length``.
    length : float
        Window length.

    Returns
    -------
    float
        The standard error of the window mean.

    Examples
    --------
    >>> x = np.array([0.0, 1.0, 0.0, 1.0])
    >>> se = relaxation_mean_se(x, tau=1.0, length=1e4)  # L >> tau: s * sqrt(2 tau / L)
    >>> float(round(se / (x.std(ddof=1) * np.sqrt(2e-4)), 3))
    1.0
    >>> float(round(relaxation_mean_se(x, tau=1e9, length=10.0) / x.std(ddof=1), 6))  # L << tau
    1.0
    """
    x = np.asarray(series, dtype=float)
    u = length / tau
    # Var = s^2 * 2 (u - 1 + exp(-u)) / u^2, with the series for small u (no cancellation)
    g = u * u / 2.0 - u**3 / 6.0 + u**4 / 24.0 if u < 1e-3 else u + np.expm1(-u)
    var = x.var(ddof=1) * 2.0 * g / (u * u)
    return float(np.sqrt(max(var, 0.0)))


def _segregation_summary(
    cols: dict[str, np.ndarray],
    window: slice,
    n_blocks: int,
    dt: float,
    details: dict,
    tau_seg: float | None = None,
) -> None:
    """Window means and conservative SEs of the gap and the slope; the gap's block-SE curve.

    The reported ``se`` is the largest of three estimates, each recorded: the SE from the
    gate's ``n_blocks`` blocks (``se_blocks``); the SE at the longest block length of the
    block-SE curve that still has 4 blocks (``se_longest_blocks``: the curve keeps rising when
    the series wanders on a scale longer than the blocks, i.e. when it has no plateau); and,
    when τ_seg is resolved, :func:`relaxation_mean_se` with τ = τ_seg (``se_tau_seg``).
    ``se_method`` names the one used.
    """
    for c in ("gap", "slope"):
        if c not in cols:
            continue
        w = cols[c][window]
        est = {
            "se_blocks": float(block_average(w, n_blocks)[1]) if n_blocks >= 2 else None,
        }
        curve = block_se_curve(w, dt)
        est["se_longest_blocks"] = float(curve["se"].iloc[-1]) if len(curve) else None
        length = w.size * dt
        est["se_tau_seg"] = (
            relaxation_mean_se(w, tau_seg, length) if tau_seg is not None and w.size > 1 else None
        )
        known = {k: v for k, v in est.items() if v is not None and np.isfinite(v)}
        method = max(known, key=known.get) if known else None
        details[c] = {
            "mean": float(w.mean()),
            "se": known[method] if method else None,
            "se_method": method,
            **est,
        }
        if c == "gap":
            details["block_se_plateau"] = curve.to_dict(orient="list")


def _needed_time(converged: bool, need_end: float, t_end: float, t0: float) -> float | None:
    """Further simulated time the run needs (0 when converged, None without an estimate)."""
    if converged:
        return 0.0
    if need_end > t_end:
        return need_end - t_end
    # drifting or truncated at the cap without a resolved tau: no model of the approach;
    # doubling the run is the usual step
    return t_end - t0 if t_end > t0 else None


def assess_convergence(
    t: np.ndarray,
    obs: pd.DataFrame | Mapping[str, np.ndarray],
    *,
    min_production_taus: float = 3.0,
    max_truncation: float = 0.5,
    z_max: float = 4.0,
    rel_tol: float = 0.0,
    transient_taus: float = 3.0,
    block_taus: float = 5.0,
    min_blocks: int = 5,
    watched: Sequence[str] = OBSERVABLES,
    t_min: float | None = None,
) -> ConvergenceReport:
    r"""Steady-state gate of a chute (or MC) run that watches segregation as well as the flow.

    1. **Window start.** MSER-5 truncation of each watched series (:func:`mser_truncation`),
       searched over the first ``max_truncation`` of the run; a truncation at that cap refuses
       the run (MSER still falling: no steady state). With a resolved relaxation time of the
       gap (:func:`granseg.stats.fit_relaxation`, from :math:`t = 0`), the window also starts no
       earlier than ``transient_taus`` τ_seg, where :math:`e^{-3} \approx 5\,\%` of the initial gap
       is left; if that lies beyond the cap, the run is refused as too short.
    2. **Stationarity in the window.** For every watched series, the linear-drift statistic
       :math:`|b|/\mathrm{SE}(b) < z_{max}` (:func:`drift_test`); the difference of the
       first and last thirds' means in units of their blocking SEs, :math:`z_{1/3}`, is
       recorded as a diagnostic (not a second test: with five series, each extra test raises
       the false-refusal rate). For ``ke``, ``ux`` and ``z_com`` (physical zero: energy, flow
       speed over the base, height above the base) a fitted drift below ``rel_tol`` of the
       mean also passes;
       the gap and the slope have the statistical tests only, since their steady values may
       be ≈ 0.
    3. **Length.** The window must span at least ``min_production_taus`` τ_seg.
    4. **Errors.** Standard errors come from blocks at least ``block_taus`` times the longest
       correlation time of the watched series (:func:`correlation_time`); the window must hold
       ``min_blocks`` such blocks. Otherwise ``min_blocks`` blocks are used (recorded) and the
       run is not converged.

    Parameters
    ----------
    t : array_like
        Time of each frame, counted from the start of the run (the mixed state), shape (n,).
    obs : DataFrame or mapping
        Per-frame columns ``ke``, ``ux``, ``z_com``, ``gap``, ``slope``
        (:func:`observable_series`). A column that is all NaN (``ke``, ``ux`` without
        velocities) is not watched; frames where another watched column is NaN are dropped.
    min_production_taus : float
        Window length required, in units of τ_seg.
    max_truncation : float
        Largest fraction of the run that may be cut as transient.
    z_max : float
        Largest accepted drift statistic (and smallest resolved relaxation amplitude, in SE).
    rel_tol : float
        Accepted relative drift of ``ke``, ``ux``, ``z_com`` over the window.
    transient_taus : float
        The window starts at least this many τ_seg after t = 0.
    block_taus : float
        Shortest block for the standard errors, in units of the longest τ_corr.
    min_blocks : int
        Fewest blocks for the standard errors.
    watched : sequence of str
        The series watched.
    t_min : float, optional
        Earliest time the analysis may use (e.g. the end of a kick or settling stage that is
        no part of the relaxation from the mixed state); earlier frames are ignored.

    Returns
    -------
    ConvergenceReport
    """
    reasons: list[str] = []
    t, cols, finite, unwatched = _usable_series(t, obs, watched, t_min, reasons)
    n = t.size
    details: dict = {
        "watched": list(cols),
        "not_watched": unwatched,
        "frames_dropped": int((~finite).sum()),
        "t_min": t_min,
        "n_frames": n,
        "criteria": {
            "min_production_taus": min_production_taus,
            "max_truncation": max_truncation,
            "z_max": z_max,
            "rel_tol": rel_tol,
            "rel_tol_applies_to": list(RELATIVE_OK),
            "transient_taus": transient_taus,
            "block_taus": block_taus,
            "min_blocks": min_blocks,
        },
    }
    if n < 40 or not cols:
        return _too_few_frames(t, min_blocks, reasons, details)
    dt = float(np.median(np.diff(t)))

    i_start, series, fit = _window_start(t, cols, max_truncation, z_max, transient_taus, reasons)
    tau_seg = fit.tau if fit is not None and fit.resolved else None
    t_start, t_end = float(t[i_start]), float(t[-1])
    window = slice(i_start, n)
    details["index_start"] = int(np.flatnonzero(finite)[i_start])
    details["fit"] = _fit_record(fit)
    tau_corr = _stationarity(cols, window, dt, z_max, rel_tol, series, reasons)
    details["series"] = series
    need_end = _window_length(t_start, t_end, tau_seg, min_production_taus, transient_taus, reasons)
    n_blocks, needed_length = _blocks(
        t_end - t_start, n - i_start, dt, tau_corr, block_taus, min_blocks, details, reasons
    )
    if needed_length is not None:
        need_end = max(need_end, t_start + needed_length)
    _segregation_summary(cols, window, n_blocks, dt, details, tau_seg)
    converged = not reasons
    needed = _needed_time(converged, need_end, t_end, float(t[0]))
    return ConvergenceReport(converged, t_start, t_end, reasons, tau_seg, tau_corr, needed, details)
