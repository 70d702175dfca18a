"""Theory profiles for a simulated case: boundary densities from the simulation, then Eq. 11.

This module is the bridge the workflow calls: it reads a binned profile table, estimates
n_i(z0) there (Eq. 12) and integrates the equilibrium ODE up and down from z0.

Every theory curve inherits the errors of its measured inputs: the boundary densities n_i(z0)
and, for the chute theory, the parameters of the temperature profile. :func:`theory_errors`
propagates them to first order (delta method, :func:`granseg.stats.delta_method`) into the
columns ``n1_se``, ``n2_se``, ``ln_ratio_se`` of the theory tables and into the standard errors
of the variants' ln(n1/n2) slopes (docs/theory.md §3.8).
"""

from __future__ import annotations

import contextlib
import logging
import math
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis.comparison.agreement import line_slope, ln_ratio_slope, well_measured
from analysis.observables.profiles import read_profile_blocks
from granseg.io import atomic_write_json, atomic_write_text
from granseg.stats import delta_method
from theory import ghd
from theory.ablations import chute_variants
from theory.equilibrium import (
    isothermal_profile,
    number_ratio_line,
    slab_volume_fraction,
    solve_with_truncation,
)
from theory.fits import (
    PolynomialTemperature,
    effective_temperature_from_slope,
    fit_linear_effective_temperature,
    fit_temperature_polynomial,
)
from theory.thermo import volume_fraction

__all__ = [
    "boundary_densities",
    "isothermal_prediction",
    "chute_prediction",
    "slab_volume_fraction",
    "theory_errors",
    "ERROR_REL_STEP",
    "SE_COLUMNS",
    "GHD_VARIANTS",
    "temperature_ratio_comparison",
]

log = logging.getLogger(__name__)

#: Relative finite-difference step of the error propagation (:func:`granseg.stats.delta_method`):
#: an input x is shifted by ±1e-4·max(|x|, SE(x)). The profiles are solved to a relative 1e-10,
#: so the difference quotients carry ~1e-6 of round-off and ~1e-8 of truncation error.
ERROR_REL_STEP = 1e-4

#: Standard-error columns that the theory tables gain (NaN where the value is NaN).
SE_COLUMNS = ("n1_se", "n2_se", "ln_ratio_se")

#: What the sidecars record about the propagation.
_ERROR_NOTE = {
    "method": "delta method: J Sigma J^T, J by central differences (granseg.stats.delta_method)",
    "relative_step": ERROR_REL_STEP,
    "assumption": "n1(z0) and n2(z0) independent of each other and of the temperature "
    "parameters (Sigma block-diagonal); the temperature parameters with their fit covariance",
}


@contextlib.contextmanager
def _quiet_truncation() -> Iterator[None]:
    """Silence the truncation warning of the shifted solves (the central solve has logged it)."""
    logger = logging.getLogger("theory.equilibrium")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


