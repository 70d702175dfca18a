"""A theory with T fitted to the simulated slope is reported as fitted, with T_eff/T_measured."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from analysis.report.figures import effective_over_measured, figure_number_ratio


def test_effective_over_measured_constant_and_linear():
    meas = {"temperature_fit": {"coefficients": [0.1, 0.05, 0.0]}}  # T = 0.1 + 0.05 z
    # mean of the measured T over [2, 4] is 0.25
    r, se = effective_over_measured(
        {**meas, "effective_temperature": {"value": 5.0, "standard_error": 0.5}}, 2.0, 4.0
    )
    assert (r, se) == pytest.approx((20.0, 2.0))
    r, se = effective_over_measured(
        {**meas, "effective_temperature": {"a": 1.0, "a_se": 0.0, "b": 0.1, "b_se": 0.1}}, 2.0, 4.0
    )
    assert r == pytest.approx(1.3 / 0.25) and se == pytest.approx(0.3 / 0.25)
    assert np.isnan(effective_over_measured(meas, 2.0, 4.0)[0])


def test_number_ratio_table_says_fitted_and_gives_the_temperature_ratio(tmp_path):
    # a DEM-like case: ln(n1/n2) = 1 - 0.4 z measured; theory with the fitted T_eff reproduces
    # it, the theory with the measured T (= 0.05) is 10x steeper
    z = np.arange(2.25, 8.0, 0.5)
    n2 = np.full(z.size, 0.1)
    n1 = n2 * np.exp(1 - 0.4 * z)
    prof = pd.DataFrame(
        {
            "z": z,
            "z_lo": z - 0.25,
            "z_hi": z + 0.25,
            "n1": n1,
            "n1_se": 0.01 * n1,
            "n2": n2,
            "n2_se": 0.01 * n2,
            "nu": 0.3,
            "nu_se": 0.01,
            "ln_ratio": np.log(n1 / n2),
            "ln_ratio_se": 0.014,
        }
    )
    prof.to_csv(tmp_path / "profiles.csv", index=False)
    (tmp_path / "profiles.json").write_text(json.dumps({"converged": False}))
    zt = np.linspace(2.0, 8.0, 121)
    fitted = pd.DataFrame({"z": zt, "ln_ratio": 1 - 0.4 * zt})
    measured = pd.DataFrame({"z": zt, "ln_ratio": 1 - 4.0 * zt})
    fitted.to_csv(tmp_path / "theory.csv", index=False)
    pd.concat([fitted.assign(variant="effective T"), measured.assign(variant="measured T")]).to_csv(
        tmp_path / "theory_variants.csv", index=False
    )
    (tmp_path / "theory.json").write_text(
        json.dumps(
            {
                "temperature_mode": "effective_constant",
                "temperature_fit": {"coefficients": [0.05, 0.0, 0.0]},
                "effective_temperature": {
                    "value": 0.5 * np.cos(np.radians(24)) / 0.4,
                    "standard_error": 0.01,
                },
                "n0": [1.0, 1.0],
                "n0_se": [0.0, 0.0],
            }
        )
    )
    case = {
        "case": "dem_rho0.5",
        "engine": "dem",
        "label": "dem",
        "radius_ratio": 1.0,
        "masses": [1.0, 0.5],
        "temperature": None,
        "agreement_height": 2.0,
    }
    table = figure_number_ratio(
        [str(tmp_path / "profiles.csv")],
        [str(tmp_path / "theory.csv")],
        str(tmp_path / "f.png"),
        str(tmp_path / "f.csv"),
        name="fig10",
        paper_figure=10,
        title="Fig. 10",
        cases=[case],
        comparison={
            "max_relative_error": 0.3,
            "agreement_height": 2.0,
            "dilute_volume_fraction": 0.2,
            "z0_window": 1.0,
        },
    )
    row = table[table["quantity"] == "slope of ln(n1/n2)"].iloc[0]
    assert row["theory_temperature_fitted"] and np.isnan(row["dev_from_theory_in_se"])
    assert row["T_eff / T_measured"] == pytest.approx(0.5 * np.cos(np.radians(24)) / 0.4 / 0.05)
    assert row["measured-T slope / simulated slope"] == pytest.approx(10.0, rel=1e-6)
    assert row["converged"] == False  # noqa: E712  (the profiles sidecar says so)
