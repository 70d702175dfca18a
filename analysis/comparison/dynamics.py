r"""Segregation dynamics of simulated chutes against the transient theory (theory.transient).

The measured quantity is the gap between the species' mean heights,
:math:`g(t) = \bar z_1(t) - \bar z_2(t)`, from the mixed start :math:`t = 0`. The prediction
evolves the same mixed start with :func:`theory.transient.prescribed_bed_transient`: the bed's
measured volume fraction :math:`\nu(z)` (centre densities of the steady profile) is held, the
temperature is the quadratic fit of the measured :math:`\bar T(\bar z)`, and the composition
moves with the revised-Enskog fluxes (:math:`D_{12} = [D_{12}]_2`, :math:`k_T`, :math:`B_i`;
docs/theory.md §3.4-3.6, §4). Both series are fitted with
:math:`g(t) = g_\infty + (g_0 - g_\infty)e^{-t/\tau}`
(:func:`granseg.stats.fit_relaxation`, the convergence gate's fit of τ_seg);
the ratio :math:`\tau_{pred}/\tau_{meas}` says by what factor the Enskog :math:`D_{12}`
under-predicts (ratio > 1: the theory is too slow) or over-predicts (< 1) the mixing rate.
The slowest eigenmode of the linearised prescribed-bed operator gives a second
:math:`\tau_{pred}`.

Inputs are plain arrays and a profile table (``profiles.csv`` of
:mod:`analysis.observables.profiles`), so the measured series can come from any observable writer
(e.g. ``analysis.convergence.gate``).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from analysis.observables.frame import species_gap
from granseg.engine import frame_times, time_scale
from granseg.io import atomic_write_text
from granseg.stats import fit_relaxation
from theory import fits
from theory import transient as tr

__all__ = ["gap_series", "chute_bed", "predict_gap", "prediction_times_for", "compare_dynamics"]

_FOUR_PI_3 = 4.0 * math.pi / 3.0


def gap_series(frames: Iterable, times: ArrayLike | None = None) -> tuple[NDArray, NDArray]:
    r"""Mean-height gap :math:`\bar z_1 - \bar z_2` of every frame (types 1 and 2), by
    :func:`analysis.observables.frame.species_gap` (the gate's per-frame ``gap``).

    Parameters
    ----------
    frames : iterable of granseg.frames.Frame
        Frames in R1 units.
    times : array_like, optional
        Frame times; default the frames' ``step``.

    Returns
    -------
    t, gap : numpy.ndarray
    """
    steps, gaps = [], []
    for fr in frames:
        gaps.append(species_gap(fr.pos[:, 2], fr.types))
        steps.append(float(fr.step))
    t = np.asarray(steps if times is None else times, dtype=float)
    if t.size != len(gaps):
        raise ValueError(f"{t.size} times for {len(gaps)} frames")
    return t, np.asarray(gaps)


def _running_mean(x: NDArray, width_bins: int) -> NDArray:
    """Centred running mean over ``width_bins`` bins (shrinking at the ends)."""
    if width_bins <= 1:
        return x.copy()
    k = np.ones(width_bins)
    return np.convolve(x, k, mode="same") / np.convolve(np.ones_like(x), k, mode="same")


def chute_bed(
    profiles: pd.DataFrame,
    radii: ArrayLike,
    *,
    nu_min: float = 1e-3,
    smoothing: float = 2.0,
    min_count_bins: int = 3,
) -> dict:
    r"""The measured bed for the prediction: heights, centre volume fraction, composition, T fit.

    The volume fraction is the profile's ``nu`` (exact sphere-slab volumes, smooth across the
    layers of a bed near its base, where the centre-density
    :math:`\tfrac{4\pi}{3}\sum_i n_iR_i^3` of a thin bin can exceed close packing), kept from
    the lowest bin holding both species up to the last bin with :math:`\nu \ge` ``nu_min``, and
    averaged over ``smoothing`` (default one large diameter): the local theory cannot follow the
    layers near a base, and a layered :math:`\nu(z)` would make the local BMCSL :math:`\mu_i^E`
    swing by tens of T between adjacent bins; :math:`\bar T(\bar z)` is fitted by a weighted
    quadratic (:func:`theory.fits.fit_temperature_polynomial`) over the same bins.

    Parameters
    ----------
    profiles : pandas.DataFrame
        Profile table with ``z n1 n2 nu T`` (and ``T_se``) [R1 units].
    radii : array_like, shape (2,)
        Radii [R1].
    nu_min : float
        Lowest volume fraction kept at the top of the bed.
    smoothing : float
        Width of the running mean of nu [R1] (0: none).
    min_count_bins : int
        Minimum number of bins.

    Returns
    -------
    dict
        ``z`` (bin centres), ``dz``, ``nu``, ``x1`` (number fraction of species 1),
        ``inventory`` (2,), ``temperature`` (a PolynomialTemperature), ``T_coefficients``.
    """
    radii = np.asarray(radii, dtype=float)
    for c in ("z", "n1", "n2", "nu", "T"):
        if c not in profiles.columns:
            raise ValueError(f"profile table lacks column {c!r} (a chute profile is needed)")
    z = profiles["z"].to_numpy(float)
    n1 = profiles["n1"].to_numpy(float)
    n2 = profiles["n2"].to_numpy(float)
    nu = profiles["nu"].to_numpy(float)
    both = (n1 > 0) & (n2 > 0)
    if not np.any(both):
        raise ValueError("no bin holds both species")
    lo = int(np.argmax(both))
    dense = np.flatnonzero((nu >= nu_min) & both)
    hi = int(dense.max())
    sel = np.arange(lo, hi + 1)
    sel = sel[both[sel]]
    if sel.size < min_count_bins:
        raise ValueError(f"only {sel.size} usable bins in the bed (need {min_count_bins})")
    dz = float(np.median(np.diff(z)))
    nu_s = _running_mean(nu[sel], int(round(smoothing / dz)) if smoothing > 0 else 1)
    T = profiles["T"].to_numpy(float)[sel]
    T_se = profiles["T_se"].to_numpy(float)[sel] if "T_se" in profiles.columns else None
    fit = fits.fit_temperature_polynomial(z[sel], T, T_se, degree=2)
    inv = np.array([n1[sel].sum(), n2[sel].sum()]) * dz
    return {
        "z": z[sel],
        "dz": dz,
        "nu": nu_s,
        "x1": float(inv[0] / inv.sum()),
        "inventory": inv,
        "temperature": fit.profile,
        "T_coefficients": [float(c) for c in fit.coefficients],
    }


def predict_gap(
    bed: dict,
    radii: ArrayLike,
    masses: ArrayLike,
    beta_deg: float,
    t_eval: ArrayLike,
    *,
    closure: str = "enskog",
    restitution: ArrayLike | None = None,
    rtol: float = 1e-6,
    max_rhs_evaluations: int = 50_000,
    max_wall_s: float = 60.0,
) -> dict:
    r"""Gap series predicted from the mixed start on the measured bed (prescribed-bed model).

    Starts from a uniform number fraction :math:`x_1` at the measured :math:`\nu(z)`:
    :math:`n_1 = x_1\nu/(x_1V_1 + (1-x_1)V_2)`, with :math:`V_i = 4\pi R_i^3/3`.

    Parameters
    ----------
    bed : dict
        From :func:`chute_bed`.
    radii, masses : array_like, shape (2,)
        [R1], [m1].
    beta_deg : float
        Chute angle [deg].
    t_eval : array_like
        Output times [sqrt(R1/g)], starting at 0.
    closure : str
        Thermal-diffusion closure with a kernel code (:data:`theory.closures.CLOSURES`).
    restitution : float or array_like, optional
        Use GHD's mutual diffusion at this restitution (``restitution=`` of
        :func:`theory.transient.prescribed_bed_transient`); default: the elastic [D12]_2.
    rtol : float
        Integrator tolerance.
    max_rhs_evaluations, max_wall_s
        Bounds of the solve.

    Returns
    -------
    dict
        ``t``, ``gap`` (predicted), ``tau_mode`` (slowest eigenmode), ``nfev``, ``wall_s``.
    """
    radii = np.asarray(radii, dtype=float)
    masses = np.asarray(masses, dtype=float)
    z = bed["z"]
    dz = bed["dz"]
    grid = tr.uniform_grid(float(z[0] - dz / 2), float(z[-1] + dz / 2), z.size)
    vol = _FOUR_PI_3 * radii**3
    x1 = bed["x1"]
    n1 = x1 * bed["nu"] / (x1 * vol[0] + (1 - x1) * vol[1])
    res = tr.prescribed_bed_transient(
        grid,
        bed["nu"],
        n1,
        radii,
        masses,
        bed["temperature"],
        t_end=float(np.max(t_eval)),
        t_eval=np.asarray(t_eval, dtype=float),
        beta_deg=beta_deg,
        closure=closure,
        restitution=restitution,
        rtol=rtol,
        atol=1e-12,
        max_rhs_evaluations=max_rhs_evaluations,
        max_wall_s=max_wall_s,
    )
    try:
        tau_mode, _ = tr.slowest_mode(res, radii, masses, bed["temperature"], nu=bed["nu"])
    except RuntimeError:  # the zero mode is not resolved (a very stiff bed): no mode time
        tau_mode = math.nan
    return {
        "t": res.t,
        "gap": res.gap,
        "tau_mode": tau_mode,
        "nfev": res.nfev,
        "wall_s": res.wall_s,
        "n_final": res.n[-1],
        "peclet_max": res.settings["peclet_max"],
    }


def prediction_times_for(
    tau_mode: float, t_measured_end: float, span: float, count: int
) -> NDArray[np.float64]:
    r"""Output times of a prediction: ``count`` linear times over ``span`` mode times, then
    log-spaced times to the end of the measured series.

    The fit :math:`g_\infty + (g_0 - g_\infty)e^{-t/\tau}` of the predicted gap resolves
    :math:`\tau` only if the first output times fall inside the approach, i.e. the spacing is
    a fraction of :math:`\tau`. ``span * tau_mode`` not finite or positive (no mode time, or
    ``span = 0``) gives linear times to ``t_measured_end``.

    Examples
    --------
    >>> t = prediction_times_for(2.0, 1000.0, 10.0, 101)
    >>> float(t[1]), float(t[100]), float(t[-1])
    (0.2, 20.0, 1000.0)
    """
    horizon = span * tau_mode
    if not (math.isfinite(horizon) and horizon > 0.0) or horizon >= t_measured_end:
        end = max(t_measured_end, horizon) if math.isfinite(horizon) else t_measured_end
        return np.linspace(0.0, end, count)
    tail = np.geomspace(horizon, t_measured_end, max(count // 10, 2))[1:]
    return np.concatenate([np.linspace(0.0, horizon, count), tail])


def _diffusive_time(bed: dict, radii: ArrayLike, masses: ArrayLike) -> float:
    r"""Pure-diffusion time :math:`H^2/(\pi^2 D_h)` of the bed, :math:`D_h` the harmonic mean of
    Enskog :math:`D_{12}` over the bed at the mixed composition (a reference scale)."""
    from theory import transport

    radii = np.asarray(radii, dtype=float)
    vol = _FOUR_PI_3 * radii**3
    x1 = bed["x1"]
    n = bed["nu"] / (x1 * vol[0] + (1 - x1) * vol[1])
    T = bed["temperature"](bed["z"])[0]
    d = transport.binary_diffusivity(np.stack([x1 * n, (1 - x1) * n], axis=1), radii, masses, T)
    height = float(bed["z"][-1] - bed["z"][0] + bed["dz"])
    return float(height**2 / (math.pi**2 * d.size / np.sum(1.0 / d)))


def compare_dynamics(
    t: ArrayLike,
    gap: ArrayLike,
    profiles: pd.DataFrame,
    radii: ArrayLike,
    masses: ArrayLike,
    beta_deg: float,
    *,
    t_min: float = 0.0,
    closure: str = "enskog",
    nu_min: float = 1e-3,
    smoothing: float = 2.0,
    prediction_times: int = 200,
    prediction_span: float = 10.0,
    rtol: float = 1e-6,
    max_wall_s: float = 60.0,
    restitution: ArrayLike | None = None,
) -> dict:
    r"""Measured against predicted segregation dynamics of one chute case.

    Parameters
    ----------
    t, gap : array_like
        Measured gap series from the mixed start [sqrt(R1/g)], [R1].
    profiles : pandas.DataFrame
        The case's steady profile table (``z n1 n2 T``) [R1 units].
    radii, masses : array_like, shape (2,)
        [R1], [m1].
    beta_deg : float
        Chute angle [deg].
    t_min : float
        Start of the measured fit (the end of a kick, e.g.).
    closure : str
        Thermal-diffusion closure with a kernel code (:data:`theory.closures.CLOSURES`).
    nu_min, smoothing : float
        Top of the bed and the width of the nu average (:func:`chute_bed`).
    prediction_times : int
        Output times of the prediction.
    prediction_span : float
        The prediction is sampled by ``prediction_times`` linear times over
        ``prediction_span * tau_mode`` and continues to the end of the measured series
        (:func:`prediction_times_for`).
    restitution : float or array_like, optional
        Also predict with GHD's mutual diffusion at this restitution (same bed, same drift):
        ``tau_predicted_ghd``, ``tau_mode_ghd``, ``ratio_ghd`` (or ``ghd_failed``).

    Returns
    -------
    dict
        ``tau_measured``, ``tau_measured_se`` (None when the measured relaxation is not resolved,
        ``tau_measured_resolved`` false, ``tau_measured_message`` why; then ``ratio`` is None),
        ``gap_inf_measured``, ``tau_predicted`` (fit of the predicted series), ``tau_mode``,
        ``gap_inf_predicted``, ``ratio`` = tau_predicted / tau_measured, ``D12_factor`` = the
        factor by which Enskog D12 would have to be multiplied to match (= ratio), the series
        and the bed.
    """
    t = np.asarray(t, dtype=float)
    gap = np.asarray(gap, dtype=float)
    meas = fit_relaxation(t, gap, t_min=t_min)
    bed = chute_bed(profiles, radii, nu_min=nu_min, smoothing=smoothing)
    kw = {"closure": closure, "rtol": rtol, "max_wall_s": max_wall_s}
    probe, pred, pfit, spacing, resolved = _resolved_prediction(
        bed, radii, masses, beta_deg, float(t.max()), prediction_span, prediction_times, kw
    )
    ratio = pfit.tau / meas.tau if meas.resolved else None
    ghd_out = {} if restitution is None else _ghd_prediction(
        bed, radii, masses, beta_deg, t, meas.tau, prediction_span, prediction_times,
        {**kw, "restitution": restitution},
    )  # fmt: skip
    return {
        **ghd_out,
        "tau_measured": meas.tau,
        "tau_measured_se": meas.tau_se,
        "tau_measured_resolved": meas.resolved,
        "tau_measured_message": meas.message,
        "gap_inf_measured": meas.g_inf,
        "tau_predicted": pfit.tau,
        "tau_mode": pred["tau_mode"],
        "tau_mode_probe": probe["tau_mode"],
        "tau_predicted_resolved": bool(resolved),
        "prediction_spacing": spacing,
        "peclet_max": pred["peclet_max"],
        "tau_diffusive": _diffusive_time(bed, radii, masses),
        "gap_inf_predicted": pfit.g_inf,
        "gap_final_predicted": float(pred["gap"][-1]),
        "ratio": ratio,
        "D12_factor": ratio,
        "verdict": _verdict(ratio, meas.message)
        + ("" if resolved else "; the predicted approach is not resolved by the output times"),
        "t_measured": t.tolist(),
        "gap_measured": gap.tolist(),
        "t_predicted": pred["t"].tolist(),
        "gap_predicted": pred["gap"].tolist(),
        "T_coefficients": bed["T_coefficients"],
        "bed_z": [float(bed["z"][0]), float(bed["z"][-1])],
        "bed_nu_max": float(np.max(bed["nu"])),
        "x1": bed["x1"],
    }


def _verdict(ratio: float | None, measured_message: str) -> str:
    """What the ratio tau_predicted / tau_measured says of Enskog's D12 (or why there is none)."""
    if ratio is None:
        return f"no ratio: the measured relaxation is not resolved ({measured_message})"
    side = "under" if ratio > 1 else "over"
    return f"Enskog D12 {side}-predicts the mixing rate (factor {max(ratio, 1 / ratio):.3g})"


