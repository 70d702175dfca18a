"""Report figures: the paper's isothermal MC figures with their comparison tables.

One function per figure kind, each called by the workflow's generic rule ``figure`` through the
kind table :data:`analysis.report.figure_kinds.FIGURE_KINDS`. Each draws the figure with
:mod:`analysis.report.plotting` and writes a CSV table of the numbers behind the comparison
(:mod:`analysis.comparison.agreement`), so a reader of the report sees how well theory and
simulation agree.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis.comparison.agreement import (  # noqa: E402
    deviation_in_se,
    line_slope,
    ln_ratio_slope,
    region_agreement,
    well_measured,
)
from analysis.observables.profiles import read_profile_blocks  # noqa: E402
from analysis.report.atomic import atomic_figure_and_table  # noqa: E402
from analysis.report.plotting import (  # noqa: E402
    plot_number_density,
    plot_number_ratio,
    plot_temperature,
    plot_theory_profiles,
    plot_volume_fraction,
)
from granseg.engine import engine_kind  # noqa: E402
from theory.ghd import VARIANT_PREFIX as GHD_PREFIX  # noqa: E402

__all__ = [
    "figure_segregation_map",
    "case_ln_ratio_slope",
    "variant_slopes",
    "figure_convergence",
    "figure_temperature",
    "figure_number_density",
    "figure_number_ratio",
    "figure_volume_fraction",
    "figure_chute_theory",
]


def _load(profiles: list[str], theory: list[str]):
    """(profile table, main theory table, theory sidecar) per case; the sidecar gains the
    chute theory's variants (``theory_variants.csv`` beside ``theory.csv``) under "variants"."""
    out = []
    for p, t in zip(profiles, theory, strict=True):
        meta_path = Path(t).with_suffix(".json")
        meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
        variants_path = Path(t).with_name("theory_variants.csv")
        if variants_path.exists():
            long = pd.read_csv(variants_path)
            meta["variants"] = {v: g for v, g in long.groupby("variant", sort=False)}
        prof = pd.read_csv(p)
        prof_meta = Path(p).with_suffix(".json")
        prof.attrs["meta"] = json.loads(prof_meta.read_text()) if prof_meta.exists() else {}
        prof.attrs["blocks"] = read_profile_blocks(p)  # per-block n_i: the slope's block SE
        out.append((prof, pd.read_csv(t), meta))
    return out


NOT_CONVERGED = "NOT CONVERGED"


def is_converged(prof: pd.DataFrame) -> bool | None:
    """The convergence gate's decision recorded beside a profile table (None if absent)."""
    meta = prof.attrs.get("meta", {})
    return meta["converged"] if "converged" in meta else None


def _flag_cases(cases: list[dict], data) -> tuple[list[dict], list[str]]:
    """Case summaries with " [NOT CONVERGED]" appended to the labels of refused runs."""
    flagged, bad = [], []
    for case, (prof, _t, _m) in zip(cases, data, strict=True):
        if is_converged(prof) is False:
            bad.append(case["case"])
            case = {**case, "label": f"{case['label']} [{NOT_CONVERGED}]"}
        flagged.append(case)
    return flagged, bad


def _mark_not_converged(ax, bad: list[str]) -> None:
    """Draw a figure with a run that has not converged visibly as such: grey hatching over the
    axes, a watermark and the cases named in the title."""
    if not bad:
        return
    _hatch_axes(ax, "0.8")
    ax.text(
        0.5,
        0.5,
        NOT_CONVERGED,
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=26,
        color="0.6",
        alpha=0.5,
        rotation=25,
        zorder=0.6,
    )
    ax.set_title(
        f"{ax.get_title()}\n{NOT_CONVERGED}: {', '.join(bad)}", fontsize=9, color="darkred"
    )


def _converged_column(table: pd.DataFrame, data, cases) -> pd.DataFrame:
    conv = {c["case"]: is_converged(p) for c, (p, _t, _m) in zip(cases, data, strict=True)}
    if "case" in table:
        table.insert(1, "converged", table["case"].map(conv))
    return table


#: Legend names of chute-theory variants whose temperature is fitted to the simulated slope.
FITTED_LABEL = "effective T (fitted to the simulated slope)"


def _theory_for_plot(theo: pd.DataFrame, meta: dict, z_top: float):
    """The main theory line, or every chute-theory variant of the paper's theory, cropped to
    the figure (the inelastic GHD variants have their own figure,
    :mod:`analysis.report.inelastic`)."""
    if "variants" in meta:
        return {
            (FITTED_LABEL if k == "effective T" else k): _crop(v, z_top)
            for k, v in meta["variants"].items()
            if not k.startswith(GHD_PREFIX)
        }
    return _crop(theo, z_top)


def temperature_is_fitted(meta: dict) -> bool:
    """Whether the case's theory line uses a temperature fitted to the simulated ln(n1/n2)."""
    return meta.get("temperature_mode", "measured") in ("effective_constant", "effective_linear")


def effective_over_measured(meta: dict, z_lo: float, z_hi: float) -> tuple[float, float]:
    r"""Mean effective temperature over the mean measured one on [z_lo, z_hi], with its SE.

    .. math::

        \frac{\bar T_{eff}}{\bar T} = \frac{\langle T_{eff}(z)\rangle}{\langle T_{fit}(z)
        \rangle},

    the averages over a uniform grid of the range; :math:`T_{fit}` the quadratic fit of the
    measured temperature (theory.json ``temperature_fit``), :math:`T_{eff}` the constant
    (Figs. 9-10) or linear (Figs. 19-20) effective temperature. Its SE propagates the
    effective temperature's error only (the measured T is known far better). This ratio is the
    paper's finding for frictional particles (Sec. V A: slopes of the theory with the measured T
    "more than an order of magnitude" too large, M ∝ 1/T).

    Returns
    -------
    ratio, se : float
        NaN when the sidecar has no effective temperature.
    """
    eff = meta.get("effective_temperature") or {}
    fit = meta.get("temperature_fit")
    if not fit or not eff or "fit_failed" in eff:
        return math.nan, math.nan
    z = np.linspace(z_lo, z_hi, 101)
    t_meas = float(np.polynomial.polynomial.polyval(z, np.asarray(fit["coefficients"])).mean())
    if "value" in eff:
        t_eff, se = float(eff["value"]), float(eff.get("standard_error", math.nan))
    else:
        zm = float(z.mean())
        t_eff = float(eff["a"] + eff["b"] * zm)
        se = float(math.hypot(eff.get("a_se", math.nan), zm * eff.get("b_se", math.nan)))
    return t_eff / t_meas, se / t_meas


