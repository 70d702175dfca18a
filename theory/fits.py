r"""Temperature inputs of the chute theory: fitted and effective granular temperatures.

The chute equilibrium (Eq. 27, :func:`theory.equilibrium.chute_profile`) needs T(z) as an input
(docs/theory.md §3.1). Three kinds are offered:

* :func:`fit_temperature_polynomial`: a second-order (or other) polynomial fitted to the
  simulated :math:`\bar T(\bar z)` with its covariance (Figs. 5-8, 11, 15-18);
* :func:`effective_temperature_from_slope`: a constant effective temperature from the slope of
  :math:`\ln(n_1/n_2)` for equal sizes (density segregation, Figs. 9-10),
  :math:`\bar T_{eff} = -(1-\bar\rho)\cos\beta/M_{fit}`;
* :func:`fit_linear_effective_temperature`: :math:`\bar T = a + b\bar z` fitted by least squares
  of the theory's :math:`\ln(n_1/n_2)` to the measured one (size segregation, Figs. 19-20).

Each fit returns its parameters with standard errors and refuses a non-physical result
(:math:`T \le 0` anywhere on the fitted domain) with a ``ValueError`` naming the fit and the
domain. The temperature profiles (:class:`ConstantTemperature`, :class:`LinearTemperature`,
:class:`PolynomialTemperature`) implement :class:`theory.equilibrium.TemperatureProfile`:
calling one with heights returns ``(T, dT/dz)``.

Units: heights in :math:`R_1`, temperatures :math:`\bar T = T/(m_1 g R_1)` (docs/theory.md §0).

References
----------
.. [KMO] D. V. Khakhar, J. J. McCarthy, J. M. Ottino, Chaos 9, 594 (1999),
   doi:10.1063/1.166434. Sec. IV.B-C, Figs. 6, 9-11, 17, 19-20.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from theory.equilibrium import ProfileError, chute_profile

__all__ = [
    "PolynomialTemperature",
    "ConstantTemperature",
    "LinearTemperature",
    "PolynomialTemperatureFit",
    "EffectiveTemperature",
    "LineFit",
    "LinearTemperatureFit",
    "fit_temperature_polynomial",
    "fit_ln_ratio_line",
    "effective_temperature_from_slope",
    "fit_linear_effective_temperature",
]


# ---------------------------------------------------------------------------------------------
# temperature profiles (theory.equilibrium.TemperatureProfile)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PolynomialTemperature:
    r"""Polynomial temperature profile :math:`T(z) = \sum_k c_k z^k` (increasing powers).

    Parameters
    ----------
    coefficients : array_like
        :math:`c_0, c_1, \ldots` [m1 g R1 / R1^k].

    Examples
    --------
    >>> T, dT = PolynomialTemperature((1.0, 0.1, 0.01))(2.0)
    >>> round(float(T), 10), round(float(dT), 10)
    (1.24, 0.14)
    """

    coefficients: tuple[float, ...]
    _dcoef: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        c = tuple(float(v) for v in np.atleast_1d(np.asarray(self.coefficients, dtype=float)))
        if not c or not all(math.isfinite(v) for v in c):
            raise ValueError(f"polynomial coefficients must be finite; got {c}")
        object.__setattr__(self, "coefficients", c)
        d = tuple(float(v) for v in np.polynomial.polynomial.polyder(c)) if len(c) > 1 else (0.0,)
        object.__setattr__(self, "_dcoef", d)

    def value(self, z: ArrayLike) -> NDArray[np.float64]:
        """T(z) [m1 g R1]."""
        return np.polynomial.polynomial.polyval(np.asarray(z, dtype=float), self.coefficients)

    def derivative(self, z: ArrayLike) -> NDArray[np.float64]:
        """dT/dz [m1 g]."""
        return np.polynomial.polynomial.polyval(np.asarray(z, dtype=float), self._dcoef)

    def __call__(self, z: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return (T(z), dT/dz(z))."""
        return self.value(z), self.derivative(z)

    def minimum_on(self, lo: float, hi: float) -> tuple[float, float]:
        """(min T, where) on [lo, hi]: endpoints and the real stationary points inside."""
        cand = [float(lo), float(hi)]
        d = np.polynomial.polynomial.polyder(self.coefficients)
        if len(d) > 1 and np.any(d[1:] != 0.0):
            for r in np.polynomial.polynomial.polyroots(d):
                if abs(r.imag) < 1e-12 and lo < r.real < hi:
                    cand.append(float(r.real))
        vals = [float(self.value(c)) for c in cand]
        i = int(np.argmin(vals))
        return vals[i], cand[i]