def theory_errors(
    solve: Callable[[np.ndarray, np.ndarray], np.ndarray],
    z: np.ndarray,
    n0: np.ndarray,
    n0_se: np.ndarray,
    t_params: np.ndarray | None = None,
    t_cov: np.ndarray | None = None,
    slope_range: tuple[float, float] | None = None,
    rel_step: float = ERROR_REL_STEP,
    slope_fit: Mapping[str, Any] | None = None,
) -> tuple[pd.DataFrame, float]:
    r"""Standard errors of a theory profile from the errors of its inputs (delta method).

    The inputs are the boundary densities :math:`n_{i0} = n_i(z_0)` with standard errors
    ``n0_se`` and the parameters θ of the temperature profile with covariance ``t_cov`` (the
    three coefficients of the quadratic fit of the measured T, the constant
    :math:`\bar T_{eff}`, or (a, b) of the linear effective T; none for the isothermal theory,
    whose T is imposed). Their covariance is taken block-diagonal,

    .. math::

        \Sigma = \mathrm{diag}(\sigma_{n_{10}}^2,\ \sigma_{n_{20}}^2) \oplus \Sigma_\theta ,

    i.e. **the two boundary densities are independent of each other and of the temperature
    parameters** (they come from different columns of the profile; the small covariance that
    shared frames induce is neglected, and a linear effective T fitted through the theory from
    the same n_i0 is treated as independent of them too). The outputs
    :math:`y = (n_1(z), n_2(z), \ln(n_1/n_2)(z), M)` on the theory grid, with M the slope of
    ln(n1/n2) over ``slope_range`` by the project's one slope estimator
    (:func:`analysis.comparison.agreement.line_slope`: at the simulation's bins with its weights
    when ``slope_fit`` is given, as :func:`chute_prediction` records ``variant_slopes``), get the
    covariance :math:`J\Sigma J^\mathsf{T}`, J by central differences with relative step
    ``rel_step`` (:func:`granseg.stats.delta_method`). This is first order in the input errors:
    for errors of a few per cent the neglected terms are of relative order
    :math:`(\sigma/x)^2`.

    Parameters
    ----------
    solve : callable
        ``solve(n0, theta) -> n``, shape (2, len(z)), NaN where there is no fluid solution.
    z : numpy.ndarray
        Heights of the theory grid [R1].
    n0, n0_se : numpy.ndarray
        Boundary densities and their standard errors, shape (2,) [R1^-3].
    t_params, t_cov : numpy.ndarray, optional
        Temperature parameters θ, shape (p,), and their covariance (p, p).
    slope_range : (float, float), optional
        Height range of the slope M; None: no slope.
    rel_step : float
        Relative finite-difference step.
    slope_fit : mapping, optional
        The simulation's bins and weights for M (``z_used``, ``weights`` of
        :func:`analysis.comparison.agreement.ln_ratio_slope`); None: equal weights on the grid.

    Returns
    -------
    errors : pandas.DataFrame
        ``n1_se``, ``n2_se``, ``ln_ratio_se`` at each z (NaN where the central value is NaN).
    slope_se : float
        Standard error of M (NaN when ``slope_range`` is None or the slope is undefined).
    """
    z = np.asarray(z, dtype=float)
    n0 = np.asarray(n0, dtype=float)
    theta = np.zeros(0) if t_params is None else np.asarray(t_params, dtype=float).ravel()
    t_cov = np.zeros((0, 0)) if t_cov is None else np.asarray(t_cov, dtype=float)
    m, k = len(z), theta.size
    cov = np.zeros((2 + k, 2 + k))
    cov[0, 0], cov[1, 1] = np.asarray(n0_se, dtype=float) ** 2
    cov[2:, 2:] = t_cov
    x = np.concatenate([n0, theta])

    def outputs(v: np.ndarray) -> np.ndarray:
        try:
            n = solve(v[:2], v[2:])
        except (ValueError, RuntimeError) as err:
            # an input one step away has no theory solution (e.g. a degenerate effective-T fit
            # whose SE exceeds its value drives T negative): the linearisation does not hold
            # there, and the errors it would give are undetermined
            log.warning("theory errors undetermined: a perturbed input fails (%s)", err)
            return np.full(3 * m + 1, np.nan)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.log(n[0] / n[1])
        slope = (
            line_slope(pd.DataFrame({"z": z, "ln_ratio": ratio}), *slope_range, slope_fit)
            if slope_range is not None
            else np.nan
        )
        return np.concatenate([n[0], n[1], ratio, [slope]])

    with _quiet_truncation(), np.errstate(invalid="ignore"):
        y, _, var = delta_method(outputs, x, cov, rel_step=rel_step, full=False)
        se = np.sqrt(np.maximum(var, 0.0))
    se[~np.isfinite(y)] = np.nan
    errors = pd.DataFrame({c: se[i * m : (i + 1) * m] for i, c in enumerate(SE_COLUMNS)})
    return errors, float(se[-1])


def boundary_densities(
    profiles: pd.DataFrame, z0: float, window: float, method: str = "fit"
) -> tuple[np.ndarray, np.ndarray]:
    r"""Estimate the number densities n_i(z0) of a simulation profile (the IC of Eq. 12).

    A weighted polynomial is fitted to :math:`\ln n_i` against z over the bins with
    :math:`|z - z_0| \le w` and evaluated at :math:`z_0`: a parabola when the window holds at
    least five bins, else a straight line. The weights are :math:`(n_i/\sigma_{n_i})^2`, the inverse
    variances of :math:`\ln n_i`. Fitting a window rather than reading one bin cuts the noise of the
    boundary value, which every theory point inherits; the parabola removes the bias a straight
    line has on a curved :math:`\ln n_i(z)` (for a window of ±1 R1 at T̄ = 1 the line is biased
    by about the statistical error of a 2×10⁴-sweep run).

    Parameters
    ----------
    profiles : pandas.DataFrame
        Columns ``z``, ``n1``, ``n2``, ``n1_se``, ``n2_se`` [R1, R1^-3].
    z0 : float
        Boundary height [R1].
    window : float
        Half-width w of the fitting window [R1].
    method : {"fit", "layer_mean"}
        ``"fit"`` as above; ``"layer_mean"``: the plain mean of n_i over the window, for layered
        chute flows where n_i oscillates with the particle layers and a fit through the
        oscillation is meaningless (take w = R1, one large diameter, one layer period).

    Returns
    -------
    n0, n0_se : numpy.ndarray
        Shape (2,): n_i(z0) and its standard error [R1^-3].

    Raises
    ------
    ValueError
        When fewer than two bins with particles of a species lie in the window.
    """
    sel = profiles[(profiles["z"] - z0).abs() <= window + 1e-9]
    if method == "layer_mean":
        if len(sel) < 2 or (sel[["n1", "n2"]] <= 0).all().any():
            raise ValueError(
                f"boundary densities: no particles of a species within {window} R1 of z0 = {z0} "
                "R1; move the case's z0 into the bed"
            )
        n0 = sel[["n1", "n2"]].mean().to_numpy()
        se = np.sqrt((sel[["n1_se", "n2_se"]] ** 2).sum().to_numpy()) / len(sel)
        return n0, se
    if method != "fit":
        raise ValueError(f"method must be 'fit' or 'layer_mean', got {method!r}")
    n0, se = np.empty(2), np.empty(2)
    for i, col in enumerate(("n1", "n2")):
        s = sel[sel[col] > 0]
        if len(s) < 2:
            raise ValueError(
                f"boundary densities: fewer than two bins with species {i + 1} within {window} R1 "
                f"of z0 = {z0} R1; move theory.z0 into the bed or widen theory.z0_window"
            )
        y = np.log(s[col].to_numpy())
        rel = (s[f"{col}_se"] / s[col]).to_numpy()
        bad = ~(np.isfinite(rel) & (rel > 0.0))
        if np.any(bad):
            zb = float(s["z"].to_numpy()[bad][0])
            raise ValueError(
                f"boundary densities: {col}_se at z = {zb:g} R1 is "
                f"{float(s[f'{col}_se'].to_numpy()[bad][0])!r}, not a positive finite standard "
                "error; "
                "the profile's block errors are missing (rerun bin_profiles with more frames)"
            )
        w = 1.0 / rel**2
        x = s["z"].to_numpy() - z0
        degree = 2 if len(s) >= 5 else 1
        a = np.vander(x, degree + 1, increasing=True)
        cov = np.linalg.inv(a.T @ (w[:, None] * a))
        coef = cov @ (a.T @ (w * y))
        n0[i] = np.exp(coef[0])
        se[i] = n0[i] * np.sqrt(cov[0, 0])
    return n0, se