def _top_of_bed(profiles: list[pd.DataFrame], column: str | None = None) -> float:
    """Height above which a figure shows nothing: the highest bin with data, plus a margin."""
    tops = []
    for prof in profiles:
        if column is None:
            total = prof["n1"] + prof["n2"]
            has = total >= 1e-3 * total.max()
        else:
            has = np.isfinite(prof[column]) & (prof[column] != 0)
        tops.append(float(prof.loc[has, "z"].max()) if has.any() else float(prof["z"].max()))
    return 1.1 * max(tops) + 1.0


def _crop(theory: pd.DataFrame, z_top: float) -> pd.DataFrame:
    return theory[theory["z"] <= z_top]


def _boundary_errors(meta: dict) -> dict[str, float]:
    """Relative errors the theory inherits from n_i(z0) (absolute for ln_ratio)."""
    n0, se = np.asarray(meta.get("n0", [1, 1])), np.asarray(meta.get("n0_se", [0, 0]))
    e1, e2 = se / n0
    return {
        "n1": e1,
        "n2": e2,
        "nu": math.hypot(e1, e2) / math.sqrt(2),
        "ln_ratio": math.hypot(e1, e2),
    }


def _region_rows(case: dict, prof, theo, meta, columns, comparison) -> list[dict]:
    """Agreement per column in three regions of the bed.

    ``bulk``: z̄ at or above ``agreement_height`` (outside the wall layering); ``near floor``: below
    it; ``dense``: bins whose *measured* volume fraction is at least ``dilute_volume_fraction``
    (wherever they are). Each row also gives the measured ν range of its bins.
    """
    err = _boundary_errors(meta)
    z = prof["z"].to_numpy()
    nu = prof["nu"].to_numpy()
    measured = well_measured(prof, comparison["max_relative_error"])
    h, nu_d = case["agreement_height"], comparison["dilute_volume_fraction"]
    regions = {
        f"bulk, z >= {h:g}": measured & (z >= h),
        f"near floor, z < {h:g}": measured & (z < h),
        f"dense, nu >= {nu_d:g}": measured & (nu >= nu_d),
    }
    rows = []
    for column in columns:
        for region, mask in regions.items():
            stats = region_agreement(prof, theo, column, mask, err[column])
            nu_range = (
                (float(nu[mask].min()), float(nu[mask].max()))
                if mask.any()
                else (math.nan, math.nan)
            )
            rows.append(
                {
                    "case": case["case"],
                    "quantity": column,
                    "region": region,
                    **stats,
                    "nu_min": nu_range[0],
                    "nu_max": nu_range[1],
                }
            )
    return rows


def _annotate(ax, table: pd.DataFrame, what: str) -> None:
    """Write the agreement numbers into the axes, so the figure carries its own verdict."""
    lines = [
        f"{r.quantity}, {r.region}: {what} = {r.chi2_per_bin:.2g} ({r.n_bins} bins)"
        for r in table.itertuples()
        if r.n_bins > 0
    ]
    ax.text(
        0.98,
        0.98,
        "\n".join(lines),
        transform=ax.transAxes,
        ha="right",
        va="top",
        fontsize=6,
        family="monospace",
        bbox={"fc": "white", "alpha": 0.8, "lw": 0},
    )


def _save(fig, png: str, table: pd.DataFrame, csv: str) -> None:
    atomic_figure_and_table(fig, png, table, csv)
    plt.close(fig)


def figure_number_density(
    profiles: list[str],
    theory: list[str],
    png: str,
    csv: str,
    *,
    name: str,
    paper_figure: int,
    title: str,
    cases: list[dict],
    comparison: dict,
) -> pd.DataFrame:
    """Number densities n̄_1(z̄), n̄_2(z̄) of one case against Eq. 11 (paper Figs. 3, 12).

    Parameters
    ----------
    profiles, theory : list of str
        Profile and theory tables of the cases (one case for this kind).
    png, csv : str
        Figure and comparison table to write.
    name, paper_figure, title : str, int, str
        Figure identity.
    cases : list of dict
        Case summaries (label, radius_ratio, density_ratio, temperature, seed, ...).
    comparison : dict
        ``max_relative_error``, ``agreement_height``, ``dilute_volume_fraction``.

    Returns
    -------
    pandas.DataFrame
        The comparison table (per quantity and region: χ² per bin, fraction within 2σ, ...).
    """
    data = _load(profiles, theory)
    cases, bad = _flag_cases(cases, data)
    (prof, theo, meta), case = data[0], cases[0]
    z_top = _top_of_bed([prof])
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    plot_number_density(prof[prof["z"] <= z_top], theory=_theory_for_plot(theo, meta, z_top), ax=ax)
    ax.set_xlim(0.0, z_top)
    ax.set_title(f"{title}\n{case['label']}", fontsize=9)
    rows = _region_rows(case, prof, theo, meta, ("n1", "n2", "nu"), comparison)
    table = _converged_column(pd.DataFrame(rows), data, cases)
    if temperature_is_fitted(meta):
        # the theory's T was fitted to this run's ln(n1/n2): say so, with the fitted/measured T
        slope = meta.get("ln_ratio_slope") or {}
        z_lo = slope.get("z_lo", meta.get("temperature_fit", {}).get("domain", [0, 1])[0])
        z_hi = slope.get("z_hi", meta.get("temperature_fit", {}).get("domain", [0, 1])[1])
        ratio, ratio_se = effective_over_measured(meta, z_lo, z_hi)
        table["theory_temperature_fitted"] = True
        table["T_eff / T_measured"] = ratio
        table["T_eff / T_measured se"] = ratio_se
        ax.set_title(
            f"{ax.get_title()}\ntheory: T fitted to the simulated ln(n1/n2) slope, "
            f"T̄eff/T̄ = {ratio:.3g} ± {ratio_se:.2g}",
            fontsize=9,
        )
    _annotate(ax, table[table["quantity"].isin(["n1", "n2"])], "χ²/bin")
    _mark_not_converged(ax, bad)
    _save(fig, png, table, csv)
    return table


