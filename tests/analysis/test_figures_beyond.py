"""The plotting functions of the figure kinds beyond the paper (analysis.report.figures_beyond) and
the theory-only chute figure: each takes the arguments of every figure kind and its CSV table holds
the numbers of the records it was given."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from analysis.report.figure_kinds import plotting_function
from analysis.report.figures_beyond import DYNAMICS_COLUMNS, widom_label

#: What the rule passes besides the cases (analysis.report.figure_kinds.FIGURE_ARGUMENTS).
ARGS = {"name": "f", "paper_figure": None, "title": None, "comparison": {}}


def _widom_records(tmp_path, case: str, lhs: float) -> tuple[str, str]:
    z = np.arange(0.5, 10.0, 0.5)
    table = pd.DataFrame({"z": z})
    for i in (1, 2):
        table[f"muE{i}"] = 1.0 + 0.1 * i + np.exp(-z)
        table[f"muE{i}_se"] = 0.01
        table[f"successes{i}"] = 100
        table[f"muE{i}_bmcsl"] = 1.0 + np.exp(-z)
        table[f"muE{i}_bmcsl_smeared"] = 1.0 + 0.9 * np.exp(-z)
    csv = tmp_path / f"{case}_widom.csv"
    table.to_csv(csv, index=False)
    meta = {
        "case": case,
        "eq61": {"lhs_measured": lhs, "rhs": 0.657, "z_range": [2.0, 5.0], "slabs": [1, 2]},
        "dilute": {"bmcsl": {"chi2_per_slab": 1.5, "n": 7}},
    }
    js = tmp_path / f"{case}_widom.json"
    js.write_text(json.dumps(meta))
    return str(csv), str(js)


def test_widom_table_holds_the_numbers_of_its_records(tmp_path):
    a, b = _widom_records(tmp_path, "a", 0.9), _widom_records(tmp_path, "b", 0.2)
    cases = [{"label": "R=0.7", "box_width": None}, {"label": "R=0.7", "box_width": 14.0}]
    png, csv = tmp_path / "w.png", tmp_path / "w.csv"
    table = plotting_function("widom")([a[0], b[0]], [a[1], b[1]], png, csv, cases=cases, **ARGS)
    back = pd.read_csv(csv)
    assert back["case"].tolist() == ["a", "b"]
    assert back["lhs_measured"].tolist() == [0.9, 0.2]
    assert back["rhs"].tolist() == [0.657, 0.657]
    assert back["label"].tolist() == ["R=0.7", "R=0.7, box 14"]
    assert back["dilute_bmcsl_chi2_per_slab"].tolist() == [1.5, 1.5]
    assert "slabs" not in back.columns  # list values other than the ranges stay out
    assert table["lhs_measured"].tolist() == [0.9, 0.2]
    assert png.stat().st_size > 10_000
    assert widom_label({"label": "x", "box_width": 25}) == "x, box 25"


def test_dynamics_table_holds_the_numbers_of_its_records(tmp_path):
    paths = []
    for k, tau in enumerate((12.5, 40.0)):
        d = {
            "case": f"c{k}",
            "t_measured": [0.0, 10.0, 20.0],
            "gap_measured": [0.0, -0.5, -0.7],
            "t_predicted": [0.0, 10.0, 20.0],
            "gap_predicted": [0.0, -0.4, -0.6],
            "tau_measured": tau,
            "tau_predicted": 2 * tau,
            "ratio": 2.0,
            "not_a_column": 1,
        }
        paths.append(tmp_path / f"d{k}.json")
        paths[-1].write_text(json.dumps(d))
    cases = [{"label": "first"}, {"label": "second"}]
    png, csv = tmp_path / "d.png", tmp_path / "d.csv"
    plotting_function("dynamics")(paths, [], png, csv, cases=cases, **{**ARGS, "title": "T"})
    back = pd.read_csv(csv)
    assert back.columns.tolist() == ["case", "tau_measured", "tau_predicted", "ratio", "label"]
    assert back["tau_measured"].tolist() == [12.5, 40.0]
    assert back["tau_predicted"].tolist() == [25.0, 80.0]
    assert back["label"].tolist() == ["first", "second"]
    assert set(back.columns) - {"label"} <= set(DYNAMICS_COLUMNS)
    assert png.stat().st_size > 10_000
    with pytest.raises(ValueError):  # one case summary per record
        plotting_function("dynamics")(paths, [], png, csv, cases=cases[:1], **ARGS)


def test_chute_theory_table_holds_the_changes_of_its_profiles(tmp_path):
    z = np.linspace(1.0, 20.0, 96)
    rows = [
        pd.DataFrame({"variant": v, "z": z, "n1": 0.1, "n2": 0.1, "ln_ratio": slope * (z - 4.0)})
        for v, slope in (("full", -0.2), ("no temperature diffusion", -0.1))
    ]
    theory = tmp_path / "fig.csv"
    pd.concat(rows).to_csv(theory, index=False)
    entry = {
        "name": "fig",
        "radius_ratio": 0.7,
        "density_ratio": 1.0,
        "beta_deg": 25.0,
        "z0": 4.0,
        "temperature_source": "a stand-in",
    }
    png, csv = tmp_path / "c.png", tmp_path / "c.csv"
    plotting_function("chute_theory")(
        [], [str(theory)], png, csv, cases=[entry], **{**ARGS, "paper_figure": 18}
    )
    back = pd.read_csv(csv)
    change = back[(back["quantity"] == "change of ln(n1/n2)") & (back["z_to"] == 9.0)]
    assert dict(zip(change["variant"], change["value"], strict=True)) == pytest.approx(
        {"full": -1.0, "no temperature diffusion": -0.5}
    )
    lowest = back[back["quantity"] == "lowest height with a fluid solution"]["value"]
    assert lowest.tolist() == [1.0, 1.0]