def _resolved_prediction(bed, radii, masses, beta_deg, t_max, span, count, kw):
    """Predicted gap series sampled densely enough for its relaxation time to be fitted.

    A first short solve gives the mode time; the prediction is sampled by ``count`` times over
    ``span`` mode times (a grid spaced by the measured run, often longer than tau_mode by 100x,
    would leave the predicted approach between its first two points and the fit unresolved)
    and then continues, log-spaced, to ``t_max``; a strongly nonlinear approach can be much
    faster than the mode time, so up to three passes resample over the fitted time.

    Returns
    -------
    tuple
        (probe, prediction, fit, first output spacing, whether the fit is resolved).
    """
    probe = predict_gap(bed, radii, masses, beta_deg, [0.0, 1.0], **kw)
    scale = probe["tau_mode"]
    if not (math.isfinite(scale) and scale > 0.0):
        scale = t_max / max(span, 1.0)
    for _ in range(3):
        tp = prediction_times_for(scale, t_max, span, count)
        pred = predict_gap(bed, radii, masses, beta_deg, tp, **kw)
        pfit = fit_relaxation(pred["t"], pred["gap"])
        spacing = float(tp[1] - tp[0])
        resolved = pfit.resolved and pfit.tau > 3.0 * spacing
        if resolved or span <= 0.0:
            break
        # sample again over several fitted times (or, with no approach resolved between the
        # first samples, over a tenth of the span sampled)
        scale = pfit.tau if pfit.resolved else 0.1 * scale
    if not pfit.resolved:
        raise ValueError(f"the predicted relaxation is not resolved: {pfit.message}")
    return probe, pred, pfit, spacing, resolved