def _ylim_to_points(ax, profiles: list[pd.DataFrame], max_relative_error: float) -> None:
    """Scale the y axis to the well-measured simulation points (theory lines that run off
    steeply, e.g. with the measured DEM temperature, are clipped; their slopes are in the
    table)."""
    lo, hi = math.inf, -math.inf
    for prof in profiles:
        ok = well_measured(prof, max_relative_error) & np.isfinite(prof["ln_ratio"]).to_numpy()
        if ok.any():
            y = prof["ln_ratio"].to_numpy()[ok]
            se = np.nan_to_num(prof["ln_ratio_se"].to_numpy()[ok]) if "ln_ratio_se" in prof else 0.0
            lo, hi = min(lo, float(np.min(y - se))), max(hi, float(np.max(y + se)))
    if math.isfinite(lo):
        pad = 0.25 * (hi - lo) + 0.25
        ax.set_ylim(lo - pad, hi + pad)


def _is_box(case: dict) -> bool:
    """Whether a case summary is an isothermal box at its ``temperature`` (not a chute).

    Its ``kind`` (``case_summary`` of the workflow), else its engine's in the registry
    (:func:`granseg.engine.engine_kind`).
    """
    return engine_kind(case) == "box"


def case_ln_ratio_slope(case: dict, prof: pd.DataFrame, max_relative_error: float) -> dict:
    """The simulated ln(n1/n2) slope of one case, as every figure reports it.

    :func:`analysis.comparison.agreement.ln_ratio_slope` over the well-measured bins from the case's
    lowest compared height: for the MC the first bin above the floor contact bin (the contact bin's
    ratio of bin averages is weighted toward the contact peak, not the bin centre), for chutes the
    case's ``agreement_height``. Its standard error comes from the profile's blocks
    (``prof.attrs["blocks"]``, ``profiles_blocks.npz`` beside the table) when they were written,
    else it is the plain weighted-least-squares one.
    """
    width = float((prof["z_hi"] - prof["z_lo"]).iloc[0]) if "z_hi" in prof else 0.0
    z_min = 1.0 + width if _is_box(case) else case["agreement_height"]
    return ln_ratio_slope(prof, max_relative_error, z_min=z_min, blocks=prof.attrs.get("blocks"))


#: ``theory_se_source`` of a slope table when theory.json has no ``variant_slopes_se`` entry.
THEORY_SE_MISSING = "not in theory.json variant_slopes_se: taken as 0"


def theory_slope_se(meta: dict, variant: str) -> tuple[float, str]:
    """Standard error of a theory variant's ln(n1/n2) slope from ``theory.json``, and its source.

    ``variant_slopes_se`` {variant: se} (the theory's inputs propagated to its slope); a missing
    entry counts as 0, and the returned source says so (:data:`THEORY_SE_MISSING`).
    """
    se = (meta.get("variant_slopes_se") or {}).get(variant)
    if se is None or not np.isfinite(se):
        return 0.0, THEORY_SE_MISSING
    return float(se), "theory.json variant_slopes_se"


