"""Report figures beyond the paper: Widom insertion, segregation dynamics, the regime map.

Figure kinds ``widom`` and ``dynamics`` of :data:`analysis.report.figure_kinds.FIGURE_KINDS`, drawn
by the workflow's one rule ``figure`` with the arguments every plotting function takes. They read
the records :mod:`analysis.comparison.widom` (``widom.csv``, ``widom.json``) and
:mod:`analysis.comparison.dynamics` (``dynamics.json``) wrote per case, draw them and write the
figure and its table atomically through :mod:`granseg.io`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from analysis.observables.regime import regime_table  # noqa: E402
from granseg.io import atomic_savefig, atomic_write_text  # noqa: E402

__all__ = [
    "figure_widom",
    "figure_dynamics",
    "figure_regime_map",
    "widom_label",
    "DYNAMICS_COLUMNS",
]

#: Columns of ``dynamics.json`` the dynamics table carries (those a record has), then ``label``.
DYNAMICS_COLUMNS: tuple[str, ...] = (
    "case",
    "tau_measured",
    "tau_measured_se",
    "tau_predicted",
    "tau_mode",
    "tau_predicted_resolved",
    "peclet_max",
    "tau_diffusive",
    "ratio",
    "tau_predicted_ghd",
    "tau_predicted_ghd_resolved",
    "tau_mode_ghd",
    "ratio_ghd",
    "ghd_failed",
    "gap_inf_measured",
    "gap_inf_predicted",
    "first_frame_time",
    "bed_z",
    "bed_nu_max",
    "verdict",
    "failed",
)


def widom_label(case: dict) -> str:
    """Label of a Widom panel: the case's label and, where the case sets its own, the box width."""
    box = case.get("box_width")
    return case["label"] + (f", box {box:g}" if box else "")


def _save(fig, png: str, table: pd.DataFrame, csv: str) -> None:
    atomic_savefig(fig, png, dpi=120)
    plt.close(fig)
    atomic_write_text(csv, table.to_csv(index=False))


