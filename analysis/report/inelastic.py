r"""The inelastic (GHD) theory beside the paper's elastic one, on the simulated chute cases.

For every chute case the figure kind ``inelastic_theory`` reads what the chute theory wrote
(:func:`analysis.comparison.predict.chute_prediction`: the variants ``ghd, HCS T1/T2`` and ``ghd,
measured T1/T2`` with the measured T, their propagated slope SEs, and the measured against predicted
species-temperature ratio in ``theory.json``) and sets three slopes of ln(n1/n2) against the
simulated one, all over the simulation's fit range with its weights
(:func:`analysis.comparison.agreement.line_slope`):

* the paper's theory with the measured temperature (``full``, or ``measured T`` where the
  case's main line uses a fitted effective T — a fitted line reproduces the slope by
  construction and is no test);
* GHD with the local homogeneous-cooling-state ratio :math:`T_1/T_2`;
* GHD with the measured bulk :math:`T_1/T_2` imposed.

Each deviation is in units of the combined error
:math:`\sqrt{\sigma_{sim}^2 + \sigma_{theory}^2}`
(:func:`analysis.comparison.agreement.deviation_in_se`).
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from analysis.comparison.agreement import deviation_in_se, line_slope
from analysis.comparison.predict import GHD_VARIANTS
from analysis.report.figures import (
    _flag_cases,
    _load,
    _save,
    case_ln_ratio_slope,
    theory_slope_se,
)

__all__ = ["figure_inelastic_theory", "paper_variant", "inelastic_rows"]


def paper_variant(meta: dict) -> str:
    """The paper's theory with the measured T among a case's variants (never a fitted T)."""
    variants = meta.get("variants", {})
    return "measured T" if "measured T" in variants else "full"


def inelastic_rows(cases: list[dict], data, max_relative_error: float) -> list[dict]:
    """One row per chute case: simulated slope, paper and GHD slopes with SEs, T1/T2."""
    rows = []
    for case, (prof, _theo, meta) in zip(cases, data, strict=True):
        variants = meta.get("variants", {})
        fit = case_ln_ratio_slope(case, prof, max_relative_error)
        m, m_se = fit["slope"], fit["slope_se"]
        row = {
            "case": case["case"],
            "label": case["label"],
            "engine": case["engine"],
            "regime": case.get("regime") or "",
            "region": f"{fit['z_lo']:.2f} <= z <= {fit['z_hi']:.2f}",
            "sim_slope": m,
            "sim_slope_se": m_se,
        }
        stems = {"paper": paper_variant(meta), **GHD_VARIANTS}
        for stem, label in stems.items():
            g = variants.get(label)
            slope = line_slope(g, fit["z_lo"], fit["z_hi"], fit) if g is not None else math.nan
            se = theory_slope_se(meta, label)[0] if g is not None else math.nan
            row[f"{stem}_variant"] = label
            row[f"{stem}_slope"] = slope
            row[f"{stem}_slope_se"] = se
            row[f"{stem}_dev_in_se"] = deviation_in_se(m, m_se, slope, se)
            row[f"{stem}_over_sim"] = slope / m if m else math.nan
        ratio = meta.get("temperature_ratio") or {}
        row["T1_T2_measured"] = ratio.get("measured", math.nan)
        row["T1_T2_measured_se"] = ratio.get("measured_se", math.nan)
        row["T1_T2_hcs"] = ratio.get("predicted", math.nan)
        row["T1_T2_dev_in_se"] = (
            (row["T1_T2_measured"] - row["T1_T2_hcs"]) / row["T1_T2_measured_se"]
            if row["T1_T2_measured_se"] and np.isfinite(row["T1_T2_measured_se"])
            else math.nan
        )
        row["restitution"] = str(meta.get("restitution", ""))
        row["ghd_validity"] = "; ".join(meta.get("ghd_validity", []))
        row["ghd_failed"] = "; ".join(meta.get("ghd_failed", {}) or [])
        rows.append(row)
    return rows


def figure_inelastic_theory(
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
    r"""Steady segregation and species temperatures of the chute cases: elastic vs GHD theory.

    Left: each case's theory slope over the simulated one (1 = agreement; the band is the
    simulation's relative 2-SE interval), for the paper's theory with the measured T and the
    two GHD variants, on a symmetric-log axis. Right: the measured bulk :math:`T_1/T_2` (block
    SEs) against the HCS prediction at the measured densities.

    Returns
    -------
    pandas.DataFrame
        :func:`inelastic_rows`: one row per case.
    """
    data = _load(profiles, theory)
    cases, _bad = _flag_cases(cases, data)
    table = pd.DataFrame(inelastic_rows(cases, data, comparison["max_relative_error"]))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.6))
    x = np.arange(len(table))
    rel = 2 * table["sim_slope_se"] / table["sim_slope"].abs()
    ax.fill_between(x, 1 - rel, 1 + rel, color="0.85", step="mid", label="simulation ± 2 SE")
    ax.axhline(1.0, color="k", lw=0.8)
    styles = {
        "paper": ("s", "C0", "paper's theory, measured T"),
        "ghd_hcs": ("o", "C3", "GHD, HCS T1/T2"),
        "ghd_measured": ("^", "C1", "GHD, measured T1/T2"),
    }
    for k, (stem, (marker, color, label)) in enumerate(styles.items()):
        y = table[f"{stem}_over_sim"]
        yerr = (table[f"{stem}_slope_se"] / table["sim_slope"].abs()).fillna(0.0)
        ax.errorbar(
            x + 0.12 * (k - 1), y, yerr=yerr, fmt=marker, color=color, ms=4, lw=0.8, label=label
        )
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xticks(x, table["case"], rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("theory slope / simulated slope of ln(n1/n2)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    bx.errorbar(
        x, table["T1_T2_measured"], yerr=table["T1_T2_measured_se"], fmt="o", color="k",
        ms=4, label="simulation (bulk, block SE)",
    )  # fmt: skip
    bx.plot(x, table["T1_T2_hcs"], "x", color="C3", ms=7, label="GHD homogeneous cooling state")
    bx.axhline(1.0, color="0.5", lw=0.8, ls=":")
    bx.set_xticks(x, table["case"], rotation=60, ha="right", fontsize=7)
    bx.set_ylabel("T1 / T2")
    bx.set_title("species temperature ratio (non-equipartition)", fontsize=9)
    bx.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, png, table, csv)
    return table