def figure_number_ratio(
    profiles: list[str],
    theory: list[str],
    png: str,
    csv: str,
    *,
    name: str,
    paper_figure: int,
    title: str,
    cases: list[dict],
    comparison: dict,
) -> pd.DataFrame:
    r"""Number ratio ln(n1/n2) against height for several cases (paper Figs. 4, 13).

    The table holds, per case, the fitted slope M of ln(n1/n2) over the well-measured bins with its
    standard error, the theory's slope over the same range, the equal-size prediction
    :math:`M = -(1-\bar m)/\bar T` (Eq. 22), and their difference in standard errors; plus the
    region agreement of ln(n1/n2) with the full theory line. M's SE is the block SE of the
    estimator (:func:`case_ln_ratio_slope`); the deviation from the theory slope is in units of
    :math:`\sqrt{\sigma_{sim}^2 + \sigma_{theory}^2}`, with the theory's SE from
    ``theory.json`` ``variant_slopes_se`` (``theory_se``; 0 when missing, as
    ``theory_se_source`` says). ``fit_chi2_per_dof`` is the straight line's misfit (curvature).
    """
    data = _load(profiles, theory)
    cases, bad = _flag_cases(cases, data)
    z_top = _top_of_bed([p for p, _, _ in data], "ln_ratio")
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    plot_number_ratio(
        [
            (c["label"], p, _theory_for_plot(t, m, z_top))
            for c, (p, t, m) in zip(cases, data, strict=True)
        ],
        ax=ax,
    )
    ax.set_xlim(0.0, z_top)
    _ylim_to_points(ax, [p for p, _, _ in data], comparison["max_relative_error"])
    ax.set_title(title, fontsize=9)
    rows = []
    for case, (prof, theo, meta) in zip(cases, data, strict=True):
        fit = case_ln_ratio_slope(case, prof, comparison["max_relative_error"])
        theory_slope = line_slope(theo, fit["z_lo"], fit["z_hi"], fit)
        # the main theory line is the first variant of a chute theory, "full" otherwise
        theory_se, theory_se_source = theory_slope_se(
            meta, next(iter(meta.get("variants") or {}), "full")
        )
        m2 = case["masses"][1]
        # Eq. 22 (exact for equal sizes) needs a constant T: the isothermal MC only
        eq22 = -(1.0 - m2) / case["temperature"] if _is_box(case) else math.nan
        row = {
            "case": case["case"],
            "quantity": "slope of ln(n1/n2)",
            "region": f"{fit['z_lo']:.2f} <= z <= {fit['z_hi']:.2f}",
            "sim_slope": fit["slope"],
            "sim_slope_se": fit["slope_se"],
            "sim_slope_se_method": fit["slope_se_method"],
            "sim_slope_se_fit": fit["slope_se_fit"],
            "theory_slope": theory_slope,
            "theory_se": theory_se,
            "theory_se_source": theory_se_source,
            "eq22_slope": eq22,
            "dev_from_eq22_in_se": (fit["slope"] - eq22) / fit["slope_se"],
            # sqrt(se_sim^2 + se_theory^2): both slopes are estimates
            "dev_from_theory_in_se": deviation_in_se(
                fit["slope"], fit["slope_se"], theory_slope, theory_se
            ),
            # straight-line misfit (curvature of ln(n1/n2)); it does not scale the SE
            "fit_chi2_per_dof": fit["chi2_per_dof"],
            "n_bins": fit["n_bins"],
        }
        for label, g in meta.get("variants", {}).items():
            slope = line_slope(g, fit["z_lo"], fit["z_hi"], fit)
            if np.isfinite(slope):
                row[f"slope, theory {label}"] = slope
        if "measured T" in meta.get("variants", {}):
            ratio = row["slope, theory measured T"] / fit["slope"]
            mt_se = theory_slope_se(meta, "measured T")[0]
            row["measured-T slope / simulated slope"] = ratio
            # relative errors of both slopes combined
            row["measured-T slope / simulated slope se"] = abs(ratio) * math.hypot(
                fit["slope_se"] / fit["slope"], mt_se / row["slope, theory measured T"]
            )
        fitted = temperature_is_fitted(meta)
        row["theory_temperature_fitted"] = fitted
        if fitted:
            # the main theory line reproduces the slope by construction: report the fitted
            # temperature against the measured one instead of a slope "agreement"
            ratio, ratio_se = effective_over_measured(meta, fit["z_lo"], fit["z_hi"])
            row["T_eff / T_measured"] = ratio
            row["T_eff / T_measured se"] = ratio_se
            row["dev_from_theory_in_se"] = math.nan
        rows.append(row)
        rows += _region_rows(case, prof, theo, meta, ("ln_ratio",), comparison)
    table = _converged_column(pd.DataFrame(rows), data, cases)
    fitted_of = {
        c["case"]: temperature_is_fitted(m) for c, (_p, _t, m) in zip(cases, data, strict=True)
    }
    table["theory_temperature_fitted"] = table["case"].map(fitted_of)
    slopes = table[table["quantity"] == "slope of ln(n1/n2)"]
    text = []
    for r, c in zip(slopes.to_dict("records"), cases, strict=True):
        line = f"{r['case']}: M = {r['sim_slope']:.3f} ± {r['sim_slope_se']:.3f}; "
        if r["theory_temperature_fitted"]:
            line += (
                f"T fitted to M: T̄eff/T̄ = {r['T_eff / T_measured']:.3g}"
                f" ± {r['T_eff / T_measured se']:.2g}"
            )
            if np.isfinite(r.get("slope, theory measured T", math.nan)):
                line += (
                    f"; measured-T theory {r['slope, theory measured T']:.3g}"
                    f" ({r['measured-T slope / simulated slope']:.3g}×)"
                )
        else:
            line += f"theory {r['theory_slope']:.3f}"
        if np.isfinite(r["eq22_slope"]) and c["radius_ratio"] == 1:
            line += f"; Eq. 22 {r['eq22_slope']:.3f}"
        if c["case"] in bad:
            line += f" [{NOT_CONVERGED}]"
        text.append(line)
    ax.text(
        0.02,
        0.02,
        "\n".join(text),
        transform=ax.transAxes,
        ha="left",
        va="bottom",
        fontsize=6,
        family="monospace",
        bbox={"fc": "white", "alpha": 0.8, "lw": 0},
    )
    _mark_not_converged(ax, bad)
    _save(fig, png, table, csv)
    return table


def figure_volume_fraction(
    profiles: list[str],
    theory: list[str],
    png: str,
    csv: str,
    *,
    name: str,
    paper_figure: int,
    title: str,
    cases: list[dict],
    comparison: dict,
) -> pd.DataFrame:
    """Volume fraction ν(z̄) for several cases with the theory's ν (paper Fig. 14)."""
    data = _load(profiles, theory)
    cases, bad = _flag_cases(cases, data)
    z_top = _top_of_bed([p for p, _, _ in data])
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    plot_volume_fraction(
        [
            (c["label"], p[p["z"] <= z_top], _crop(t, z_top).assign(nu=_crop(t, z_top)["nu_slab"]))
            for c, (p, t, _) in zip(cases, data, strict=True)
        ],
        ax=ax,
    )
    ax.set_xlim(0.0, z_top)
    ax.set_title(title, fontsize=9)
    rows = []
    for case, (prof, theo, meta) in zip(cases, data, strict=True):
        rows += _region_rows(case, prof, theo, meta, ("nu",), comparison)
    table = _converged_column(pd.DataFrame(rows), data, cases)
    _annotate(ax, table[~table["region"].str.startswith("dense")], "χ²/bin")
    _mark_not_converged(ax, bad)
    _save(fig, png, table, csv)
    return table


