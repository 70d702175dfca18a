r"""Regime map of the frictionless chute: how a run ended, and what a steady flow looks like.

A regime-map point is one EDMD chute run of fixed length (:func:`hardspheres.edmd.run_regime_point`)
at one inclination β, base and upper boundary. This module classifies it from its time series by
a written rule (:func:`classify_regime`) and, for steady runs, measures the quantities that decide
which physics a flow shows (:func:`measure_regime_point`):

- ν of the lowest layer: the mean solids fraction of the slab one large diameter (2 R1) thick
  above the tops of the base beads;
- the slip ratio :math:`u_x(\text{base layer})/u_x(\text{surface})`, the surface being the slab
  ±1 R1 about the height below which 90 % of the particles lie;
- :math:`d\bar T/d\bar z` in the dense lower region (bins with ν ≥ ``dense_nu``, from the
  bottom up to the first bin below it), a weighted straight-line fit;
- the fluctuation-energy flux through the base (below);
- the species gap :math:`\bar z_1-\bar z_2` and the per-frame ln(n1/n2) slope
  (:func:`analysis.observables.frame.segregation_slope`), means with block standard errors whose
  blocks are longer than the integrated autocorrelation time of the series.

**Fluctuation-energy flux through the base.** In a collision with a fixed base bead a particle's
kinetic energy changes by :math:`\delta E` (≤ 0) and its x-momentum by :math:`\delta p_x`. Its
fluctuation energy about the local mean flow :math:`u_s` (the slip velocity at the base) changes
by :math:`\delta(\tfrac12 m|\mathbf c-u_s\hat x|^2) = \delta E - u_s\,\delta p_x` (exact for a
fixed :math:`u_s`). Summed over the collisions of a window of length Δt on the base of area
:math:`L^2`,

.. math::

    q_{base} = \frac{\Delta E - u_s\,\Delta P_x}{L^2\,\Delta t}
             = \underbrace{\frac{-u_s\Delta P_x}{L^2\Delta t}}_{\text{slip work}\;\ge 0}
               + \underbrace{\frac{\Delta E}{L^2\Delta t}}_{\text{dissipation}\;\le 0},

the boundary condition of Jenkins & Richman (1986) and Johnson & Jackson (1987): slip work minus
collisional dissipation at the wall. :math:`q_{base} > 0`: the base is a *source* of fluctuation
energy (a slipping base heats the flow, T falls with height); :math:`q_{base} < 0`: a *sink*
(T rises from the base, the paper's "small positive temperature gradient"). :math:`u_s` is the
collision-weighted mean pre-collision :math:`u_x` of the particles that hit the base. Units
:math:`m_1 g^{3/2} R_1^{1/2}` per :math:`R_1^2`, i.e. :math:`m_1 g^{3/2} R_1^{-1/2}`.

This module reads records and frames; it imports no engine.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from analysis.observables.frame import frame_observables
from granseg.io import atomic_write_json
from granseg.stats import block_means, block_se, integrated_autocorrelation_time

__all__ = [
    "REGIMES",
    "DENSE_BED_NU",
    "SIGN_SE",
    "RegimeRule",
    "paper_signatures",
    "classify_regime",
    "base_energy_flux",
    "measure_regime_point",
    "regime_table",
]

#: The classes of :func:`classify_regime`.
REGIMES: tuple[str, ...] = ("rest", "steady", "runaway", "undecided")


@dataclass(frozen=True)
class RegimeRule:
    """The thresholds of :func:`classify_regime` (written into every record).

    Attributes
    ----------
    window_fraction : float
        The classification window is the last ``window_fraction`` of the run [-].
    drift_tol : float
        A series is flat over the window when its fitted change across the window is below
        ``drift_tol`` times its scale (u_x: max(|mean u_x|, 1 √(gR1)); bed height: max(mean
        z_cm, 1 R1)) [-].
    rest_velocity : float
        A bed whose mean u_x over the last tenth of the run is below this is at rest [√(gR1)].
    """

    window_fraction: float = 0.5
    drift_tol: float = 0.1
    rest_velocity: float = 0.05


def _drift(t: np.ndarray, y: np.ndarray, scale_floor: float) -> tuple[float, float]:
    """Fitted change of y across the window over its scale, and the slope dy/dt."""
    slope = float(np.polyfit(t, y, 1)[0])
    scale = max(abs(float(np.mean(y))), scale_floor)
    return slope * float(t[-1] - t[0]) / scale, slope


def classify_regime(
    t: Sequence[float],
    ux: Sequence[float],
    z_com: Sequence[float],
    stopped: Mapping[str, Any] | None = None,
    rule: RegimeRule = RegimeRule(),
) -> dict[str, Any]:
    r"""Classify a chute run as ``rest``, ``steady``, ``runaway`` or ``undecided``.

    The rule, applied in this order over the last ``window_fraction`` of the run:

    1. **rest** if the run was stopped by the engine's jam or inelastic-collapse guard
       (``stopped`` given), or if the mean :math:`u_x` over the last tenth is below
       ``rest_velocity``;
    2. **runaway** if :math:`u_x` or the bed's centre of mass :math:`z_{cm}` grows across the
       window by more than ``drift_tol`` of its scale (:math:`d_u = \dot u_x W/\max(|\bar u_x|,
       1) > \epsilon` or :math:`d_z = \dot z_{cm} W/\max(\bar z_{cm}, 1) > \epsilon`);
    3. **rest** (decelerating) if :math:`u_x` falls by more than ``drift_tol`` and its linear
       trend reaches ``rest_velocity`` within one more window;
    4. **steady** if both drifts are within ±``drift_tol``;
    5. **undecided** otherwise (decelerating slowly, or the bed sinking while u_x is flat).

    Parameters
    ----------
    t, ux, z_com : sequence of float
        Sample times [√(R1/g)], mean velocity [√(gR1)] and bed centre of mass above the base
        [R1].
    stopped : mapping, optional
        The engine's stop record (``reason``, ``time``) when the run ended early.
    rule : RegimeRule
        Thresholds.

    Returns
    -------
    dict
        ``regime``, ``reason`` (a sentence), ``drift_ux``, ``drift_zcm``, ``dux_dt`` [g sinβ
        units: √(g/R1)·√(gR1) = g], ``window`` (start, end), ``rule``.

    Examples
    --------
    >>> t = np.arange(0.0, 400.0, 2.0)
    >>> classify_regime(t, 2.0 + 0.0 * t, 5.0 + 0.0 * t)["regime"]
    'steady'
    >>> classify_regime(t, 0.2 * t, 5.0 + 0.01 * t)["regime"]
    'runaway'
    """
    t, ux, z = (np.asarray(a, dtype=float) for a in (t, ux, z_com))
    out: dict[str, Any] = {"rule": asdict(rule)}
    if stopped:
        out.update(
            regime="rest",
            reason=f"stopped by the engine at t = {float(stopped['time']):.4g} "
            f"({stopped['reason']})",
            drift_ux=math.nan,
            drift_zcm=math.nan,
            dux_dt=math.nan,
            window=[math.nan, math.nan],
        )
        return out
    if t.size < 8:
        raise ValueError(f"classify_regime: need at least 8 samples, got {t.size}")
    w = t >= t[-1] - rule.window_fraction * (t[-1] - t[0])
    tail = t >= t[-1] - 0.1 * (t[-1] - t[0])
    du, slope_u = _drift(t[w], ux[w], 1.0)
    dz, _ = _drift(t[w], z[w], 1.0)
    u_end = float(np.mean(ux[tail]))
    out.update(drift_ux=du, drift_zcm=dz, dux_dt=slope_u, window=[float(t[w][0]), float(t[-1])])
    tol = rule.drift_tol
    if u_end < rule.rest_velocity:
        out.update(regime="rest", reason=f"mean u_x {u_end:.3g} < {rule.rest_velocity} at the end")
    elif du > tol or dz > tol:
        out.update(
            regime="runaway",
            reason=f"u_x drift {du:+.3f}, z_cm drift {dz:+.3f} over the window (> {tol})",
        )
    elif du < -tol and slope_u < 0 and u_end + slope_u * (t[w][-1] - t[w][0]) < rule.rest_velocity:
        out.update(regime="rest", reason=f"decelerating (u_x drift {du:+.3f}) to rest")
    elif abs(du) <= tol and abs(dz) <= tol:
        out.update(
            regime="steady",
            reason=f"u_x drift {du:+.3f}, z_cm drift {dz:+.3f} (both within ±{tol})",
        )
    else:
        out.update(regime="undecided", reason=f"u_x drift {du:+.3f}, z_cm drift {dz:+.3f}")
    return out


def base_energy_flux(
    t: Sequence[float],
    base_de: Sequence[float],
    base_dpx: Sequence[float],
    base_vx: Sequence[float],
    base_n: Sequence[float],
    area: float,
    n_blocks: int = 5,
) -> dict[str, float]:
    r"""Fluctuation-energy flux through the base over a window (module docstring).

    Parameters
    ----------
    t : sequence of float
        Sample times of the window [√(R1/g)].
    base_de, base_dpx, base_vx, base_n : sequence of float
        Cumulative kinetic-energy change, x-momentum change, pre-collision u_x sum and count
        of the base collisions at each sample (the EDMD's time series).
    area : float
        Base area L² [R1²].
    n_blocks : int
        Blocks of the window for the standard error.

    Returns
    -------
    dict
        ``q`` (flux, > 0: source) with ``q_se``, ``slip_work``, ``dissipation`` (both per unit
        area and time), ``u_slip`` (collision-weighted) [√(gR1)], ``collisions``.

    Examples
    --------
    >>> t = np.arange(0.0, 101.0)
    >>> r = base_energy_flux(t, -2.0 * t, -1.0 * t, 3.0 * t, 1.0 * t, area=1.0)
    >>> round(r["q"], 6), round(r["u_slip"], 6)  # u_s = 3: slip work 3, dissipation -2
    (1.0, 3.0)
    """
    t, de, dp, vx, nn = (
        np.asarray(a, dtype=float) for a in (t, base_de, base_dpx, base_vx, base_n)
    )
    span = float(t[-1] - t[0])
    if span <= 0 or nn[-1] - nn[0] <= 0:
        nan = math.nan
        return {
            "q": nan,
            "q_se": nan,
            "slip_work": nan,
            "dissipation": nan,
            "u_slip": nan,
            "collisions": 0.0,
        }
    u_s = float((vx[-1] - vx[0]) / (nn[-1] - nn[0]))

    def flux(i0: int, i1: int) -> float:
        return float((de[i1] - de[i0]) - u_s * (dp[i1] - dp[i0])) / (area * float(t[i1] - t[i0]))

    edges = np.linspace(0, t.size - 1, n_blocks + 1).round().astype(int)
    blocks = np.array([flux(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a])
    q_se = float(block_se(blocks)) if blocks.size >= 2 else math.nan
    return {
        "q": flux(0, t.size - 1),
        "q_se": q_se,
        "slip_work": float(-u_s * (dp[-1] - dp[0]) / (area * span)),
        "dissipation": float((de[-1] - de[0]) / (area * span)),
        "u_slip": u_s,
        "collisions": float(nn[-1] - nn[0]),
    }


def _mean_se(x: np.ndarray, n_blocks: int) -> dict[str, float]:
    """Mean, block SE (blocks of at least one τ_int, at most ``n_blocks``) and τ_int [samples]."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 4:
        return {
            "mean": float(np.mean(x)) if x.size else math.nan,
            "se": math.nan,
            "tau_int": math.nan,
            "n_blocks": 0,
        }
    tau, _ = integrated_autocorrelation_time(x)
    tau = tau if np.isfinite(tau) else 1.0
    nb = int(max(2, min(n_blocks, x.size // max(1, math.ceil(tau)))))
    se = float(block_se(block_means(x, nb)))
    return {"mean": float(x.mean()), "se": se, "tau_int": float(tau), "n_blocks": nb}


def _layer_mean(z: np.ndarray, y: np.ndarray, lo: float, hi: float) -> float:
    sel = (z >= lo) & (z < hi) & np.isfinite(y)
    return float(np.mean(y[sel])) if sel.any() else math.nan


def _dense_gradient(table: Mapping[str, np.ndarray], z_floor: float, dense_nu: float) -> dict:
    """Weighted line fit of T(z) over the dense lower region (bins with ν ≥ dense_nu)."""
    z, nu, T, se = (np.asarray(table[k], dtype=float) for k in ("z", "nu", "T", "T_se"))
    above = z >= z_floor
    idx = np.flatnonzero(above & (nu >= dense_nu))
    if idx.size == 0:
        return {"dTdz": math.nan, "dTdz_se": math.nan, "z_range": None, "sign": "no dense region"}
    run = [idx[0]]
    for k in idx[1:]:  # the contiguous dense region from its lowest bin up
        if k != run[-1] + 1:
            break
        run.append(k)
    sel = np.array(run)
    sel = sel[np.isfinite(T[sel]) & (se[sel] > 0)]
    if sel.size < 3:
        return {
            "dTdz": math.nan,
            "dTdz_se": math.nan,
            "z_range": None,
            "sign": "dense region under 3 bins",
        }
    w = 1.0 / se[sel] ** 2
    a = np.vstack([np.ones(sel.size), z[sel]]).T
    cov = np.linalg.inv(a.T @ (w[:, None] * a))
    coef = cov @ (a.T @ (w * T[sel]))
    g, g_se = float(coef[1]), float(math.sqrt(cov[1, 1]))
    sign = "+" if g > 2 * g_se else "-" if g < -2 * g_se else "0"
    return {
        "dTdz": g,
        "dTdz_se": g_se,
        "z_range": [float(z[sel][0]), float(z[sel][-1])],
        "sign": sign,
    }


def measure_regime_point(
    meta_path: str | Path,
    frames_path: str | Path,
    out_json: str | Path,
    *,
    point: Mapping[str, Any],
    rule: Mapping[str, Any] | None = None,
    bin_width: float = 0.5,
    z_max: float = 60.0,
    n_blocks: int = 10,
    dense_nu: float = 0.3,
) -> dict[str, Any]:
    """Classify one regime-map run and, when steady, measure it (module docstring).

    Parameters
    ----------
    meta_path, frames_path : path
        The run's record and frames (:func:`hardspheres.edmd.run_regime_point`).
    out_json : path
        The measurement record (written atomically).
    point : mapping
        The point's settings as the map defines them (angle, base, boundary, mixture), copied
        into the record.
    rule : mapping, optional
        :class:`RegimeRule` fields.
    bin_width, z_max : float
        Profile bins [R1].
    n_blocks : int
        Most blocks of the standard errors.
    dense_nu : float
        Solids fraction that marks the dense region of the dT/dz fit [-].

    Returns
    -------
    dict
        ``point``, ``seed``, ``classification`` (:func:`classify_regime`) and, for steady runs,
        ``nu_lowest``, ``slip_ratio``, ``u_base``, ``u_surface``, ``dTdz`` (fit record),
        ``base_flux`` (:func:`base_energy_flux`), ``gap``, ``slope`` (mean, se, tau_int),
        ``T_mean``.
    """
    import json

    from analysis.observables.profiles import ProfileBinner
    from analysis.reading.reader import read_frames

    rr = RegimeRule(**(rule or {}))
    meta = json.loads(Path(meta_path).read_text())
    d = meta["details"]
    ts = d["timeseries"]
    t = np.asarray(ts["t"], dtype=float)
    z_origin = float(meta.get("z_origin", 0.0))
    cls = classify_regime(t, ts["ux"], np.asarray(ts["zcm"]) - z_origin, meta.get("stopped"), rr)
    rec: dict[str, Any] = {
        "point": dict(point),
        "seed": meta["seed"],
        "duration": meta.get("duration"),
        "time": meta["time"],
        "classification": cls,
        "frames": int(meta["n_frames"]),
    }
    if cls["regime"] == "steady":
        t0 = cls["window"][0]
        times = np.asarray(meta["frame_times"], dtype=float)
        first = int(np.searchsorted(times, t0 - 1e-9))
        masses = {1: meta["masses"]["1"], 2: meta["masses"]["2"]}
        frames = list(read_frames(frames_path, start=first))
        nb = max(2, min(n_blocks, len(frames)))
        binner = ProfileBinner(
            frames,
            bin_width=bin_width,
            z_max=z_max,
            masses=masses,
            n_blocks=nb,
            z_origin=z_origin,
        ).run()
        res = binner.results
        z = np.asarray(res.z, dtype=float)
        table = {
            "z": z,
            "nu": np.asarray(res.nu),
            "T": np.asarray(res.T),
            "T_se": np.asarray(res.T_se),
            "ux": np.asarray(res.ux),
        }
        bead_top = z_origin + float(d["base_beads"]["radius"])
        obs = [frame_observables(f, masses, z_origin=z_origin) for f in frames]
        zs = np.concatenate([f.pos[np.isin(f.types, (1, 2)), 2] for f in frames]) - z_origin
        z90 = float(np.quantile(zs, 0.9)) + z_origin
        u_base = _layer_mean(z, table["ux"], bead_top, bead_top + 2.0)
        u_surf = _layer_mean(z, table["ux"], z90 - 1.0, z90 + 1.0)
        sel = t >= t0 - 1e-9
        area = float(meta["parameters"]["box_width"]) ** 2
        rec.update(
            nu_lowest=_layer_mean(z, table["nu"], bead_top, bead_top + 2.0),
            u_base=u_base,
            u_surface=u_surf,
            slip_ratio=u_base / u_surf if u_surf else math.nan,
            z90=z90 - z_origin,
            T_mean=float(np.mean(ts["T"][first:])) if len(ts["T"]) > first else math.nan,
            dTdz=_dense_gradient(table, bead_top, dense_nu),
            base_flux=base_energy_flux(
                t[sel],
                np.asarray(ts["base_de"])[sel],
                np.asarray(ts["base_dpx"])[sel],
                np.asarray(ts["base_vx"])[sel],
                np.asarray(ts["base_n"])[sel],
                area,
            ),
            gap=_mean_se(np.array([o["gap"] for o in obs]), n_blocks),
            slope=_mean_se(np.array([o["slope"] for o in obs]), n_blocks),
            profile={k: np.asarray(v).tolist() for k, v in table.items()},
        )
    atomic_write_json(out_json, rec)
    return rec


#: Columns of :func:`regime_table` (one row per run).
REGIME_COLUMNS: tuple[str, ...] = (
    "point",
    "beta_deg",
    "base_layout",
    "base_spacing",
    "base_jitter",
    "boundary",
    "radius_ratio",
    "density_ratio",
    "kick_angle",
    "regime",
    "reason",
    "dux_dt",
    "nu_lowest",
    "slip_ratio",
    "dTdz_dense",
    "dTdz_dense_se",
    "dTdz_sign",
    "base_flux",
    "base_flux_se",
    "base_role",
    "gap",
    "gap_se",
    "slope",
    "slope_se",
    "T_mean",
    "paper_signatures",
    "seed",
)

#: The paper's described phenomenology of its frictionless chute (Sec. IV B: "a dense bed layered
#: near the lower surface", "the denser particles sink", small particles high), written as
#: criteria on the measured quantities only (no theory): a point shows the paper's signatures
#: when it is steady, its lowest layer is dense (ν ≥ ``DENSE_BED_NU``) and species 1 (heavy or
#: large) lies lower than species 2 by more than ``SIGN_SE`` standard errors of the gap.
DENSE_BED_NU = 0.5
SIGN_SE = 2.0


def _row(rec: Mapping[str, Any]) -> dict[str, Any]:
    p, c = rec["point"], rec["classification"]
    nan = math.nan
    row = {
        "point": p.get("name"),
        "beta_deg": p.get("beta_deg"),
        "base_layout": p.get("base_layout"),
        "base_spacing": p.get("base_spacing"),
        "base_jitter": p.get("base_jitter", 0.0),
        "boundary": "free" if p.get("lid_height") is None else f"lid {p['lid_height']:g}",
        "radius_ratio": p.get("radius_ratio"),
        "density_ratio": p.get("density_ratio"),
        "kick_angle": p.get("kick_angle"),
        "regime": c["regime"],
        "reason": c["reason"],
        "dux_dt": c.get("dux_dt", nan),
        "seed": rec.get("seed"),
    }
    if c["regime"] == "steady":
        q = rec["base_flux"]
        row.update(
            nu_lowest=rec["nu_lowest"],
            slip_ratio=rec["slip_ratio"],
            dTdz_dense=rec["dTdz"]["dTdz"],
            dTdz_dense_se=rec["dTdz"]["dTdz_se"],
            dTdz_sign=rec["dTdz"]["sign"],
            base_flux=q["q"],
            base_flux_se=q["q_se"],
            base_role=(
                "source"
                if q["q"] > 2 * q["q_se"]
                else "sink"
                if q["q"] < -2 * q["q_se"]
                else "neutral"
            ),
            gap=rec["gap"]["mean"],
            gap_se=rec["gap"]["se"],
            slope=rec["slope"]["mean"],
            slope_se=rec["slope"]["se"],
            T_mean=rec["T_mean"],
        )
    row["paper_signatures"] = paper_signatures(row)
    return {k: row.get(k, nan) for k in REGIME_COLUMNS}


def paper_signatures(row: Mapping[str, Any]) -> bool:
    """Whether a regime-map row shows the paper's frictionless-chute phenomenology.

    Steady, a dense lowest layer (``nu_lowest`` ≥ :data:`DENSE_BED_NU`) and species 1 lower
    (``gap + SIGN_SE * gap_se < 0``). The sign of dT/dz and the base's role are reported beside
    it, not required. The criteria involve no theory, so a point chosen by them cannot have been
    chosen for agreeing with it.

    Examples
    --------
    >>> paper_signatures({"regime": "steady", "nu_lowest": 0.6, "gap": -1.0, "gap_se": 0.1})
    True
    >>> paper_signatures({"regime": "steady", "nu_lowest": 0.3, "gap": -1.0, "gap_se": 0.1})
    False
    """
    try:
        return bool(
            row["regime"] == "steady"
            and float(row["nu_lowest"]) >= DENSE_BED_NU
            and float(row["gap"]) + SIGN_SE * float(row["gap_se"]) < 0
        )
    except (KeyError, TypeError, ValueError):
        return False


def regime_table(records: Sequence[Mapping[str, Any]]):
    """One row per run (:data:`REGIME_COLUMNS`), sorted by mixture, boundary, base and angle."""
    import pandas as pd

    df = pd.DataFrame([_row(r) for r in records], columns=list(REGIME_COLUMNS))
    return df.sort_values(
        ["radius_ratio", "density_ratio", "boundary", "base_layout", "base_spacing", "beta_deg"]
    ).reset_index(drop=True)