def _ghd_prediction(bed, radii, masses, beta_deg, t, tau_measured, span, count, kw) -> dict:
    """tau_seg with GHD's mutual diffusion on the same bed (:func:`compare_dynamics`), by the
    same resolved sampling as Enskog's (:func:`_resolved_prediction`)."""
    try:
        _probe, pred, fit, _spacing, resolved = _resolved_prediction(
            bed, radii, masses, beta_deg, float(t.max()), span, count, kw
        )
    except (tr.TransientBudgetExceeded, RuntimeError, ValueError) as err:
        return {"ghd_failed": f"{type(err).__name__}: {err}"}
    return {
        "restitution": np.asarray(kw["restitution"], dtype=float).tolist(),
        "tau_predicted_ghd": fit.tau,
        "tau_mode_ghd": pred["tau_mode"],
        "tau_predicted_ghd_resolved": bool(resolved),
        "ratio_ghd": fit.tau / tau_measured if tau_measured is not None else None,
        "gap_inf_predicted_ghd": fit.g_inf,
    }


# ---------------------------------------------------------------------------------------------
# workflow entry points
# ---------------------------------------------------------------------------------------------
def flow_start_of(simulation: dict) -> float:
    r"""Start of the flow at the chute angle (the end of the kick) in :math:`\sqrt{R_1/g}`.

    The DEM records it as ``details.kick_end_time`` [its time unit, converted with
    :func:`granseg.engine.time_scale`] and writes frames from the release of its filling at
    t = 0; the EDMD as ``details.kick_time``, where its frames start. 0 when neither is recorded.
    """
    details = simulation.get("details") or {}
    if details.get("kick_end_time") is not None:
        return float(details["kick_end_time"]) * time_scale(simulation)
    return float(details.get("kick_time") or 0.0)