def figure_temperature(
    profiles: list[str],
    theory: list[str],
    png: str,
    csv: str,
    *,
    name: str,
    paper_figure: int,
    title: str,
    cases: list[dict],
    comparison: dict,
) -> pd.DataFrame:
    """Granular temperature T̄(z̄) of a chute case with its quadratic fit (Figs. 6, 11, 17).

    Points: mixture and per-species temperatures about the local mean velocity; line: the
    second-order polynomial that the chute theory uses (from the theory sidecar). The table gives
    the fit coefficients with standard errors and χ², and the mean ratio T̄_2/T̄_1 over the
    well-measured bins (equipartition would give 1).
    """
    data = _load(profiles, theory)
    cases, bad = _flag_cases(cases, data)
    (prof, _theo, meta), case = data[0], cases[0]
    fit = meta["temperature_fit"]
    coef = np.asarray(fit["coefficients"])
    z_top = _top_of_bed([prof])
    shown = prof[(prof["z"] <= z_top) & np.isfinite(prof["T"])]
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    plot_temperature(
        shown, fit=lambda z: np.polynomial.polynomial.polyval(z, coef), ax=ax, per_species=True
    )
    ax.set_xlim(0.0, z_top)
    ax.set_title(f"{title}\n{case['label']}", fontsize=9)
    se = np.sqrt(np.diag(np.asarray(fit["covariance"])))
    rows = [
        {"case": case["case"], "quantity": f"T fit c{k}", "value": c, "se": e}
        for k, (c, e) in enumerate(zip(coef, se, strict=True))
    ]
    rows.append(
        {
            "case": case["case"],
            "quantity": "T fit chi2/dof",
            "value": fit["chi2"] / max(fit["dof"], 1),
            "se": math.nan,
        }
    )
    ok = well_measured(prof, comparison["max_relative_error"])
    ratio = (prof["T2"] / prof["T1"])[ok]
    rows.append(
        {
            "case": case["case"],
            "quantity": "mean T2/T1 (well-measured bins)",
            "value": float(ratio.mean()),
            "se": float(ratio.std(ddof=1) / np.sqrt(len(ratio))) if len(ratio) > 1 else math.nan,
        }
    )
    table = _converged_column(pd.DataFrame(rows), data, cases)
    _mark_not_converged(ax, bad)
    _save(fig, png, table, csv)
    return table


#: Case fields a segregation map may put on its x axis besides a sweep's own fields.
MAP_FIELDS = ("radius_ratio", "density_ratio", "temperature", "beta_deg")


def _map_values(cases: list[dict]) -> tuple[list[str], list[dict]]:
    """The fields that vary across the cases (sweep fields first) and each case's values."""
    fields = list(dict.fromkeys(k for c in cases for k in c.get("sweep", {}).get("point", {})))
    fields += [f for f in MAP_FIELDS if f not in fields]
    values = []
    for c in cases:
        point = c.get("sweep", {}).get("point", {})
        values.append({f: point[f] if f in point else c.get(f) for f in fields})
    varying = [f for f in fields if len({str(v[f]) for v in values}) > 1]
    if not varying:
        raise ValueError(
            f"segregation map: the cases {[c['case'] for c in cases]} differ in none of "
            f"{', '.join(fields)}; a map needs a swept parameter"
        )
    for c, v in zip(cases, values, strict=True):
        missing = [f for f in varying if v[f] is None]
        if missing:
            raise ValueError(
                f"segregation map: case {c['case']} has no value of {', '.join(missing)} (a "
                "hand-written case joins a map only over case fields)"
            )
    return varying, values


def variant_slopes(
    case: dict, theo: pd.DataFrame, meta: dict, z_lo: float, z_hi: float, fit: dict | None = None
) -> dict[str, float]:
    r"""ln(n1/n2) slopes over [z_lo, z_hi] of the full theory and its two ablations.

    The three variants of :data:`theory.ablations.VARIANTS` (docs/theory.md §3.6, Eq. 27):
    full, no temperature diffusion (B_i = 0), no pressure diffusion (no m_i g cos β term),
    from the case's boundary densities n_i(z0) (``theory.json``). Chute cases whose theory
    sidecar holds the three variants (``theory_temperature: measured``) use them; otherwise
    :func:`theory.ablations.chute_ablations` solves them here, with the constant T̄ and β = 0
    for the isothermal MC (where dT/dz = 0, so "no temperature diffusion" *is* the full theory)
    and the measured quadratic T(z) for chutes. "full" of an MC case is its ``theory.csv``
    (Eq. 11; :func:`theory.equilibrium.chute_profile` reduces to it).

    Each slope is the project's one estimator, :func:`analysis.comparison.agreement.line_slope`:
    weighted least squares at the simulation's bins with its weights 1/σ² when ``fit`` is given (the
    estimator of the simulated slope and of ``theory.json``'s ``variant_slopes``), else equal
    weights on the theory's points.
    """
    variants = meta.get("variants", {})
    # the theory is imported where it is solved: most figure jobs never need it (start-up cost)
    from theory.ablations import VARIANTS, chute_ablations
    from theory.fits import PolynomialTemperature

    if all(v in variants for v in VARIANTS):
        tables = {v: variants[v] for v in VARIANTS}
    else:
        if _is_box(case):
            temperature, beta = PolynomialTemperature((case["temperature"],)), 0.0
        else:
            temperature = PolynomialTemperature(meta["temperature_fit"]["coefficients"])
            beta = case["beta_deg"]
        z = theo["z"].to_numpy()
        z = z[(z >= z_lo - 1.0) & (z <= z_hi + 1.0)]
        long = chute_ablations(
            z, meta["z0"], meta["n0"], case["radii"], case["masses"], temperature, beta
        )
        tables = {v: g for v, g in long.groupby("variant", sort=False)}
        if _is_box(case):
            tables["full"] = theo
    return {v: line_slope(tables[v], z_lo, z_hi, fit) for v in VARIANTS}