def ConstantTemperature(T: float) -> PolynomialTemperature:  # noqa: N802 (a profile factory)
    """Constant temperature profile T(z) = T, dT/dz = 0.

    Examples
    --------
    >>> [float(v) for v in ConstantTemperature(2.0)(1.0)]
    [2.0, 0.0]
    """
    return PolynomialTemperature((float(T),))


def LinearTemperature(a: float, b: float) -> PolynomialTemperature:  # noqa: N802
    """Linear temperature profile T(z) = a + b z.

    Examples
    --------
    >>> [float(v) for v in LinearTemperature(1.0, 0.5)(2.0)]
    [2.0, 0.5]
    """
    return PolynomialTemperature((float(a), float(b)))


def _refuse_nonpositive(profile: PolynomialTemperature, lo: float, hi: float, fit: str) -> None:
    tmin, where = profile.minimum_on(lo, hi)
    if not tmin > 0.0:
        raise ValueError(
            f"{fit}: the fitted temperature is non-physical: T = {tmin:.6g} <= 0 at z = "
            f"{where:.6g} within the fitted domain [{lo:.6g}, {hi:.6g}] (coefficients "
            f"{list(profile.coefficients)}); restrict the domain or use a lower-order fit"
        )


# ---------------------------------------------------------------------------------------------
# polynomial fit of a measured T(z)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PolynomialTemperatureFit:
    """Result of :func:`fit_temperature_polynomial`.

    Attributes
    ----------
    coefficients : numpy.ndarray, shape (degree + 1,)
        Increasing powers :math:`c_0, c_1, \\ldots`.
    covariance : numpy.ndarray, shape (degree + 1, degree + 1)
        Covariance of the coefficients.
    profile : PolynomialTemperature
        The fitted T(z), callable ``z -> (T, dT/dz)``.
    domain : tuple of float
        (min z, max z) of the data; T > 0 is guaranteed there.
    chi2 : float
        Weighted sum of squared residuals (unweighted when no ``T_se`` was given).
    dof : int
        Degrees of freedom, number of points minus degree + 1.
    """

    coefficients: NDArray[np.float64]
    covariance: NDArray[np.float64]
    profile: PolynomialTemperature
    domain: tuple[float, float]
    chi2: float
    dof: int

    @property
    def standard_errors(self) -> NDArray[np.float64]:
        """Standard errors of the coefficients."""
        return np.sqrt(np.diag(self.covariance))

    def band(self, z: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Fitted T(z) and its standard error from the covariance (for figures)."""
        z = np.asarray(z, dtype=float)
        V = z[..., None] ** np.arange(self.coefficients.size)
        var = np.einsum("...i,ij,...j->...", V, self.covariance, V)
        return V @ self.coefficients, np.sqrt(np.maximum(var, 0.0))


def fit_temperature_polynomial(
    z: ArrayLike, T: ArrayLike, T_se: ArrayLike | None = None, degree: int = 2
) -> PolynomialTemperatureFit:
    r"""Weighted least-squares polynomial fit of a measured granular temperature profile.

    .. math::

        \min_c \sum_j w_j\Bigl[T_j - \sum_{k=0}^{d} c_k z_j^k\Bigr]^2, \qquad
        \operatorname{cov}(c) = s^2\,(V^\mathsf{T} W V)^{-1},

    with :math:`V_{jk} = z_j^k`. With standard errors ``T_se`` the weights are
    :math:`w_j = 1/\sigma_j^2` and :math:`s^2 = 1` (the errors are taken as absolute); without
    them :math:`w_j = 1` and :math:`s^2 = \chi^2/(N-d-1)`, the residual variance. The paper fits a
    quadratic (Figs. 6, 11, 17; docs/theory.md §3.1).

    Parameters
    ----------
    z : array_like, shape (N,)
        Heights [R1].
    T : array_like, shape (N,)
        Measured temperatures [m1 g R1].
    T_se : array_like, shape (N,), optional
        Standard errors of ``T``; all positive.
    degree : int, optional
        Polynomial degree (default 2).

    Returns
    -------
    PolynomialTemperatureFit

    Raises
    ------
    ValueError
        If the inputs are inconsistent, there are too few points, or the fitted T is <= 0
        anywhere on [min z, max z].

    Examples
    --------
    >>> import numpy as np
    >>> z = np.linspace(0.0, 10.0, 11)
    >>> fit = fit_temperature_polynomial(z, 1.0 + 0.2 * z - 0.01 * z**2)
    >>> [round(float(c), 8) for c in fit.coefficients]
    [1.0, 0.2, -0.01]
    """
    name = "fit_temperature_polynomial"
    z = np.asarray(z, dtype=float).ravel()
    T = np.asarray(T, dtype=float).ravel()
    degree = int(degree)
    npar = degree + 1
    if z.shape != T.shape:
        raise ValueError(f"{name}: z and T must have the same length; got {z.size}, {T.size}")
    ok = np.isfinite(z) & np.isfinite(T)
    if T_se is not None:
        se = np.asarray(T_se, dtype=float).ravel()
        if se.shape != T.shape:
            raise ValueError(f"{name}: T_se must have the length of T")
        ok &= np.isfinite(se)
        if np.any(se[ok] <= 0.0):
            raise ValueError(f"{name}: standard errors must be positive")
        se = se[ok]
    z, T = z[ok], T[ok]
    if degree < 0 or z.size < npar + (0 if T_se is not None else 1):
        raise ValueError(
            f"{name}: {z.size} finite points cannot fit (and estimate errors of) a degree "
            f"{degree} polynomial"
        )
    coef, cov, chi2, dof = _weighted_polyfit(z, T, None if T_se is None else se, degree)
    profile = PolynomialTemperature(tuple(coef))
    lo, hi = float(z.min()), float(z.max())
    _refuse_nonpositive(profile, lo, hi, name)
    return PolynomialTemperatureFit(coef, cov, profile, (lo, hi), chi2, dof)


# ---------------------------------------------------------------------------------------------
# constant effective temperature from the slope of ln(n1/n2) (equal sizes)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LineFit:
    """Straight line y = intercept + slope z with standard errors (:func:`fit_ln_ratio_line`)."""

    slope: float
    slope_se: float
    intercept: float
    intercept_se: float
    covariance: NDArray[np.float64]
    chi2: float
    dof: int


def fit_ln_ratio_line(
    z: ArrayLike, ln_ratio: ArrayLike, ln_ratio_se: ArrayLike | None = None
) -> LineFit:
    r"""Least-squares line through a measured :math:`\ln(n_1/n_2)` profile (Figs. 4, 10).

    Weighted by :math:`1/\sigma^2` when ``ln_ratio_se`` is given (errors taken as absolute),
    unweighted with the residual variance otherwise (as :func:`fit_temperature_polynomial`).

    Parameters
    ----------
    z : array_like, shape (N,)
        Heights [R1].
    ln_ratio : array_like, shape (N,)
        :math:`\ln(n_1/n_2)` [-].
    ln_ratio_se : array_like, shape (N,), optional
        Its standard errors.

    Returns
    -------
    LineFit

    Examples
    --------
    >>> fit = fit_ln_ratio_line([0.0, 1.0, 2.0, 3.0], [1.0, 0.5, 0.0, -0.5])
    >>> round(fit.slope, 12)
    -0.5
    """
    z = np.asarray(z, dtype=float).ravel()
    y = np.asarray(ln_ratio, dtype=float).ravel()
    ok = np.isfinite(z) & np.isfinite(y)
    if ln_ratio_se is not None:
        ok &= np.isfinite(np.asarray(ln_ratio_se, dtype=float).ravel())
    zf = z[ok]
    if zf.size < 2 or np.ptp(zf) == 0.0:
        raise ValueError("fit_ln_ratio_line: need at least two distinct heights")
    if ln_ratio_se is None and zf.size < 3:
        raise ValueError("fit_ln_ratio_line: need three points to estimate errors without se")
    fit = _weighted_polyfit(
        zf, y[ok], None if ln_ratio_se is None else np.asarray(ln_ratio_se, float).ravel()[ok], 1
    )
    coef, cov, chi2, dof = fit
    return LineFit(
        float(coef[1]),
        float(np.sqrt(cov[1, 1])),
        float(coef[0]),
        float(np.sqrt(cov[0, 0])),
        cov,
        chi2,
        dof,
    )


def _weighted_polyfit(
    z: NDArray[np.float64], y: NDArray[np.float64], se: NDArray[np.float64] | None, degree: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, int]:
    """Weighted polynomial least squares, no physical checks: (coef, cov, chi2, dof).

    Weights 1/se (errors absolute) or unit weights with the covariance scaled by chi2/dof.
    """
    npar = degree + 1
    w = np.ones_like(y) if se is None else 1.0 / se
    if se is not None and np.any(se <= 0.0):
        raise ValueError("standard errors must be positive")
    V = z[:, None] ** np.arange(npar)
    A = V * w[:, None]
    coef, *_ = np.linalg.lstsq(A, y * w, rcond=None)
    resid = (y - V @ coef) * w
    chi2 = float(resid @ resid)
    dof = int(z.size - npar)
    _, s, vt = np.linalg.svd(A, full_matrices=False)
    cov = (vt.T / s**2) @ vt
    if se is None:
        cov = cov * chi2 / max(dof, 1)
    return coef, cov, chi2, dof


@dataclass(frozen=True)
class EffectiveTemperature:
    """A constant effective temperature with its standard error.

    Attributes
    ----------
    value : float
        :math:`\\bar T_{eff}` [m1 g R1].
    standard_error : float
        Its first-order propagated standard error.
    profile : PolynomialTemperature
        ``ConstantTemperature(value)``, for :func:`theory.equilibrium.chute_profile`.
    include_cos_beta : bool
        Whether gravity was projected normal to the base (g cos β).
    """

    value: float
    standard_error: float
    profile: PolynomialTemperature
    include_cos_beta: bool


def effective_temperature_from_slope(
    slope: float,
    slope_se: float,
    density_ratio: float,
    beta_deg: float,
    include_cos_beta: bool = True,
) -> EffectiveTemperature:
    r"""Constant effective temperature from the slope of :math:`\ln(n_1/n_2)` (equal sizes).

    .. math::

        \bar T_{eff} = -\frac{(1-\bar\rho)\cos\beta}{M_{fit}}, \qquad
        \sigma_{T} = \bar T_{eff}\,\frac{\sigma_M}{|M_{fit}|} \ \text{(first order)},

    from the equal-size line of Eq. 21 with the gravity component :math:`g\cos\beta` normal to
    the chute base (docs/theory.md §3.6: :math:`d\ln(n_1/n_2)/d\bar z = -(1-\bar m)\cos\beta/\bar T`
    at dT/dz = 0, and :math:`\bar m = \bar\rho` for equal sizes). **cos β is included by
    default** because the ODE that this T feeds (Eq. 27) has :math:`m_i g\cos\beta`; a T fitted
    without it and then used in Eq. 27 would not reproduce the measured slope. The paper's text
    writes :math:`M = -(1-\rho)/T` without cos β (docs/theory.md §7, Fig. 10, [U]);
    ``include_cos_beta=False`` gives that convention (larger by :math:`1/\cos\beta`, 1.095 at
    24°) for comparison with the paper's numbers.

    Parameters
    ----------
    slope : float
        Fitted slope :math:`M_{fit}` of :math:`\ln(n_1/n_2)` vs :math:`\bar z` [1/R1].
    slope_se : float
        Its standard error, non-negative.
    density_ratio : float
        :math:`\bar\rho = \rho_{s2}/\rho_{s1}` [-], not 1.
    beta_deg : float
        Chute inclination [degrees].
    include_cos_beta : bool, optional
        Project gravity normal to the base (default True).

    Returns
    -------
    EffectiveTemperature

    Raises
    ------
    ValueError
        If the slope is zero, ρ̄ = 1, or the result is T <= 0 (a slope whose sign contradicts
        the density ratio: heavy particles above light ones cannot be an equilibrium of Eq. 27
        at constant T).

    Examples
    --------
    >>> t = effective_temperature_from_slope(-0.5, 0.01, 0.5, 0.0)
    >>> round(t.value, 12), round(t.standard_error, 12)
    (1.0, 0.02)
    """
    name = "effective_temperature_from_slope"
    slope, slope_se, rho = float(slope), float(slope_se), float(density_ratio)
    if not (math.isfinite(slope) and math.isfinite(slope_se) and slope_se >= 0.0):
        raise ValueError(f"{name}: slope and a non-negative slope_se must be finite")
    if slope == 0.0 or rho == 1.0:
        raise ValueError(f"{name}: needs a nonzero slope and density_ratio != 1")
    cosb = math.cos(math.radians(float(beta_deg))) if include_cos_beta else 1.0
    T = -(1.0 - rho) * cosb / slope
    if not T > 0.0:
        raise ValueError(
            f"{name}: non-physical effective temperature T = {T:.6g} <= 0 (slope {slope:.6g}, "
            f"density_ratio {rho:g}) on the whole domain: the light species is enriched at the "
            "bottom, which no constant T can produce"
        )
    return EffectiveTemperature(
        T, T * slope_se / abs(slope), ConstantTemperature(T), include_cos_beta
    )


# ---------------------------------------------------------------------------------------------
# linear effective temperature fitted through the theory (size segregation)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinearTemperatureFit:
    """Result of :func:`fit_linear_effective_temperature`.

    Attributes
    ----------
    a, b : float
        :math:`\\bar T = a + b\\bar z` [m1 g R1], [m1 g].
    a_se, b_se : float
        Standard errors.
    covariance : numpy.ndarray, shape (2, 2)
        Covariance of (a, b).
    profile : PolynomialTemperature
        ``LinearTemperature(a, b)``.
    ln_ratio : numpy.ndarray
        The theory's :math:`\\ln(n_1/n_2)` at the data heights with the fitted T.
    domain : tuple of float
        Heights on which T > 0 is guaranteed: the data range and z0.
    chi2 : float
        Weighted sum of squared residuals.
    dof : int
        Number of points minus 2.
    nfev : int
        Number of profile solves of the optimiser.
    """

    a: float
    b: float
    a_se: float
    b_se: float
    covariance: NDArray[np.float64]
    profile: PolynomialTemperature
    ln_ratio: NDArray[np.float64]
    domain: tuple[float, float]
    chi2: float
    dof: int
    nfev: int = field(default=0)


def fit_linear_effective_temperature(
    z: ArrayLike,
    ln_ratio: ArrayLike,
    ln_ratio_se: ArrayLike | None,
    z0: float,
    n0: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    beta_deg: float,
    *,
    initial: tuple[float, float] | None = None,
    temperature_diffusion: bool = True,
    pressure_diffusion: bool = True,
    closure: str = "enskog",
    t_floor: float = 1e-6,
) -> LinearTemperatureFit:
    r"""Fit :math:`\bar T = a + b\bar z` so that the chute theory matches a measured ln(n1/n2).

    .. math::

        \min_{a,b}\ \sum_j \left[\frac{\ln\dfrac{n_1}{n_2}\Big|_{\text{Eq. 27},\,T=a+bz}(z_j)
            - \ln\dfrac{n_1}{n_2}\Big|_j}{\sigma_j}\right]^2 ,

    solved with ``scipy.optimize.least_squares`` (trust-region reflective). The profile is
    :func:`theory.equilibrium.chute_profile` from :math:`n_i(z_0) = n_{i0}`. The optimiser works
    with the temperatures at the two ends of the domain, bounded below by ``t_floor``, so every
    trial T is positive on the whole domain; a fit that ends on that bound is refused. The
    covariance is :math:`(J^\mathsf{T}J)^{-1}` of the weighted residuals (errors taken as
    absolute), times :math:`\chi^2/(N-2)` when ``ln_ratio_se`` is None (unit weights), mapped
    linearly to (a, b). Used for the DEM size-segregation runs (Fig. 20), where the paper fits
    a linear T with b > 0.

    Parameters
    ----------
    z : array_like, shape (N,)
        Heights of the measured points [R1].
    ln_ratio : array_like, shape (N,)
        Measured :math:`\ln(n_1/n_2)`.
    ln_ratio_se : array_like, shape (N,) or None
        Its standard errors (positive), or None for an unweighted fit.
    z0 : float
        Height of the boundary condition [R1].
    n0 : array_like, shape (2,)
        Number densities at ``z0`` [R1^-3].
    radii, masses : array_like, shape (2,)
        Radii [R1] and masses [m1].
    beta_deg : float
        Chute inclination [degrees].
    initial : (float, float), optional
        Starting (a, b). Default: b = 0 and a from the mean slope of the data with the
        ideal-gas line, or 1 if that is not positive.
    temperature_diffusion, pressure_diffusion : bool, optional
        Ablations, passed to ``chute_profile``.
    closure : str, optional
        Thermal-diffusion closure, passed to ``chute_profile``.
    t_floor : float, optional
        Lower bound of the temperatures at the domain ends during the search.

    Returns
    -------
    LinearTemperatureFit

    Raises
    ------
    ValueError
        If the best fit needs T <= 0 on the domain, a profile solve fails (e.g. close
        packing), or the inputs are inconsistent.
    """
    name = "fit_linear_effective_temperature"
    z = np.asarray(z, dtype=float).ravel()
    y = np.asarray(ln_ratio, dtype=float).ravel()
    if z.shape != y.shape:
        raise ValueError(f"{name}: z and ln_ratio must have the same length")
    ok = np.isfinite(z) & np.isfinite(y)
    if ln_ratio_se is not None:
        se = np.asarray(ln_ratio_se, dtype=float).ravel()
        if se.shape != y.shape:
            raise ValueError(f"{name}: ln_ratio_se must have the length of ln_ratio")
        ok &= np.isfinite(se)
        if np.any(se[ok] <= 0.0):
            raise ValueError(f"{name}: standard errors must be positive")
        w = 1.0 / se[ok]
    else:
        w = np.ones(int(ok.sum()))
    z, y = z[ok], y[ok]
    if z.size < 3 or np.ptp(z) == 0.0:
        raise ValueError(f"{name}: need at least three points at two or more heights")
    masses_a = np.asarray(masses, dtype=float)
    lo, hi = float(min(z.min(), z0)), float(max(z.max(), z0))
    span = hi - lo
    cosb = math.cos(math.radians(float(beta_deg)))

    if initial is None:
        line = fit_ln_ratio_line(z, y, None if ln_ratio_se is None else 1.0 / w)
        t_guess = -(masses_a[0] - masses_a[1]) * cosb / line.slope if line.slope != 0 else -1.0
        initial = (t_guess if 0.0 < t_guess < 1e3 else 1.0, 0.0)
    a0, b0 = (float(v) for v in initial)
    x0 = np.array([a0 + b0 * lo, a0 + b0 * hi])
    if np.any(x0 <= t_floor):
        raise ValueError(f"{name}: the initial T = {a0} + {b0} z is not positive on the domain")

    def to_ab(x: NDArray[np.float64]) -> tuple[float, float]:
        b = (x[1] - x[0]) / span
        return float(x[0] - b * lo), float(b)

    def model(x: NDArray[np.float64]) -> NDArray[np.float64]:
        a, b = to_ab(x)
        n = chute_profile(
            z,
            z0,
            n0,
            radii,
            masses,
            LinearTemperature(a, b),
            beta_deg=beta_deg,
            temperature_diffusion=temperature_diffusion,
            pressure_diffusion=pressure_diffusion,
            closure=closure,
        )
        return np.log(n[0] / n[1])

    def residuals(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return (model(x) - y) * w

    try:
        res = least_squares(
            residuals,
            x0,
            jac="2-point",
            diff_step=1e-5,  # profiles solved to ~1e-10: J to ~1e-5 (truncation and noise)
            bounds=([t_floor, t_floor], [np.inf, np.inf]),
            x_scale="jac",
            xtol=1e-12,
            ftol=1e-12,
            gtol=1e-12,
        )
    except ProfileError as err:
        raise ValueError(f"{name}: a trial profile failed on [{lo:g}, {hi:g}]: {err}") from err
    if not res.success:
        raise ValueError(f"{name}: least_squares did not converge ({res.message})")
    if np.any(res.active_mask != 0) or np.any(res.x <= t_floor * (1.0 + 1e-6)):
        raise ValueError(
            f"{name}: the best fit needs T <= {t_floor:g} on the domain [{lo:g}, {hi:g}] "
            f"(end temperatures {res.x.tolist()}): non-physical; check the data or the domain"
        )
    a, b = to_ab(res.x)
    J = res.jac
    chi2 = float(res.fun @ res.fun)
    dof = int(z.size - 2)
    _, s, vt = np.linalg.svd(J, full_matrices=False)
    cov_x = (vt.T / s**2) @ vt
    if ln_ratio_se is None:
        cov_x = cov_x * chi2 / max(dof, 1)
    # (a, b) = G x with b = (x1 - x0)/span, a = x0 - b lo
    G = np.array([[1.0 + lo / span, -lo / span], [-1.0 / span, 1.0 / span]])
    cov = G @ cov_x @ G.T
    cov = 0.5 * (cov + cov.T)
    profile = LinearTemperature(a, b)
    _refuse_nonpositive(profile, lo, hi, name)
    return LinearTemperatureFit(
        a,
        b,
        float(np.sqrt(cov[0, 0])),
        float(np.sqrt(cov[1, 1])),
        cov,
        profile,
        model(res.x),
        (lo, hi),
        chi2,
        dof,
        int(res.nfev),
    )
