"""The inelastic-theory figure (analysis.report.inelastic) and its claims rows
(analysis.report.claims)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from analysis.comparison.predict import chute_prediction
from analysis.report.claims import claims_table
from analysis.report.inelastic import figure_inelastic_theory, paper_variant
from theory import ghd
from theory.equilibrium import chute_profile
from theory.fits import LinearTemperature


def _chute_case(tmp_path, ratio: float, e: float = 0.9, t_rel_se: float = 0.005, name="c1"):
    """A chute profile the paper's theory produces for T = 0.8 + 0.05 z (R = 0.7, beta 24),
    with species temperatures T1 = ratio T2 at the mixture T, through chute_prediction."""
    z = np.arange(0.25, 14.0, 0.5)
    radii, masses = [1.0, 0.7], [1.0, 0.343]
    n = chute_profile(
        z, 6.0, [0.02, 0.04], radii, masses, LinearTemperature(0.8, 0.05), beta_deg=24
    )
    T = 0.8 + 0.05 * z
    T2 = (n[0] + n[1]) * T / (n[0] * ratio + n[1])
    prof = pd.DataFrame(
        {
            "z": z,
            "z_lo": z - 0.25,
            "z_hi": z + 0.25,
            "n1": n[0],
            "n2": n[1],
            "n1_se": 0.02 * n[0],
            "n2_se": 0.02 * n[1],
            "nu": 4 * math.pi / 3 * (n[0] + 0.343 * n[1]),
            "ln_ratio": np.log(n[0] / n[1]),
            "ln_ratio_se": np.full(z.size, 0.02 * math.sqrt(2)),
            "T": T,
            "T_se": 0.01 * T,
            "T1": ratio * T2,
            "T1_se": t_rel_se * ratio * T2,
            "T2": T2,
            "T2_se": t_rel_se * T2,
        }
    )
    d = tmp_path / name
    d.mkdir()
    prof.to_csv(d / "profiles.csv", index=False)
    chute_prediction(
        d / "profiles.csv", d / "theory.csv", d / "theory_variants.csv", d / "theory.json",
        radii=radii, masses=masses, density_ratio=1.0, beta_deg=24.0,
        temperature_mode="measured", z0=6.0, z_max=14.0, max_relative_error=0.3,
        fit_z_min=2.0, restitution=e,
    )  # fmt: skip
    case = {
        "case": "c1",
        "label": "c1",
        "engine": "edmd",
        "kind": "chute",
        "agreement_height": 2.0,
        "radius_ratio": 0.7,
        "density_ratio": 1.0,
        "regime": "test regime",
    }
    return d, case


def _figure(tmp_path, d, case):
    return figure_inelastic_theory(
        [str(d / "profiles.csv")], [str(d / "theory.csv")],
        str(tmp_path / "ghd.png"), str(tmp_path / "ghd.csv"),
        name="ghd", paper_figure=16, title="t", cases=[case],
        comparison={"max_relative_error": 0.3},
    )  # fmt: skip


def test_table_reads_the_variants_and_the_temperature_ratio(tmp_path):
    d, case = _chute_case(tmp_path, ratio=1.3)
    table = _figure(tmp_path, d, case)
    r = table.iloc[0]
    meta = json.loads((d / "theory.json").read_text())
    # the data are the paper's theory itself: its measured-T line reproduces the slope
    assert r["paper_variant"] == "full"
    assert r["paper_dev_in_se"] == pytest.approx(0.0, abs=0.5)
    assert r["T1_T2_measured"] == pytest.approx(1.3, rel=1e-9)  # every bin's ratio is 1.3
    assert r["T1_T2_hcs"] == pytest.approx(meta["temperature_ratio"]["predicted"], rel=1e-12)
    # GHD at e = 0.9 is another theory: a finite slope with its propagated SE
    assert np.isfinite(r["ghd_hcs_slope"]) and r["ghd_hcs_slope_se"] > 0
    assert r["ghd_hcs_slope"] != pytest.approx(r["paper_slope"], rel=1e-3)
    assert (tmp_path / "ghd.png").stat().st_size > 0


def test_elastic_ghd_is_the_none_closure_not_the_paper(tmp_path):
    """At e = 1 both GHD variants coincide (T1 = T2) and T1/T2 is predicted 1."""
    d, case = _chute_case(tmp_path, ratio=1.0, e=1.0)
    r = _figure(tmp_path, d, case).iloc[0]
    assert r["T1_T2_hcs"] == 1.0
    assert r["ghd_hcs_slope"] == pytest.approx(r["ghd_measured_slope"], rel=1e-6)


def test_paper_variant_never_a_fitted_temperature():
    assert paper_variant({"variants": {"effective T": 0, "measured T": 0}}) == "measured T"
    assert paper_variant({"variants": {"full": 0}}) == "full"


def test_claims_rows_and_verdicts(tmp_path):
    d, case = _chute_case(tmp_path, ratio=1.3)
    _figure(tmp_path, d, case)
    dyn = tmp_path / "dynamics.json"
    dyn.write_text(
        json.dumps(
            {
                "tau_measured": 100.0,
                "tau_measured_se": 5.0,
                "tau_predicted": 10.0,
                "tau_predicted_ghd": 99.0,
            }
        )  # fmt: skip
    )
    table = claims_table(
        [case],
        {},
        {},
        [
            {
                "name": "ghd",
                "kind": "inelastic_theory",
                "paper_figure": 16,
                "csv": tmp_path / "ghd.csv",
            }
        ],
        [],
        {"c1": dyn},
    )
    rows = table[table["paper"].str.startswith("beyond the paper")]
    slope = rows[rows["claim"].str.contains("steady ln")].iloc[0]
    r = pd.read_csv(tmp_path / "ghd.csv").iloc[0]
    want = "reproduced" if abs(r["ghd_hcs_dev_in_se"]) <= 3 else "differs"
    assert slope["verdict"].startswith(want)
    ratio = rows[rows["claim"].str.contains("species temperature ratio")].iloc[0]
    # measured 1.3 with 0.7 % errors against an HCS ratio near 1.07: many SE apart
    assert ratio["verdict"].startswith("differs")
    tau = rows[rows["claim"].str.contains("segregation time")].iloc[0]
    assert tau["verdict"] == "reproduced" and tau["value"] == pytest.approx(0.99)
    assert (ghd.VARIANT_PREFIX + ", HCS T1/T2") in slope["finding"] or "GHD" in slope["finding"]


def test_measured_ratio_error_joins_the_propagated_errors(tmp_path):
    """The imposed measured T1/T2 is an input of its variant: ten times its SE raises that
    variant's slope SE and leaves the HCS variant's (which does not read it) unchanged."""
    slopes = {}
    for name, rel in (("a", 0.001), ("b", 0.01)):
        d, _case = _chute_case(tmp_path, ratio=1.3, t_rel_se=rel, name=name)
        meta = json.loads((d / "theory.json").read_text())
        slopes[name] = meta["variant_slopes_se"]
        inputs = meta["error_propagation"]["inputs"]
        assert any("T1/T2" in x for x in inputs["ghd, measured T1/T2"])
        assert not any("T1/T2" in x for x in inputs["ghd, HCS T1/T2"])
    hcs, meas = "ghd, HCS T1/T2", "ghd, measured T1/T2"
    assert slopes["b"][hcs] == pytest.approx(slopes["a"][hcs], rel=1e-9)
    assert slopes["b"][meas] > slopes["a"][meas] * 1.01