def _map_rows(cases, data, fields, values, comparison) -> list[dict]:
    rows = []
    for case, (prof, theo, meta), vals in zip(cases, data, values, strict=True):
        fit = case_ln_ratio_slope(case, prof, comparison["max_relative_error"])
        slopes = variant_slopes(case, theo, meta, fit["z_lo"], fit["z_hi"], fit)
        gate = ((prof.attrs.get("meta") or {}).get("convergence") or {}).get("slope") or {}
        row = {"case": case["case"], "seed": case["seed"]}
        row.update({f: vals[f] for f in fields})
        row.update(
            {
                "sim_slope": fit["slope"],
                "sim_slope_se": fit["slope_se"],
                "sim_slope_se_method": fit["slope_se_method"],
                "z_lo": fit["z_lo"],
                "z_hi": fit["z_hi"],
                "n_bins": fit["n_bins"],
                "fit_chi2_per_dof": fit["chi2_per_dof"],
                "gate_slope": gate.get("mean", math.nan),
                "gate_slope_se": gate.get("se", math.nan),
            }
        )
        sources = set()
        for v, slope in slopes.items():
            th_se, source = theory_slope_se(meta, v)
            sources.add(source)
            row[f"theory {v}"] = slope
            row[f"theory {v} se"] = th_se
            # combined error sqrt(se_sim^2 + se_theory^2)
            row[f"dev {v} in se"] = deviation_in_se(fit["slope"], fit["slope_se"], slope, th_se)
        row["theory_se_source"] = "; ".join(sorted(sources))
        fitted = temperature_is_fitted(meta)
        row["theory_temperature_fitted"] = fitted
        rows.append(row)
    return rows


def _draw_map(axes, table: pd.DataFrame, x: str, groups: list[str]) -> None:
    from theory.ablations import VARIANTS

    ax, ax_dev = axes
    styles = {"full": "-", "no temperature diffusion": "--", "no pressure diffusion": ":"}
    markers = {"full": "s", "no temperature diffusion": "^", "no pressure diffusion": "v"}
    keyed = table.groupby(groups, sort=False) if groups else [((), table)]
    for i, (key, g) in enumerate(keyed):
        g = g.sort_values(x)
        color = f"C{i}"
        suffix = (
            ""
            if not groups
            else " ("
            + ", ".join(
                f"{f}={k}"
                for f, k in zip(groups, key if isinstance(key, tuple) else (key,), strict=True)
            )
            + ")"
        )
        ax.errorbar(
            g[x],
            g["sim_slope"],
            yerr=g["sim_slope_se"],
            fmt="o",
            color=color,
            ms=5,
            capsize=3,
            label=f"simulation ± SE{suffix}",
            zorder=3,
        )
        for j, v in enumerate(VARIANTS):
            ax.plot(
                g[x],
                g[f"theory {v}"],
                styles[v],
                marker=markers[v],
                ms=3,
                color=color,
                alpha=0.8,
                label=f"theory, {v}{suffix}",
            )
            ax_dev.plot(
                np.asarray(g[x]) + (j - 1) * 0.01 * np.ptp(table[x]),
                g[f"dev {v} in se"],
                markers[v],
                color=color,
                ms=5,
                label=f"{v}{suffix}",
            )
    ax.axhline(0.0, color="0.7", lw=0.8, zorder=0)
    ax.set_xlabel(x)
    ax.set_ylabel(r"slope of $\ln(n_1/n_2)$ [1/R1]")
    ax.legend(fontsize=6, loc="best")
    ax_dev.axhspan(-2.0, 2.0, color="C2", alpha=0.12, lw=0, label="±2 SE")
    ax_dev.axhline(0.0, color="0.5", lw=0.8)
    ax_dev.set_xlabel(x)
    ax_dev.set_ylabel("(simulation − theory) / SE")
    ax_dev.legend(fontsize=6, loc="best")


def figure_segregation_map(
    profiles: list[str],
    theory: list[str],
    png: str,
    csv: str,
    *,
    name: str,
    paper_figure: int,
    title: str,
    cases: list[dict],
    comparison: dict,
) -> pd.DataFrame:
    r"""Steady segregation against the swept parameter, simulation beside three theories.

    The segregation measure is the slope M of ln(n1/n2) against height of each case's
    converged profile (:func:`case_ln_ratio_slope`, the slope of the number-ratio figures, with
    its standard error); the gate's per-frame slope over the analysed window
    (``profiles.json`` ``convergence.slope``, a logistic regression of the species label on
    height) is listed beside it. The theory slopes are fitted to the theory's ln(n1/n2) over the
    same height range, for the full theory and the two ablations of Eq. 27
    (:func:`variant_slopes`). The x axis is the parameter that varies across the cases (a sweep's
    grid field, or radius_ratio, density_ratio, temperature, beta_deg); further varying fields
    give separate series. Left: M against the parameter, points with error bars, the theories
    as lines through their per-case values. Right: (M − M_theory)/SE per case and variant.

    Returns
    -------
    pandas.DataFrame
        One row per case: the parameter values, M ± SE, the fit range, the gate's slope ± SE,
        each variant's slope and its deviation in standard errors, ``converged``.
    """
    data = _load(profiles, theory)
    cases, bad = _flag_cases(cases, data)
    fields, values = _map_values(cases)
    x, groups = fields[0], fields[1:]
    table = _converged_column(
        pd.DataFrame(_map_rows(cases, data, fields, values, comparison)), data, cases
    )
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    _draw_map(axes, table, x, groups)
    axes[0].set_title(title, fontsize=9)
    if all(_is_box(c) for c in cases):
        axes[0].set_title(
            f"{title}\nisothermal MC: dT/dz = 0, so no-T-diffusion = full theory; no pressure "
            "diffusion: no gravity term, uniform ratio (slope 0)",
            fontsize=8,
        )
    _mark_not_converged(axes[0], bad)
    fig.tight_layout()
    _save(fig, png, table, csv)
    return table


