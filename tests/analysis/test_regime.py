"""Regime classifier and base energy flux of analysis.observables.regime on series with known
answers."""

import numpy as np
import pytest

from analysis.observables.regime import RegimeRule, base_energy_flux, classify_regime, regime_table

T = np.arange(0.0, 600.0, 2.0)
RNG = np.random.default_rng(3)


def test_steady_series_is_steady():
    ux = 1.5 + 0.05 * RNG.standard_normal(T.size)  # flat with noise
    z = 3.0 + 0.02 * RNG.standard_normal(T.size)
    c = classify_regime(T, ux, z)
    assert c["regime"] == "steady"
    assert abs(c["drift_ux"]) < 0.1 and abs(c["drift_zcm"]) < 0.1


def test_runaway_series_is_runaway():
    # u_x growing at 0.2 g per unit time, bed rising (the 25-degree free-surface flows)
    c = classify_regime(T, 0.2 * T, 5.0 + 0.5 * T)
    assert c["regime"] == "runaway"
    assert c["dux_dt"] == pytest.approx(0.2, rel=1e-9)
    # a slow runaway: u_x grows by 15 % over the window
    ux = 4.0 * (1.0 + 0.15 * (T - 300.0) / 300.0)
    assert classify_regime(T, ux, 5.0 + 0.0 * T)["regime"] == "runaway"


def test_rest_from_the_engine_stop_from_a_halted_bed_and_from_deceleration():
    assert (
        classify_regime(T, T, T, stopped={"reason": "collapse", "time": 62.0})["regime"] == "rest"
    )
    ux = np.where(T < 300, 1.0, 0.01)
    assert classify_regime(T, ux, 3.0 + 0 * T)["regime"] == "rest"
    # decelerating linearly to zero at t = 700: reaches rest within one more window
    ux = 1.0 - T / 700.0
    c = classify_regime(T, ux, 3.0 + 0 * T)
    assert c["regime"] == "rest" and "decelerating" in c["reason"]


def test_thresholds_decide_and_are_recorded():
    ux = 2.0 * (1.0 + 0.06 * (T - 300.0) / 300.0)  # grows by 6 % over the window
    assert classify_regime(T, ux, 3.0 + 0 * T)["regime"] == "steady"
    tight = RegimeRule(drift_tol=0.03)
    c = classify_regime(T, ux, 3.0 + 0 * T, rule=tight)
    assert c["regime"] == "runaway" and c["rule"]["drift_tol"] == 0.03


def test_base_flux_splits_into_slip_work_and_dissipation():
    # per unit time: energy change -2, x-momentum change -1 at pre-collision u_x 3 (10 per unit t)
    t = np.arange(0.0, 201.0)
    r = base_energy_flux(t, -2.0 * t, -1.0 * t, 30.0 * t, 10.0 * t, area=4.0)
    assert r["u_slip"] == pytest.approx(3.0)
    assert r["slip_work"] == pytest.approx(3.0 / 4.0)
    assert r["dissipation"] == pytest.approx(-2.0 / 4.0)
    assert r["q"] == pytest.approx(0.25)  # a source: slip work exceeds dissipation
    assert r["q_se"] == pytest.approx(0.0, abs=1e-12)  # steady exchange: every block alike
    # a non-slipping base only dissipates: a sink
    r0 = base_energy_flux(t, -2.0 * t, 0.0 * t, 0.0 * t, 10.0 * t, area=1.0)
    assert r0["q"] == pytest.approx(-2.0)


def test_table_has_one_row_per_run_with_the_measures_of_steady_ones():
    rest = {
        "point": {
            "name": "a",
            "beta_deg": 10.0,
            "base_layout": "hex",
            "base_spacing": 1.7,
            "lid_height": None,
            "radius_ratio": 1.0,
            "density_ratio": 0.5,
        },
        "seed": 1,
        "classification": classify_regime(T, T, T, stopped={"reason": "jammed", "time": 40.0}),
    }
    steady = {
        "point": {**rest["point"], "name": "b", "beta_deg": 12.0},
        "seed": 2,
        "classification": classify_regime(T, 1.0 + 0 * T, 3.0 + 0 * T),
        "nu_lowest": 0.6,
        "slip_ratio": 0.3,
        "T_mean": 0.2,
        "dTdz": {"dTdz": 0.01, "dTdz_se": 0.002, "sign": "+"},
        "base_flux": {"q": -0.5, "q_se": 0.1},
        "gap": {"mean": -3.0, "se": 0.05},
        "slope": {"mean": -1.5, "se": 0.03},
    }
    df = regime_table([steady, rest])
    assert list(df["beta_deg"]) == [10.0, 12.0]
    assert list(df["regime"]) == ["rest", "steady"]
    row = df.iloc[1]
    assert row["base_role"] == "sink" and row["boundary"] == "free"
    assert row["paper_signatures"]  # steady, nu 0.6 >= 0.5, gap -3.0 +- 0.05 < 0
    assert not df.iloc[0]["paper_signatures"]
    assert np.isnan(df.iloc[0]["nu_lowest"])
