"""Quantitative comparison of simulation profiles with theory profiles.

Each function returns plain numbers that the figure tables of the report print, so every
statement a caption makes ("agrees within error above three diameters", "slope matches") is backed
by a number that could have come out otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd

from granseg.stats import block_se

__all__ = [
    "well_measured",
    "ln_ratio_slope",
    "weighted_line",
    "line_slope",
    "deviation_in_se",
    "region_agreement",
    "interpolate_theory",
    "theory_on_bins",
]


def well_measured(profiles: pd.DataFrame, max_relative_error: float) -> np.ndarray:
    """Bins where both species are present and their densities are measured to the given precision.

    Parameters
    ----------
    profiles : pandas.DataFrame
        Profile table with ``n1``, ``n2``, ``n1_se``, ``n2_se``.
    max_relative_error : float
        Largest accepted relative standard error of n_1 and of n_2 [-].

    Returns
    -------
    numpy.ndarray
        Boolean mask over the rows.
    """
    ok = (profiles["n1"] > 0) & (profiles["n2"] > 0)
    for col in ("n1", "n2"):
        ok &= profiles[f"{col}_se"] <= max_relative_error * profiles[col]
    return ok.to_numpy()


def ln_ratio_slope(
    profiles: pd.DataFrame,
    max_relative_error: float,
    z_min: float = -np.inf,
    z_max: float = np.inf,
    blocks: Mapping[str, np.ndarray] | None = None,
) -> dict[str, float]:
    r"""Weighted least-squares slope M of :math:`\ln(n_1/n_2)` against z̄ (paper Fig. 4).

    .. math:: \ln(n_1/n_2) = c + M\,\bar z, \qquad w_k = 1/\sigma_k^2

    with :math:`\sigma_k` the block standard error of bin k.

    The standard error of M comes from the sampling noise of the run, not from the misfit of
    the line: with ``blocks`` (the per-block number densities of the profile,
    :func:`analysis.observables.profiles.read_profile_blocks`) the same estimator, on the same bins
    with the same weights as the full-window fit, is applied to each block b's
    :math:`\ln(n_{1,b}/n_{2,b})`, and

    .. math:: \mathrm{SE}(M) = \mathrm{std}(\{M_b\}, \mathrm{ddof}=1)/\sqrt{n_b}

    (blocks longer than the correlation time, chosen by the convergence gate; a block with an
    empty selected bin has no M_b and is left out, as in :func:`granseg.stats.block_se`). Without
    blocks, the plain weighted-least-squares SE :math:`[(A^\mathsf{T}WA)^{-1}]_{MM}^{1/2}`. The
    :math:`\chi^2` per degree of freedom is the misfit of a straight line (the curvature of
    ln(n1/n2), which a theory line summarised by the same estimator shares): it is reported and
    never scales the SE.

    Parameters
    ----------
    profiles : pandas.DataFrame
        Profile table with ``z``, ``ln_ratio``, ``ln_ratio_se`` and the density columns.
    max_relative_error : float
        Bin selection, see :func:`well_measured`.
    z_min, z_max : float
        Height range of the fit [R1].
    blocks : mapping, optional
        ``z`` (bin centres, matched to the table's ``z``), ``n1`` and ``n2`` (block means,
        shape (n_blocks, n_bins)).

    Returns
    -------
    dict
        ``slope``, ``slope_se`` (block SE with ``blocks``, else the WLS SE), ``slope_se_fit``
        (the WLS SE), ``slope_se_method`` (``"blocks"`` or ``"wls"``), ``chi2_per_dof``
        (straight-line misfit), ``intercept``, ``n_bins``, ``z_lo``, ``z_hi``, the bins used with
        their weights (``z_used``, ``weights``), so that a theory curve can be fitted with the
        same estimator (:func:`line_slope`); with ``blocks`` also
        ``block_slopes`` and ``n_blocks_used``.

    Raises
    ------
    ValueError
        With fewer than three usable bins, or blocks whose bins do not match the table's.
    """
    z = profiles["z"].to_numpy()
    sel = well_measured(profiles, max_relative_error) & (z >= z_min) & (z <= z_max)
    sel &= np.isfinite(profiles["ln_ratio"].to_numpy()) & (profiles["ln_ratio_se"].to_numpy() > 0)
    if sel.sum() < 3:
        raise ValueError(
            f"ln_ratio_slope: only {int(sel.sum())} usable bins in [{z_min}, {z_max}]; "
            "longer runs or a larger theory.max_relative_error are needed"
        )
    x, y = z[sel], profiles["ln_ratio"].to_numpy()[sel]
    w = 1.0 / profiles["ln_ratio_se"].to_numpy()[sel] ** 2
    line = weighted_line(x, y, w)
    se_fit = line["slope_se"]
    out = {
        "slope": line["slope"],
        "slope_se": se_fit,
        "slope_se_fit": se_fit,
        "slope_se_method": "wls",
        "intercept": line["intercept"],
        "chi2_per_dof": line["chi2_per_dof"],
        "n_bins": int(sel.sum()),
        "z_lo": float(x.min()),
        "z_hi": float(x.max()),
        "z_used": x.tolist(),
        "weights": w.tolist(),
    }
    if blocks is not None:
        m_b = _block_slopes(blocks, x, line["slope_row"])
        ok = np.isfinite(m_b)
        out["block_slopes"] = m_b.tolist()
        out["n_blocks_used"] = int(ok.sum())
        out["slope_se"] = float(block_se(m_b))
        out["slope_se_method"] = "blocks"
    return out


def weighted_line(z: np.ndarray, y: np.ndarray, weights: np.ndarray) -> dict:
    r"""Weighted least-squares straight line :math:`y = c + Mz`: the project's one slope estimator.

    .. math::

        (c, M) = (A^\mathsf{T}WA)^{-1}A^\mathsf{T}W\,y, \qquad
        \mathrm{SE}(M) = \bigl[(A^\mathsf{T}WA)^{-1}\bigr]_{MM}^{1/2},

    with :math:`A = [1, z]` and :math:`W = \mathrm{diag}(w_k)`. With :math:`w_k = 1/\sigma_k^2`,
    the measured standard errors of :math:`y_k`, this is the minimum-variance unbiased linear
    estimator of the slope (Gauss–Markov) and SE(M) its standard error; equal weights give
    ordinary least squares. Every ln(n1/n2) slope of the project is this estimator: the
    simulation's (:func:`ln_ratio_slope`, weights 1/σ² of its bins) and each theory line's
    (:func:`line_slope`, at the simulation's bins with the simulation's weights), so figures,
    claims and the theory sidecar's ``variant_slopes`` compare like with like.

    Parameters
    ----------
    z, y : numpy.ndarray
        Abscissae and values, shape (k,), k >= 2.
    weights : numpy.ndarray
        Weights :math:`w_k` (inverse variances), shape (k,).

    Returns
    -------
    dict
        ``slope``, ``slope_se``, ``intercept``, ``chi2_per_dof`` (:math:`\sum w r^2/(k-2)`, the
        line's misfit in units of the errors), ``slope_row`` (the row r with M = r·y, for
        block slopes on the same bins).

    Examples
    --------
    >>> z = np.array([0.0, 1.0, 2.0, 3.0])
    >>> line = weighted_line(z, 1.0 - 0.5 * z, np.full(4, 4.0))  # sigma = 0.5
    >>> round(line["slope"], 12), round(line["slope_se"], 12)  # sigma / sqrt(sum (z - zbar)^2)
    (-0.5, 0.22360679775)
    """
    x = np.asarray(z, dtype=float)
    y = np.asarray(y, dtype=float)
    w = np.asarray(weights, dtype=float)
    a = np.vstack([np.ones_like(x), x]).T
    cov = np.linalg.inv(a.T @ (w[:, None] * a))
    proj = cov @ (a.T * w)  # (2, k): coefficients = proj @ y
    coef = proj @ y
    resid = y - a @ coef
    dof = max(len(x) - 2, 1)
    return {
        "slope": float(coef[1]),
        "slope_se": float(np.sqrt(cov[1, 1])),
        "intercept": float(coef[0]),
        "chi2_per_dof": float(np.sum(w * resid**2) / dof),
        "slope_row": proj[1],
    }


def line_slope(table: pd.DataFrame, z_lo: float, z_hi: float, fit: Mapping | None = None) -> float:
    """Slope of a theory table's ``ln_ratio`` over [z_lo, z_hi] by :func:`weighted_line`.

    With ``fit`` (the simulation's :func:`ln_ratio_slope` result, or any mapping with its bins
    ``z_used`` and ``weights``) the theory is interpolated to the simulation's bins and fitted
    with the simulation's weights 1/σ², the same estimator as the simulated slope, so a
    curved ln(n1/n2) is summarised alike on both sides. Without it there are no measured errors
    to weight by: equal weights on the theory's own finite points in [z_lo, z_hi] (ordinary
    least squares). NaN with fewer than 3 theory points in the range.
    """
    t = table[(table["z"] >= z_lo) & (table["z"] <= z_hi) & np.isfinite(table["ln_ratio"])]
    if len(t) <= 2:
        return math.nan
    if fit is not None and fit.get("z_used"):
        z = np.asarray(fit["z_used"], dtype=float)
        y = np.interp(z, t["z"].to_numpy(), t["ln_ratio"].to_numpy())
        return weighted_line(z, y, np.asarray(fit["weights"], dtype=float))["slope"]
    z = t["z"].to_numpy(dtype=float)
    return weighted_line(z, t["ln_ratio"].to_numpy(dtype=float), np.ones(z.size))["slope"]


def _block_slopes(blocks: Mapping[str, np.ndarray], x: np.ndarray, row: np.ndarray) -> np.ndarray:
    """The slope estimator ``row @ ln(n1_b/n2_b)`` on the bins at heights x, per block."""
    zb = np.asarray(blocks["z"], dtype=float)
    idx = np.searchsorted(zb, x)
    idx = np.clip(idx, 0, zb.size - 1)
    tol = 1e-6 * max(1.0, float(np.max(np.abs(zb))))
    if not np.all(np.abs(zb[idx] - x) <= tol):
        raise ValueError("ln_ratio_slope: the blocks' bins do not match the profile table's")
    n1 = np.asarray(blocks["n1"], dtype=float)[:, idx]
    n2 = np.asarray(blocks["n2"], dtype=float)[:, idx]
    with np.errstate(divide="ignore", invalid="ignore"):
        ln_b = np.where((n1 > 0) & (n2 > 0), np.log(n1) - np.log(n2), np.nan)
    m_b = ln_b @ row
    return np.where(np.isfinite(ln_b).all(axis=1), m_b, np.nan)


def deviation_in_se(a: float, se_a: float, b: float, se_b: float = 0.0) -> float:
    r"""Difference of two independent estimates in units of its standard error.

    .. math:: d = (a - b)/\sqrt{\sigma_a^2 + \sigma_b^2}

    (NaN when either value or the combined error is not finite, or the error is 0). Used for
    every verdict that compares a simulated slope with a theory slope: the theory slope
    inherits an error from its measured inputs (``variant_slopes_se`` of ``theory.json``).
    """
    s = math.hypot(float(se_a), float(se_b))
    if not (np.isfinite(a) and np.isfinite(b) and np.isfinite(s)) or s == 0:
        return math.nan
    return (float(a) - float(b)) / s


def interpolate_theory(theory: pd.DataFrame, z: np.ndarray, column: str) -> np.ndarray:
    """Theory column at the bin heights z (linear interpolation; NaN outside the solved range)."""
    t = theory[np.isfinite(theory[column])]
    if t.empty:
        return np.full(len(z), np.nan)
    return np.interp(z, t["z"], t[column], left=np.nan, right=np.nan)


def theory_on_bins(theory: pd.DataFrame, profiles: pd.DataFrame, column: str) -> np.ndarray:
    r"""Theory averaged over each simulation bin, the quantity a binned simulation measures.

    .. math::
        \bar y_k = \frac{1}{z_{k,\rm hi} - z_{k,\rm lo}}
                   \int_{z_{k,\rm lo}}^{z_{k,\rm hi}} y(z)\,dz

    (trapezoidal rule on the theory grid, which must be finer than the bins). For
    :math:`n \propto e^{-kz}` the bin average exceeds the centre value by :math:`(kh)^2/24`
    (0.75 % for the heavy species at T̄ = 1, h = 0.5 R1), comparable to the statistical error of a
    long run. Volume fractions use the theory's ``nu_slab`` (sphere-smeared) column when present.
    NaN for bins not wholly inside the solved range. Without ``z_lo``/``z_hi`` columns the theory
    is interpolated at the bin centres.
    """
    if column == "nu" and "nu_slab" in theory:
        column = "nu_slab"
    if not {"z_lo", "z_hi"} <= set(profiles.columns):
        return interpolate_theory(theory, profiles["z"].to_numpy(), column)
    t = theory[np.isfinite(theory[column])]
    if len(t) < 2:
        return np.full(len(profiles), np.nan)
    zt, yt = t["z"].to_numpy(), t[column].to_numpy()
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (yt[1:] + yt[:-1]) * np.diff(zt))])
    lo, hi = profiles["z_lo"].to_numpy(), profiles["z_hi"].to_numpy()
    inside = (lo >= zt[0]) & (hi <= zt[-1])
    avg = (np.interp(hi, zt, cum) - np.interp(lo, zt, cum)) / (hi - lo)
    return np.where(inside, avg, np.nan)


def region_agreement(
    profiles: pd.DataFrame,
    theory: pd.DataFrame,
    column: str,
    mask: np.ndarray,
    theory_relative_error: float = 0.0,
) -> dict[str, float]:
    r"""How well simulation points agree with the theory line in a set of bins.

    .. math::
        d_k = \frac{y_k^{\rm sim} - y^{\rm th}(z_k)}
                   {\sqrt{\sigma_k^2 + (\epsilon\,y^{\rm th}(z_k))^2}}

    where :math:`\epsilon` is the relative error the theory inherits from its boundary densities
    n_i(z0). When the theory table carries the propagated standard error of the column
    (``<column>_se``, :func:`analysis.comparison.predict.theory_errors`: boundary densities and the
    temperature fit), its bin average replaces :math:`\epsilon\,y^{\rm th}` (the combined error
    of both sides). Reported: :math:`\chi^2` per bin (1 when the deviations are purely
    statistical), the fraction of bins within 2σ (0.95 expected), the largest :math:`|d_k|` and
    the mean signed deviation :math:`\langle d_k\rangle`.

    Parameters
    ----------
    profiles, theory : pandas.DataFrame
        Simulation (with ``<column>_se``) and theory tables.
    column : str
        ``n1``, ``n2``, ``nu`` or ``ln_ratio``.
    mask : numpy.ndarray
        Bins to compare.
    theory_relative_error : float
        ε above [-]; for ``ln_ratio`` it is an absolute error instead.

    Returns
    -------
    dict
        ``n_bins``, ``chi2_per_bin``, ``frac_within_2se``, ``max_abs_dev``, ``mean_dev``
        (NaN when no bin qualifies).
    """
    y = profiles[column].to_numpy()
    se = profiles[f"{column}_se"].to_numpy()
    th = theory_on_bins(theory, profiles, column)
    th_err = theory_relative_error if column == "ln_ratio" else theory_relative_error * np.abs(th)
    se_col = f"{column}_se"
    if column != "nu" and se_col in theory:
        propagated = theory_on_bins(theory, profiles, se_col)
        th_err = np.where(np.isfinite(propagated), propagated, th_err)
    sigma = np.sqrt(se**2 + th_err**2)
    ok = mask & np.isfinite(th) & np.isfinite(y) & (sigma > 0)
    if not ok.any():
        nan = float("nan")
        return {
            "n_bins": 0,
            "chi2_per_bin": nan,
            "frac_within_2se": nan,
            "max_abs_dev": nan,
            "mean_dev": nan,
        }
    d = (y[ok] - th[ok]) / sigma[ok]
    return {
        "n_bins": int(ok.sum()),
        "chi2_per_bin": float(np.mean(d**2)),
        "frac_within_2se": float(np.mean(np.abs(d) <= 2.0)),
        "max_abs_dev": float(np.max(np.abs(d))),
        "mean_dev": float(np.mean(d)),
    }