def isothermal_prediction(
    profiles_csv: str | Path,
    out_csv: str | Path,
    out_meta: str | Path,
    *,
    radii: list[float],
    masses: list[float],
    temperature: float,
    z0: float,
    z0_window: float,
    z_max: float,
    dz: float = 0.05,
) -> pd.DataFrame:
    r"""Isothermal elastic theory profiles (Eq. 11) for one simulated case.

    Boundary densities come from :func:`boundary_densities`; the profile is integrated up and down
    from :math:`z_0` on a grid from the smallest particle's radius to ``z_max``. Where the downward
    branch reaches close packing the theory has no solution; the table then holds NaN below the
    lowest valid height, which the sidecar records. The analytic number ratio of Eq. 21 is added
    (exact for equal sizes, ideal-gas form otherwise).

    Parameters
    ----------
    profiles_csv : path
        Binned simulation profile (``analysis.observables.profiles`` table).
    out_csv, out_meta : path
        Theory table (columns ``z``, ``n1``, ``n2``, ``nu``, ``nu_slab``, ``ln_ratio``,
        ``ln_ratio_eq21``, and the standard errors ``n1_se``, ``n2_se``, ``ln_ratio_se``
        propagated from those of n_i(z0) by :func:`theory_errors`)
        and JSON sidecar (z0, n0 with errors, valid range).
    radii, masses : list of float
        [1, R̄] and [1, m̄] [R1, m1].
    temperature : float
        T̄ [-].
    z0, z0_window : float
        Boundary height and the half-width of its fitting window [R1].
    z_max : float
        Top of the grid [R1].
    dz : float
        Grid spacing [R1].

    Returns
    -------
    pandas.DataFrame
        The theory table.
    """
    profiles = pd.read_csv(profiles_csv)
    n0, n0_se = boundary_densities(profiles, z0, z0_window)
    z = np.arange(min(radii), z_max + 0.5 * dz, dz)

    def solve(n0_, _theta=None):
        return solve_with_truncation(
            lambda zz: isothermal_profile(zz, z0, n0_, radii, masses, temperature), z, z0
        )[0]

    n, z_valid = solve_with_truncation(
        lambda zz: isothermal_profile(zz, z0, n0, radii, masses, temperature), z, z0
    )
    errors, _ = theory_errors(solve, z, n0, n0_se)
    nu = np.where(np.isfinite(n[0]), volume_fraction(np.nan_to_num(n.T), np.asarray(radii)), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.log(n[0] / n[1])
    table = pd.DataFrame(
        {
            "z": z,
            "n1": n[0],
            "n2": n[1],
            "nu": nu,
            "nu_slab": slab_volume_fraction(z, n, radii),
            "ln_ratio": ratio,
            "ln_ratio_eq21": number_ratio_line(z, z0, n0, masses, temperature),
            **{c: errors[c].to_numpy() for c in SE_COLUMNS},
        }
    )
    atomic_write_text(out_csv, table.to_csv(index=False))
    meta = {
        "model": "isothermal elastic, BMCSL (Eq. 11)",
        "z0": z0,
        "z0_window": z0_window,
        "n0": n0.tolist(),
        "n0_se": n0_se.tolist(),
        "radii": list(radii),
        "masses": list(masses),
        "temperature": temperature,
        "z_lowest_valid": z_valid,
        "truncated_below": z_valid if z_valid > z.min() else None,
        "error_propagation": {**_ERROR_NOTE, "inputs": ["n0"]},
    }
    atomic_write_json(out_meta, meta)
    return table


def chute_prediction(
    profiles_csv: str | Path,
    out_csv: str | Path,
    out_variants: str | Path,
    out_meta: str | Path,
    *,
    radii: list[float],
    masses: list[float],
    density_ratio: float,
    beta_deg: float,
    temperature_mode: str,
    z0: float,
    z_max: float,
    max_relative_error: float,
    fit_z_min: float,
    closure: str = "enskog",
    dz: float = 0.05,
    restitution: float | list = 1.0,
    frictional: bool = False,
) -> pd.DataFrame:
    r"""Chute-flow theory profiles (Eq. 27) for one simulated chute case.

    The boundary densities n_i(z0) come from the simulation (:func:`boundary_densities`). The
    temperature profile is chosen by ``temperature_mode``:

    ``measured``
        a quadratic fit of the simulated mixture temperature T̄(z̄) over the well-measured bins
        above ``fit_z_min`` (paper Figs. 5-7, 15-17); variants: full theory, no temperature
        diffusion (B_i = 0), no pressure diffusion.
    ``effective_constant``
        :math:`\bar T_{eff} = -(1-\bar\rho)\cos\beta/M` from the fitted slope M of ln(n1/n2)
        (equal sizes, Figs. 9-10); variants: effective T, and the full theory with the measured
        (quadratic) T, whose slope the paper finds much steeper than the simulation's.
    ``effective_linear``
        :math:`\bar T = a + b\bar z` fitted by least squares of the theory's ln(n1/n2) to the
        simulated one (Figs. 19-20); variants: effective T, and the theory with the measured T.

    Parameters
    ----------
    profiles_csv : path
        Binned chute profile (with ``T``, ``T_se`` and the ln-ratio columns).
    out_csv, out_variants, out_meta : path
        Main theory table (the case's temperature mode, full theory; the columns of
        :func:`isothermal_prediction` and ``T``), long table of every variant (with
        ``variant``), and JSON sidecar with the temperature fits (coefficients, covariances,
        effective temperatures) and slopes. Both tables carry ``n1_se``, ``n2_se``,
        ``ln_ratio_se``, propagated from the errors of n_i(z0) and of the variant's temperature
        parameters (:func:`theory_errors`); the sidecar's ``variant_slopes`` {variant: slope of
        ln(n1/n2) over ``variant_slopes_z_range``} has its standard errors in
        ``variant_slopes_se``.
    radii, masses : list of float
        [1, R̄] and [1, m̄].
    density_ratio : float
        ρ̄ (for the effective temperature of equal sizes).
    beta_deg : float
        Chute inclination [deg].
    temperature_mode : {"measured", "effective_constant", "effective_linear"}
    z0 : float
        Boundary height [R1]; n_i(z0) is the mean over z0 ± 1 R1 (layer average).
    z_max : float
        Top of the theory grid [R1].
    max_relative_error : float
        Bins with a larger relative error of n_i stay out of the fits.
    fit_z_min : float
        Lowest bin centre used by the temperature and slope fits [R1].
    closure : str
        Thermal-diffusion closure (theory.transport).
    dz : float
        Grid spacing [R1].
    restitution : float or list
        Particle-particle restitution (scalar or 2x2) for the inelastic GHD variants: every
        mode adds ``ghd, HCS T1/T2`` (the local homogeneous-cooling-state ratio) and
        ``ghd, measured T1/T2`` (the measured bulk ratio imposed), both with the measured T
        (docs/theory.md §12.5). The sidecar's ``temperature_ratio`` has the measured
        T1/T2(z) beside the HCS prediction at the measured densities, and ``ghd_validity``
        the plain statements of :func:`theory.ghd.validity`.
    frictional : bool
        The particles are rough (DEM): recorded among the GHD validity statements.

    Returns
    -------
    pandas.DataFrame
        The main theory table.
    """
    profiles = pd.read_csv(profiles_csv)
    # chute beds are layered throughout: average n_i over one large diameter around z0
    n0, n0_se = boundary_densities(profiles, z0, 1.0, method="layer_mean")
    ok = _temperature_bins(profiles, max_relative_error, fit_z_min, profiles_csv)
    sel = profiles[ok]
    tfit = fit_temperature_polynomial(sel["z"], sel["T"], sel["T_se"], degree=2)
    z_lo, z_hi = float(sel["z"].min()), float(sel["z"].max())
    z = _theory_grid(tfit, z_lo, min(z_max, z_hi + 2.0), dz)
    meta = _chute_meta(temperature_mode, closure, beta_deg, z0, n0, n0_se, radii, masses, tfit)
    case = {
        "profiles": profiles,
        "blocks": read_profile_blocks(profiles_csv),  # per-block n_i: block SE of the slope
        "ok": ok,
        "measured": tfit.profile,
        "measured_cov": np.asarray(tfit.covariance),
        "z0": z0,
        "n0": n0,
        "radii": radii,
        "masses": masses,
        "density_ratio": density_ratio,
        "beta_deg": beta_deg,
        "max_relative_error": max_relative_error,
        "fit_z_min": fit_z_min,
        "closure": closure,
    }
    if temperature_mode not in _VARIANTS_OF_MODE:
        raise ValueError(
            f"temperature_mode must be measured, effective_constant or effective_linear; got "
            f"{temperature_mode!r}"
        )
    variants = _VARIANTS_OF_MODE[temperature_mode](case, meta)
    table = chute_variants(
        z, z0, n0, radii, masses, beta_deg, {k: _spec(v) for k, v in variants.items()}, closure
    )
    ghd_variants, ghd_tables = _ghd_variants(case, meta, restitution, frictional, z, z0, n0, tfit)
    variants.update(ghd_variants)
    table = pd.concat([table, *ghd_tables], ignore_index=True)
    slope_fit = _slope_bins(case)
    slope_range = (slope_fit["z_lo"], slope_fit["z_hi"]) if slope_fit else (z_lo, z_hi)
    table, slopes_se = _chute_errors(table, variants, case, z, n0_se, slope_range, slope_fit)
    main_label = next(iter(variants))
    main = table[table["variant"] == main_label].drop(columns="variant").reset_index(drop=True)
    main["ln_ratio_eq21"] = number_ratio_line(
        main["z"], z0, n0, masses, float(tfit.profile.value(z0)), math.cos(math.radians(beta_deg))
    )
    main = main[[c for c in main.columns if c not in SE_COLUMNS] + list(SE_COLUMNS)]
    slopes = _variant_slopes(table, *slope_range, slope_fit)
    meta["variant_slopes"] = slopes
    meta["variant_slopes_se"] = {k: slopes_se[k] for k in slopes}
    meta["variant_slopes_z_range"] = list(slope_range)
    meta["variant_slopes_bins"] = (
        {k: slope_fit[k] for k in ("z_used", "weights")} if slope_fit else None
    )
    meta["error_propagation"] = {
        **_ERROR_NOTE,
        "inputs": {
            k: ["n0", _T_PARAMETERS.get(len(v[0].coefficients), "temperature coefficients")]
            + (["measured T1/T2 (temperature_ratio measured_se)"] if _imposes_ratio(v) else [])
            for k, v in variants.items()
        },
    }
    atomic_write_text(out_csv, main.to_csv(index=False))
    atomic_write_text(out_variants, table.to_csv(index=False))
    atomic_write_json(out_meta, meta)
    return main


#: The temperature parameters of a variant, by their number (sidecar wording).
_T_PARAMETERS = {
    1: "T_eff (effective_temperature standard_error)",
    2: "a, b of the linear effective T (effective_temperature covariance)",
    3: "quadratic coefficients of the measured T (temperature_fit covariance)",
}


def _chute_errors(
    table: pd.DataFrame,
    variants: dict[str, tuple],
    case: dict[str, Any],
    z: np.ndarray,
    n0_se: np.ndarray,
    slope_range: tuple[float, float],
    slope_fit: Mapping[str, Any] | None = None,
) -> tuple[pd.DataFrame, dict[str, float]]:
    """The variants' table with the propagated standard errors, and each variant's slope SE.

    Each variant's inputs are n_i(z0) and the coefficients of its temperature profile (a
    :class:`theory.fits.PolynomialTemperature`) with the covariance its fit gave
    (:func:`theory_errors`).
    """
    out, slopes_se = [], {}
    for label, variant in variants.items():
        temperature, tdiff, pdiff, t_cov = variant[:4]
        options = dict(_spec(variant)[3]) if len(variant) > 4 else {}
        theta0 = np.asarray(temperature.coefficients, dtype=float)
        cov = np.asarray(t_cov, dtype=float)
        k = theta0.size
        if _imposes_ratio(variant):
            ratio_se = variant[4]["temperature_ratio_se"]
            # an imposed measured T1/T2 is one more input, independent of the T fit
            theta0 = np.append(theta0, options["temperature_ratio"])
            cov = np.block([[cov, np.zeros((k, 1))], [np.zeros((1, k)), np.array([[ratio_se**2]])]])

        def solve(n0_, theta, label=label, tdiff=tdiff, pdiff=pdiff, options=options, k=k):
            opts = dict(options)
            if len(theta) > k:
                opts["temperature_ratio"] = float(theta[k])
            spec = {label: (PolynomialTemperature(tuple(theta[:k])), tdiff, pdiff, opts)}
            t = chute_variants(
                z,
                case["z0"],
                n0_,
                case["radii"],
                case["masses"],
                case["beta_deg"],
                spec,
                case["closure"],
            )
            return t[["n1", "n2"]].to_numpy().T

        g = table[table["variant"] == label]
        errors, slopes_se[label] = theory_errors(
            solve, z, case["n0"], n0_se, theta0, cov, slope_range, slope_fit=slope_fit
        )
        out.append(pd.concat([g.reset_index(drop=True), errors], axis=1))
    return pd.concat(out, ignore_index=True), slopes_se


def _temperature_bins(
    profiles: pd.DataFrame, max_relative_error: float, fit_z_min: float, source
) -> np.ndarray:
    """Bins of the temperature and slope fits: well measured, above ``fit_z_min``, with a T."""
    ok = well_measured(profiles, max_relative_error) & (profiles["z"] >= fit_z_min).to_numpy()
    ok &= np.isfinite(profiles["T"].to_numpy()) & (profiles["T_se"].to_numpy() > 0)
    if ok.sum() < 4:
        raise ValueError(
            f"chute theory: only {int(ok.sum())} well-measured bins above z = {fit_z_min} R1 in "
            f"{source}; run longer or lower theory.z0 / the case's agreement height"
        )
    return ok


def _theory_grid(tfit, z_lo: float, z_top: float, dz: float) -> np.ndarray:
    """Heights of the theory: z_lo … z_top, cut to the fit's domain if T̄ ≤ 0 somewhere on it."""
    z = np.arange(z_lo, z_top + 0.5 * dz, dz)
    if tfit.profile.minimum_on(float(z[0]), float(z[-1]))[0] <= 0:
        z = z[(z >= tfit.domain[0]) & (z <= tfit.domain[1])]
    return z


def _chute_meta(
    temperature_mode, closure, beta_deg, z0, n0, n0_se, radii, masses, tfit
) -> dict[str, Any]:
    """The sidecar's model, boundary densities and measured-temperature fit."""
    return {
        "model": "chute equilibrium, Eq. 27 (docs/theory.md §3.6), revised-Enskog first Sonine",
        "temperature_mode": temperature_mode,
        "closure": closure,
        "beta_deg": beta_deg,
        "z0": z0,
        "n0_method": "mean over z0 +- 1 R1 (one large diameter, one layer period)",
        "n0": n0.tolist(),
        "n0_se": n0_se.tolist(),
        "radii": list(radii),
        "masses": list(masses),
        "temperature_fit": {
            "degree": 2,
            "coefficients": tfit.coefficients.tolist(),
            "covariance": tfit.covariance.tolist(),
            "chi2": tfit.chi2,
            "dof": tfit.dof,
            "domain": list(tfit.domain),
        },
    }


# Each variant: label -> (temperature profile, temperature_diffusion, pressure_diffusion,
# covariance of the profile's coefficients[, chute_profile options]); all but the covariance
# go to chute_variants (:func:`_spec`).
def _imposes_ratio(variant: tuple) -> bool:
    """Whether a variant imposes a measured T1/T2 with an SE (a further error input)."""
    return len(variant) > 4 and variant[4].get("temperature_ratio_se") is not None


def _spec(variant: tuple) -> tuple:
    """The chute_variants entry of a variant: its tuple without the covariance (and without
    the options that only the error propagation reads)."""
    if len(variant) < 5:
        return variant[:3]
    options = {k: v for k, v in variant[4].items() if k != "temperature_ratio_se"}
    return (*variant[:3], options)


#: Labels of the GHD variants (column stem of the inelastic-theory figure -> variant label).
GHD_VARIANTS = {
    "ghd_hcs": f"{ghd.VARIANT_PREFIX}, HCS T1/T2",
    "ghd_measured": f"{ghd.VARIANT_PREFIX}, measured T1/T2",
}


def _ghd_variants(
    case, meta, restitution, frictional, z, z0, n0, tfit
) -> tuple[dict[str, tuple], list[pd.DataFrame]]:
    """The GHD variants with the measured T and their solved tables; the T1/T2 comparison and
    the validity statements go into the sidecar.

    ``ghd, HCS T1/T2`` takes the local HCS ratio, ``ghd, measured T1/T2`` the measured bulk
    ratio, whose SE joins the propagated errors (``temperature_ratio_se``,
    :func:`_chute_errors`). A variant without a solution on the grid (e.g. where the
    first-Sonine thermal diffusion coefficient diverges at strong inelasticity) is left out
    and named in the sidecar's ``ghd_failed``.
    """
    e = ghd.restitution_matrix(restitution)
    profiles = case["profiles"][case["ok"]]
    ratio = temperature_ratio_comparison(profiles, case["radii"], case["masses"], e)
    meta["temperature_ratio"] = ratio
    meta["restitution"] = e.tolist()
    sel = profiles[(profiles["n1"] > 0) & (profiles["n2"] > 0)]
    T, dT = tfit.profile(sel["z"].to_numpy())
    meta["ghd_validity"] = ghd.validity(
        sel[["n1", "n2"]].to_numpy(),
        case["radii"],
        dT / np.maximum(T, 1e-300),
        frictional=frictional,
        nu=sel["nu"].to_numpy() if "nu" in sel else None,
    )
    measured, cov = case["measured"], case["measured_cov"]
    options = {"closure": "ghd", "restitution": e}
    candidates = {GHD_VARIANTS["ghd_hcs"]: (measured, True, True, cov, options)}
    if math.isfinite(ratio["measured"]):
        candidates[GHD_VARIANTS["ghd_measured"]] = (
            measured, True, True, cov,
            {**options, "temperature_ratio": ratio["measured"],
             "temperature_ratio_se": ratio["measured_se"]},
        )  # fmt: skip
    out, tables, failed = {}, [], {}
    for label, v in candidates.items():
        try:
            tables.append(
                chute_variants(
                    z,
                    z0,
                    n0,
                    case["radii"],
                    case["masses"],
                    case["beta_deg"],
                    {label: _spec(v)},
                    "none",
                )  # fmt: skip
            )
            out[label] = v
        except ValueError as err:
            log.warning("chute theory: variant %r has no solution: %s", label, err)
            failed[label] = str(err)
    meta["ghd_failed"] = failed
    return out, tables


def temperature_ratio_comparison(
    profiles: pd.DataFrame, radii, masses, restitution, smoothing: float = 2.0
) -> dict[str, Any]:
    r"""Measured species-temperature ratio T1/T2 against the GHD (HCS) prediction.

    Per bin the measured ratio is :math:`r_b = T_{1,b}/T_{2,b}` and the prediction the HCS
    ratio (:func:`theory.ghd.homogeneous_cooling_state`) at the bin's densities averaged over
    ``smoothing`` R1 (one large diameter: a layered dense bed has single bins of point
    densities beyond close packing). The bulk values are means over the bins weighted by the
    pairs they hold, :math:`w_b = n_{1,b}n_{2,b}/(n_{1,b}+n_{2,b})`, measured and predicted
    alike (a ratio of particle-weighted species temperatures would mix non-equipartition with
    segregation in a temperature gradient); the measured SE propagates the bins' block SEs of
    :math:`T_i` (bins taken as independent).

    Parameters
    ----------
    profiles : pandas.DataFrame
        Binned profile rows (``z``, ``n1``, ``n2``, ``T1``, ``T1_se``, ``T2``, ``T2_se``) of
        the comparison range.
    radii, masses : sequence of float
    restitution : float or array_like
        Pair restitution.
    smoothing : float
        Width of the running mean of the densities for the prediction [R1].

    Returns
    -------
    dict
        ``measured``, ``measured_se``, ``predicted`` (bulk), and per bin ``z``,
        ``measured_bins``, ``measured_bins_se``, ``predicted_bins``.
    """
    cols = ["z", "n1", "n2", "T1", "T1_se", "T2", "T2_se"]
    nan = float("nan")
    empty = {"measured": nan, "measured_se": nan, "predicted": nan, "z": []}
    if not set(cols) <= set(profiles.columns):
        return empty
    p = profiles[cols].dropna()
    p = p[(p["n1"] > 0) & (p["n2"] > 0) & (p["T1"] > 0) & (p["T2"] > 0)]
    if len(p) == 0:
        return empty
    n1, n2 = p["n1"].to_numpy(), p["n2"].to_numpy()
    T1, T2 = p["T1"].to_numpy(), p["T2"].to_numpy()
    s1, s2 = p["T1_se"].to_numpy(), p["T2_se"].to_numpy()
    rb = T1 / T2
    rb_se = rb * np.hypot(s1 / T1, s2 / T2)
    w = n1 * n2 / (n1 + n2)
    measured = float(np.sum(w * rb) / w.sum())
    measured_se = float(math.sqrt(np.sum((w * rb_se) ** 2)) / w.sum())
    z = p["z"].to_numpy()
    near = np.abs(z[:, None] - z[None, :]) <= 0.5 * smoothing + 1e-9
    ns = np.stack([near @ n1, near @ n2], axis=1) / near.sum(axis=1)[:, None]
    per_bin = np.full(len(p), nan)
    fluid = volume_fraction(ns, np.asarray(radii, dtype=float)) < 0.64
    if fluid.any():
        per_bin[fluid] = ghd.homogeneous_cooling_state(ns[fluid], radii, masses, restitution).ratio
    ok = np.isfinite(per_bin)
    predicted = float(np.sum(w[ok] * per_bin[ok]) / w[ok].sum()) if ok.any() else nan
    return {
        "measured": measured,
        "measured_se": measured_se,
        "predicted": predicted,
        "z": z.tolist(),
        "measured_bins": rb.tolist(),
        "measured_bins_se": rb_se.tolist(),
        "predicted_bins": per_bin.tolist(),
        "weighting": "bins weighted by n1 n2/(n1 + n2), independent in the SE; the "
        f"prediction at densities averaged over {smoothing:g} R1",
    }


# Each variant: label -> (temperature profile, temperature_diffusion, pressure_diffusion,
# covariance of the profile's coefficients); see _spec.
def _measured_variants(case: dict[str, Any], meta: dict[str, Any]) -> dict[str, tuple]:
    """``measured``: full theory, no temperature diffusion, no pressure diffusion."""
    measured, cov = case["measured"], case["measured_cov"]
    return {
        "full": (measured, True, True, cov),
        "no temperature diffusion": (measured, False, True, cov),
        "no pressure diffusion": (measured, True, False, cov),
    }


def _effective_constant_variants(case: dict[str, Any], meta: dict[str, Any]) -> dict[str, tuple]:
    """``effective_constant``: T̄_eff = −(1−ρ̄)cosβ/M from the slope M, and the measured T."""
    slope = ln_ratio_slope(
        case["profiles"],
        case["max_relative_error"],
        z_min=case["fit_z_min"],
        blocks=case.get("blocks"),
    )
    teff = effective_temperature_from_slope(
        slope["slope"],
        slope["slope_se"],
        case["density_ratio"],
        case["beta_deg"],
        include_cos_beta=True,
    )
    meta["ln_ratio_slope"] = slope
    meta["effective_temperature"] = {
        "value": teff.value,
        "standard_error": teff.standard_error,
        "definition": "T_eff = -(1 - rho) cos(beta) / M (cos beta included: the chute's "
        "normal gravity is g cos(beta))",
    }
    return {
        "effective T": (teff.profile, True, True, np.array([[teff.standard_error**2]])),
        "measured T": (case["measured"], True, True, case["measured_cov"]),
    }


def _effective_linear_variants(case: dict[str, Any], meta: dict[str, Any]) -> dict[str, tuple]:
    """``effective_linear``: T̄ = a + b z̄ fitted to the simulated ln(n1/n2), and the measured T."""
    profiles = case["profiles"]
    prof = profiles[case["ok"] & np.isfinite(profiles["ln_ratio"]).to_numpy()]
    definition = "T = a + b z fitted by least squares of the theory's ln(n1/n2)"
    try:
        lin = fit_linear_effective_temperature(
            prof["z"],
            prof["ln_ratio"],
            prof["ln_ratio_se"],
            case["z0"],
            case["n0"],
            case["radii"],
            case["masses"],
            case["beta_deg"],
            closure=case["closure"],
        )
    except ValueError as err:
        # e.g. a bed at nu ~ 0.6 whose segregation only a trial T that packs it beyond
        # random close packing could reproduce: no linear effective T exists in the fluid
        # theory. Reported, and the measured-T theory is drawn alone.
        log.warning("chute theory: no linear effective temperature: %s", err)
        meta["effective_temperature"] = {"fit_failed": str(err), "definition": definition}
        return {"measured T": (case["measured"], True, True, case["measured_cov"])}
    meta["effective_temperature"] = {
        "a": lin.a,
        "a_se": lin.a_se,
        "b": lin.b,
        "b_se": lin.b_se,
        "covariance": np.asarray(lin.covariance).tolist(),
        "chi2": lin.chi2,
        "dof": lin.dof,
        "domain": list(lin.domain),
        "definition": definition,
    }
    return {
        "effective T": (lin.profile, True, True, np.asarray(lin.covariance)),
        "measured T": (case["measured"], True, True, case["measured_cov"]),
    }


#: Theory variants of each ``temperature_mode`` of :func:`chute_prediction`; the first is the
#: main table's.
_VARIANTS_OF_MODE = {
    "measured": _measured_variants,
    "effective_constant": _effective_constant_variants,
    "effective_linear": _effective_linear_variants,
}


def _slope_bins(case: dict[str, Any]) -> dict[str, Any] | None:
    """The simulation's ln(n1/n2) fit whose bins and weights every theory slope uses.

    :func:`analysis.comparison.agreement.ln_ratio_slope` over the well-measured bins above
    ``fit_z_min`` (the figures' :func:`analysis.report.figures.case_ln_ratio_slope` of a chute
    case); None when the profile has too few usable bins (the slopes then weight the theory's points
    equally).
    """
    try:
        return ln_ratio_slope(case["profiles"], case["max_relative_error"], z_min=case["fit_z_min"])
    except ValueError as err:
        log.warning("theory slopes without the simulation's weights: %s", err)
        return None


def _variant_slopes(
    table: pd.DataFrame, z_lo: float, z_hi: float, fit: Mapping[str, Any] | None = None
) -> dict[str, float]:
    """Slope of each variant's ln(n1/n2) over [z_lo, z_hi] by the one slope estimator,
    :func:`analysis.comparison.agreement.line_slope` (weighted least squares at the simulation's
    bins with the simulation's weights 1/σ² when ``fit`` is given, as in the figures and claims);
    the
    variants without 3 finite points in the range are left out."""
    out = {}
    for label, g in table.groupby("variant", sort=False):
        slope = line_slope(g, z_lo, z_hi, fit)
        if np.isfinite(slope):
            out[label] = slope
    return out