def figure_chute_theory(
    profiles: list[str],
    theory: list[str],
    png: str,
    csv: str,
    *,
    name: str,
    paper_figure: int | None,
    title: str | None,
    cases: list[dict],
    comparison: dict,
) -> pd.DataFrame:
    r"""Theory-only chute figure: n̄_i(z̄) and ln(n1/n2) for the three variants (Figs. 8, 18).

    ``theory`` is the one solved table (``chute_theory/<name>.csv``,
    :func:`theory.ablations.solve_chute_theory`: ``variant``, ``z``, ``n1``, ``n2``,
    ``ln_ratio``), ``profiles`` is empty and ``cases`` holds the one ``chute_theory:`` entry it
    was solved with (``radius_ratio``, ``density_ratio``, ``beta_deg``, ``z0``,
    ``temperature_source``, ...). The table gives, per variant, the change of ln(n1/n2) from z0
    to z0 + 5 R1 and from z0 up to the top of the solved range, so the effect of each mechanism
    is a number. For equal sizes it adds the coefficients B_1 − B_2 against ν
    (:func:`theory.ablations.equal_size_temperature_diffusion`): temperature diffusion leaves the
    equal-size number ratio unchanged only if B_1 = B_2.
    """
    (entry,) = cases
    (theory,) = theory
    radius_ratio, density_ratio = entry["radius_ratio"], entry["density_ratio"]
    beta_deg, z0 = entry["beta_deg"], entry["z0"]
    temperature_source = entry["temperature_source"]
    long = pd.read_csv(theory)
    variants = {v: g for v, g in long.groupby("variant", sort=False)}
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.2))
    plot_theory_profiles(
        variants, ("n1", "n2"), (r"$\bar n_1$", r"$\bar n_2$"), ax=ax1, ylabel=r"$\bar n_i$"
    )
    ax1.set_ylim(bottom=0)
    plot_theory_profiles(
        variants,
        ("ln_ratio",),
        (r"$\ln(\bar n_1/\bar n_2)$",),
        ax=ax2,
        ylabel=r"$\ln(\bar n_1/\bar n_2)$",
    )
    fig.suptitle(
        f"Fig. {paper_figure} (theory only): R = {radius_ratio:g}, ρ = {density_ratio:g}, "
        f"β = {beta_deg:g}°; {temperature_source}",
        fontsize=8,
    )
    rows = []
    for v, g in variants.items():
        g = g[np.isfinite(g["ln_ratio"])]
        at = lambda zz, g=g: float(np.interp(zz, g["z"], g["ln_ratio"]))  # noqa: E731
        top = float(g["z"].max())
        rows.append(
            {
                "variant": v,
                "quantity": "change of ln(n1/n2)",
                "z_from": z0,
                "z_to": z0 + 5.0,
                "value": at(z0 + 5.0) - at(z0),
            }
        )
        rows.append(
            {
                "variant": v,
                "quantity": "change of ln(n1/n2)",
                "z_from": z0,
                "z_to": top,
                "value": at(top) - at(z0),
            }
        )
        rows.append(
            {
                "variant": v,
                "quantity": "lowest height with a fluid solution",
                "z_from": math.nan,
                "z_to": math.nan,
                "value": float(g["z"].min()),
            }
        )
    if radius_ratio == 1.0:
        from theory.ablations import equal_size_temperature_diffusion

        coef = equal_size_temperature_diffusion(density_ratio)
        for r in coef.itertuples():
            rows.append(
                {
                    "variant": "equal sizes",
                    "quantity": f"B1 - B2 at nu = {r.nu:g}",
                    "z_from": math.nan,
                    "z_to": math.nan,
                    "value": r.B1_minus_B2,
                }
            )
        ax2.text(
            0.02,
            0.02,
            "B1 − B2 (equal sizes, x1 = 0.5): "
            + ", ".join(
                f"{r.B1_minus_B2:.3g} at ν={r.nu:g}"
                for r in coef.itertuples()
                if r.nu in (1e-6, 0.3)
            ),
            transform=ax2.transAxes,
            fontsize=6,
            family="monospace",
        )
    table = pd.DataFrame(rows)
    _save(fig, png, table, csv)
    return table


