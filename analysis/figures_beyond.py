"""Report figures beyond the paper: Widom insertion and the segregation dynamics.

Figure kinds ``widom`` and ``dynamics`` of :data:`analysis.figure_kinds.FIGURE_KINDS`, drawn by
the workflow's one rule ``figure`` with the arguments every plotting function takes. They read
the records :mod:`analysis.widom` (``widom.csv``, ``widom.json``) and :mod:`analysis.dynamics`
(``dynamics.json``) wrote per case, draw them and write the figure and its table atomically
through :mod:`granseg.io`.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from granseg.io import atomic_savefig, atomic_write_text  # noqa: E402

__all__ = ["figure_widom", "figure_dynamics", "widom_label", "DYNAMICS_COLUMNS"]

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

    ``profiles`` are the cases' ``dynamics.json`` (:func:`analysis.dynamics.dynamics_case`:
    ``t_measured``, ``gap_measured``, ``t_predicted``, ``gap_predicted`` and the fitted times);
    ``theory`` is unused (the prediction is in the same record). The table has one row per case:
    the columns :data:`DYNAMICS_COLUMNS` the record has, and the case's label.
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