def dynamics_case(
    frames_path,
    simulation_json,
    profiles_csv,
    out_json,
    *,
    case: str,
    engine: str,
    radii: list[float],
    masses: list[float],
    beta_deg: float,
    length_scale: float,
    closure: str,
    nu_min: float,
    nu_smoothing: float,
    rtol: float,
    prediction_times: int,
    max_wall_s: float,
    t_min: float,
    frame_stride: int = 1,
    restitution: float | list | None = None,
) -> dict:
    """Measured gap series of one chute case against the prediction; writes a JSON record.

    The series starts at the end of the kick (:func:`flow_start_of`); every
    ``frame_stride``-th frame from there is used (the gap of consecutive frames is correlated)."""
    import json

    from analysis.reading.reader import read_frames, scan_dump

    sim = json.loads(open(simulation_json).read())
    t = frame_times(sim, scan_dump(frames_path).steps)
    # the relaxation from the mixed start: frames from the end of the kick (a DEM dump begins
    # with the settling of its filling under untilted gravity); only those frames are parsed
    first = int(np.flatnonzero(t >= flow_start_of(sim) - 1e-9 * max(1.0, float(t[-1])))[0])
    frames = list(
        read_frames(frames_path, length_scale=length_scale, start=first, step=frame_stride)
    )
    t = t[first::frame_stride]
    _, gap = gap_series(frames, t)
    profiles = pd.read_csv(profiles_csv)
    try:
        out = compare_dynamics(
            t,
            gap,
            profiles,
            radii,
            masses,
            beta_deg,
            t_min=max(t_min, t[0]),
            closure=closure,
            nu_min=nu_min,
            smoothing=nu_smoothing,
            prediction_times=prediction_times,
            rtol=rtol,
            max_wall_s=max_wall_s,
            restitution=restitution,
        )
    except (tr.TransientBudgetExceeded, RuntimeError, ValueError) as err:
        # one case that the theory cannot follow must not stop the report: record why
        logging.getLogger(__name__).warning("dynamics %s: no prediction (%s)", case, err)
        out = {
            "failed": f"{type(err).__name__}: {err}",
            "t_measured": t.tolist(),
            "gap_measured": gap.tolist(),
            "t_predicted": [],
            "gap_predicted": [],
        }
    out.update(
        case=case,
        engine=engine,
        beta_deg=beta_deg,
        radii=radii,
        masses=masses,
        first_frame_time=float(t[0]),
        note=(
            f"series from the end of the kick, t = {t[0]:.3g}; the measured fit uses "
            f"t >= {max(t_min, t[0]):.3g}"
        ),
    )
    atomic_write_text(out_json, json.dumps(out, indent=1, default=float))
    return out