def figure_widom(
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
    r"""Measured :math:`\mu_i^E(z)` against BMCSL per case, and the Eq. 61 table.

    ``profiles`` are the cases' ``widom.csv`` (per slab: ``z``, ``muE{i}``, ``muE{i}_se``,
    ``successes{i}``, ``muE{i}_bmcsl``, ``muE{i}_bmcsl_smeared``), ``theory`` their
    ``widom.json`` (``case``, the Eq. 61 test under ``eq61``, the dilute agreement under
    ``dilute``). One panel per case; the table has one row per case: the scalars of the Eq. 61
    test, its height and volume-fraction ranges, and the dilute χ² of each reference.
    """
    labels = [widom_label(c) for c in cases]
    fig, axes = plt.subplots(1, len(profiles), figsize=(4.2 * len(profiles), 3.8), squeeze=False)
    rows = []
    for ax, c, j, lab in zip(axes[0], profiles, theory, labels, strict=True):
        t = pd.read_csv(c)
        meta = json.loads(Path(j).read_text())
        for i, col in ((1, "C0"), (2, "C3")):
            ok = t[f"successes{i}"] >= 20
            ax.errorbar(
                t["z"][ok],
                t[f"muE{i}"][ok],
                yerr=t[f"muE{i}_se"][ok],
                fmt="o",
                ms=3,
                color=col,
                label=f"Widom, species {i}",
            )
            ax.plot(t["z"], t[f"muE{i}_bmcsl"], "-", color=col, lw=1, label=f"BMCSL local ν, {i}")
            ax.plot(
                t["z"],
                t[f"muE{i}_bmcsl_smeared"],
                "--",
                color=col,
                lw=1,
                label=f"BMCSL exclusion-averaged, {i}",
            )
        ax.set_yscale("log")
        ax.set_xlabel("z̄")
        ax.set_ylabel("μ_i^E / (m1 g R1)")
        ax.set_title(lab, fontsize=9)
        e = meta["eq61"]
        rows.append(
            {
                "case": meta["case"],
                "label": lab,
                **{k: v for k, v in e.items() if not isinstance(v, list)},
                "z_range": e.get("z_range"),
                "nu_range": e.get("nu_range"),
                **{f"dilute_{s}_{k}": v for s, d in meta["dilute"].items() for k, v in d.items()},
            }
        )
    axes[0][-1].legend(fontsize=6, loc="upper right")
    fig.tight_layout()
    table = pd.DataFrame(rows)
    _save(fig, png, table, csv)
    return table


def figure_dynamics(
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
    """Measured and predicted gap series of chute cases and the tau_seg table.

    ``profiles`` are the cases' ``dynamics.json``
    (:func:`analysis.comparison.dynamics.dynamics_case`: ``t_measured``, ``gap_measured``,
    ``t_predicted``, ``gap_predicted`` and the fitted times); ``theory`` is unused (the prediction
    is in the same record). The table has one row per case: the columns :data:`DYNAMICS_COLUMNS` the
    record has, and the case's label.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    rows = []
    for k, (j, case) in enumerate(zip(profiles, cases, strict=True)):
        lab = case["label"]
        d = json.loads(Path(j).read_text())
        c = f"C{k}"
        ax.plot(d["t_measured"], d["gap_measured"], ".", ms=2, color=c, label=f"{lab} simulation")
        ax.plot(
            d["t_predicted"],
            d["gap_predicted"],
            "-",
            color=c,
            lw=1.2,
            label=f"{lab} theory (Enskog D12)",
        )
        rows.append({k2: d[k2] for k2 in DYNAMICS_COLUMNS if k2 in d} | {"label": lab})
    ax.set_xscale("symlog", linthresh=10.0)
    ax.set_xlabel("t̄ (from the mixed start)")
    ax.set_ylabel("z̄1 − z̄2")
    ax.set_title(title or "Segregation dynamics: gap from the mixed start", fontsize=9)
    ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    table = pd.DataFrame(rows)
    _save(fig, png, table, csv)
    return table


#: Marker and colour of each regime of the regime map.
_MARKERS = {
    "rest": ("s", "tab:blue"),
    "steady": ("o", "tab:green"),
    "runaway": ("^", "tab:red"),
    "undecided": ("x", "tab:gray"),
}


def figure_regime_map(
    profiles: Sequence[str],
    theory: Sequence[str],
    png: str,
    csv: str,
    *,
    name: str,
    paper_figure: int | None,
    title: str | None,
    cases: Sequence[Mapping[str, Any]],
    comparison: Mapping[str, Any],
):
    """Draw the regime map: β against base (rows of each boundary), marker = regime.

    ``profiles`` are the measurement records of the map's points
    (:func:`analysis.observables.regime.measure_regime_point`); ``theory`` is unused (the map
    compares no theory). The table behind it (:func:`analysis.observables.regime.regime_table`) is
    written to ``csv``. Steady points are annotated with ν of the lowest layer and the sign of the
    base's energy flux (+ source, − sink); a star marks the points that show the paper's signatures
    (:func:`analysis.observables.regime.paper_signatures`).
    """
    recs = [json.loads(Path(p).read_text()) for p in profiles]
    df = regime_table(recs)
    mixtures = df[["radius_ratio", "density_ratio"]].drop_duplicates().to_records(index=False)
    fig, axes = plt.subplots(1, len(mixtures), figsize=(6.0 * len(mixtures), 4.2), squeeze=False)
    for ax, (rr, dr) in zip(axes[0], mixtures, strict=True):
        sub = df[(df["radius_ratio"] == rr) & (df["density_ratio"] == dr)]
        rows = sub[["boundary", "base_layout", "base_spacing", "base_jitter"]].drop_duplicates()
        labels = []
        for y, (_, r) in enumerate(rows.iterrows()):
            labels.append(
                f"{r['boundary']}, {r['base_layout']} {r['base_spacing']:g}"
                + (f" j{r['base_jitter']:g}" if r["base_jitter"] else "")
            )
            pts = sub[
                (sub["boundary"] == r["boundary"])
                & (sub["base_layout"] == r["base_layout"])
                & (sub["base_spacing"] == r["base_spacing"])
                & (sub["base_jitter"] == r["base_jitter"])
            ]
            for _, q in pts.iterrows():
                mk, col = _MARKERS[q["regime"]]
                ax.scatter(q["beta_deg"], y, marker=mk, color=col, s=70)
                if q["paper_signatures"]:
                    ax.scatter(q["beta_deg"], y, marker="*", color="k", s=30, zorder=3)
                if q["regime"] == "steady":
                    role = {"source": "+", "sink": "−"}.get(q["base_role"], "0")
                    ax.annotate(
                        f"ν{q['nu_lowest']:.2f}{role}",
                        (q["beta_deg"], y),
                        textcoords="offset points",
                        xytext=(0, 7),
                        ha="center",
                        fontsize=7,
                    )
        ax.set_yticks(range(len(labels)), labels, fontsize=8)
        ax.set_ylim(-0.6, len(labels) - 0.4)
        ax.set_xlabel("β [deg]")
        ax.set_title(f"R̄ = {rr:g}, ρ̄ = {dr:g}", fontsize=10)
    for reg, (mk, col) in _MARKERS.items():
        axes[0][0].scatter([], [], marker=mk, color=col, label=reg)
    axes[0][0].scatter([], [], marker="*", color="k", label="paper's signatures")
    axes[0][0].legend(fontsize=7, loc="lower right")
    fig.suptitle(title or "Regime map of the frictionless chute (EDMD, e = 0.9)", fontsize=11)
    fig.tight_layout()
    atomic_savefig(fig, png, dpi=130, bbox_inches="tight")
    plt.close(fig)
    atomic_write_text(csv, df.to_csv(index=False))
    return df