def figure_convergence(
    profiles: list[str],
    theory: list[str],
    png: str,
    csv: str,
    *,
    name: str,
    paper_figure: int | None,
    title: str | None,
    cases: list[dict],
    comparison: dict,
) -> pd.DataFrame:
    """Convergence panel of one chute case: gap(t), the ln(n1/n2) slope(t), block-SE plateau.

    ``profiles`` is the case's ``convergence.csv`` (the per-frame series of the gate), ``theory``
    its ``profiles.json`` (the gate's report) and ``cases`` its summary (``case``, ``label``).

    Left: the species mean-height gap z̄1 − z̄2 per frame from the start of the run, the
    analysed window shaded, the fitted relaxation gap(t) = g∞ + (g0 − g∞) exp(−t/τ_seg)
    (:func:`analysis.convergence.gate.fit_relaxation`) and the window mean ± its block SE. Middle:
    the per-frame ln(n1/n2) slope (:func:`analysis.observables.frame.segregation_slope`) with the
    window. Right: the standard error of the gap's window mean against block length
    (:func:`analysis.convergence.stationarity.block_se_curve`), with the block length used for the
    profile errors. A case the gate refused is titled NOT CONVERGED with the gate's reasons and
    hatched; a case whose window spans fewer than 10 integrated autocorrelation times of the gap
    (``profiles.json`` ``short_window``, :func:`analysis.convergence.gate.window_check`) says "short
    window" in its title.

    Returns
    -------
    pandas.DataFrame
        One row per watched series (mean, drift z, τ_corr, MSER at its cap, stationary) plus
        the case-level numbers (τ_seg, window, converged, gap and slope with their SEs).
    """
    ((convergence_csv,), (profiles_json,), (case,)) = (profiles, theory, cases)
    series = pd.read_csv(convergence_csv)
    meta = json.loads(Path(profiles_json).read_text())
    rep = meta["convergence"]
    t = series["t"].to_numpy()
    win = series["in_window"].to_numpy(dtype=bool)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    ax = axes[0]
    ax.plot(
        t,
        series["gap"],
        ".",
        ms=2,
        color="0.5" if not meta["converged"] else "C0",
        label="per frame",
    )
    if win.any():
        for a in axes[:2]:
            a.axvspan(t[win][0], t[win][-1], color="C2", alpha=0.12, lw=0, label="analysed window")
    fit = rep.get("fit") or {}
    if fit.get("resolved"):
        tt = np.linspace(0.0, t.max(), 400)
        ax.plot(
            tt,
            fit["g_inf"] + (fit["g0"] - fit["g_inf"]) * np.exp(-tt / fit["tau"]),
            "k-",
            lw=1.2,
            label=f"fit, τ_seg = {fit['tau']:.3g} ± {fit['tau_se']:.2g}",
        )
    gap = rep.get("gap") or {}
    if gap.get("mean") is not None and win.any():
        se = gap.get("se") or 0.0
        ax.hlines(
            gap["mean"],
            t[win][0],
            t[win][-1],
            colors="C3",
            lw=1.5,
            label=f"window mean {gap['mean']:.3g} ± {se:.2g}",
        )
    ax.set_xlabel("t (from the mixed start)")
    ax.set_ylabel(r"$\bar z_1 - \bar z_2$ [R1]")
    ax.legend(fontsize=6, loc="best")
    ax = axes[1]
    ax.plot(t, series["slope"], ".", ms=2, color="0.5" if not meta["converged"] else "C1")
    sl = rep.get("slope") or {}
    if sl.get("mean") is not None and win.any():
        ax.hlines(
            sl["mean"],
            t[win][0],
            t[win][-1],
            colors="C3",
            lw=1.5,
            label=f"window mean {sl['mean']:.3g} ± {(sl.get('se') or 0):.2g}",
        )
        ax.legend(fontsize=6, loc="best")
    ax.set_xlabel("t (from the mixed start)")
    ax.set_ylabel(r"per-frame slope of $\ln(n_1/n_2)$ [1/R1]")
    ax = axes[2]
    plateau = rep.get("block_se_plateau")
    if plateau:
        pl = pd.DataFrame(plateau)
        ax.plot(pl["block_length"], pl["se"], "o-", ms=3, label="SE of the gap's window mean")
        if rep.get("block_length"):
            ax.axvline(
                rep["block_length"],
                color="C3",
                ls="--",
                lw=1,
                label=f"profile blocks: {rep['n_blocks']} × {rep['block_length']:.3g}",
            )
        tc = (rep.get("tau_corr") or {}).get("gap")
        if tc:
            ax.axvline(tc, color="0.4", ls=":", lw=1, label=f"τ_corr(gap) = {tc:.3g}")
        se_tau = (rep.get("gap") or {}).get("se_tau_seg")
        if se_tau:
            ax.axhline(se_tau, color="C2", ls="-.", lw=1, label=f"SE from τ_seg: {se_tau:.2g}")
        used = (rep.get("gap") or {}).get("se")
        if used:
            ax.axhline(used, color="k", lw=0.8, label=f"reported SE {used:.2g}")
        ax.set_xscale("log", base=2)
        ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%.3g"))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=6, loc="best")
    ax.set_xlabel("block length (time)")
    ax.set_ylabel("block SE")
    status = "converged" if meta["converged"] else NOT_CONVERGED
    if meta.get("short_window"):
        # window < 10 tau_int of the gap (analysis.convergence.gate.window_check): too few
        # independent frames for the window to check itself
        status += f"; short window ({_window_taus(meta)})"
    head = f"Convergence of {case['case']} ({case['label']}): {status}"
    if not meta["converged"]:
        head += "\n" + "; ".join(rep.get("reasons", [])[:3])
        for a in axes:
            _hatch_axes(a, "0.85")
    fig.suptitle(head, fontsize=8, color="darkred" if not meta["converged"] else "black")
    rows = []
    for series_name, st in (rep.get("series") or {}).items():
        rows.append(
            {
                "case": case["case"],
                "converged": meta["converged"],
                "series": series_name,
                **{
                    k: st.get(k)
                    for k in (
                        "mean",
                        "drift",
                        "drift_z",
                        "thirds_z",
                        "tau_corr",
                        "mser_at_cap",
                        "stationary",
                    )
                },
            }
        )
    summary = {
        "case": case["case"],
        "converged": meta["converged"],
        "series": "case",
        "tau_seg": rep.get("tau_seg"),
        "t_start": rep.get("t_start"),
        "t_end": rep.get("t_end"),
        "needed_time": rep.get("needed_time"),
        "n_blocks": rep.get("n_blocks"),
        "block_length": rep.get("block_length"),
        "gap": gap.get("mean"),
        "gap_se": gap.get("se"),
        "gap_se_method": gap.get("se_method"),
        "slope": sl.get("mean"),
        "slope_se": sl.get("se"),
        "slope_se_method": sl.get("se_method"),
        "reasons": "; ".join(rep.get("reasons", [])),
        "engine_record_agreement": meta.get("convergence_agreement"),
        "gap_tau_int_frames": (meta.get("gap_tau_int") or {}).get("frames"),
        "gap_tau_int_time": (meta.get("gap_tau_int") or {}).get("time"),
        "window_frames": meta.get("window_frames"),
        "window_over_tau_int": meta.get("window_over_tau_int"),
        "short_window": meta.get("short_window"),
        "thirds_difference_in_se": (meta.get("window_thirds") or {}).get("difference_in_se"),
    }
    table = pd.DataFrame([summary, *rows])
    fig.tight_layout()
    _save(fig, png, table, csv)
    return table


def _window_taus(meta: dict) -> str:
    """'window = x tau_int of the gap' of a profiles.json (n/a when not measured)."""
    r = meta.get("window_over_tau_int")
    return f"window = {r:.3g} τ_int of the gap" if r is not None else "τ_int of the gap n/a"


def _hatch_axes(ax: matplotlib.axes.Axes, edge_colour: str) -> None:
    """Hatch the whole of an axes in grey behind its artists (a not-converged run's mark).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes to hatch.
    edge_colour : str
        Grey level of the hatching, as a Matplotlib colour string.
    """
    ax.add_patch(
        matplotlib.patches.Rectangle(
            (0, 0),
            1,
            1,
            transform=ax.transAxes,
            fill=False,
            hatch="///",
            ec=edge_colour,
            lw=0,
            zorder=0.5,
        )
    )
