"""Segregation dynamics against simulation (analysis.comparison.dynamics): units, the measured bed,
and a
plug-in check (a measured series made by the theory itself gives tau ratio 1)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from analysis.comparison.dynamics import (
    chute_bed,
    compare_dynamics,
    flow_start_of,
    gap_series,
    predict_gap,
)
from granseg.engine import frame_times
from granseg.frames import Frame
from theory import transport
from theory.transient import equilibrium_for_inventory, uniform_grid


def test_frame_times_follow_the_engine_units():
    steps = np.array([0, 10, 20])
    assert frame_times({"frame_times": [0.0, 1.0, 2.0]}, steps).tolist() == [0.0, 1.0, 2.0]
    assert frame_times({"frames": {"times": [5.0, 6.0, 7.0]}}, steps).tolist() == [5, 6, 7]
    dem = frame_times({"engine": "dem", "dt": 0.1}, steps)
    assert dem == pytest.approx(np.array([0.0, 1.0, 2.0]) * math.sqrt(2.0))  # sqrt(d/g) -> R1
    with pytest.raises(ValueError, match="frame times"):
        frame_times({"frame_times": [0.0]}, steps)


def test_flow_starts_at_the_end_of_the_kick():
    # DEM: frames from the release at t = 0, the kick ends at 15 sqrt(d/g) = 15 sqrt(2) sqrt(R1/g)
    dem = {"engine": "dem", "time_unit": "sqrt(d/g)", "details": {"kick_end_time": 15.0}}
    assert flow_start_of(dem) == pytest.approx(15.0 * math.sqrt(2.0))
    # EDMD: in sqrt(R1/g) already (its frames start there); no kick recorded: 0
    assert flow_start_of({"engine": "edmd", "details": {"kick_time": 20.0}}) == 20.0
    assert flow_start_of({"engine": "edmd", "details": {}}) == 0.0


def test_gap_series_of_frames():
    pos = np.array([[0, 0, 1.0], [0, 0, 3.0], [0, 0, 4.0]])
    fr = Frame(
        step=7,
        box=np.zeros((3, 2)),
        ids=np.arange(3),
        types=np.array([1, 2, 2]),
        radius=np.ones(3),
        pos=pos,
    )
    t, g = gap_series([fr])
    assert t.tolist() == [7.0] and g[0] == pytest.approx(1.0 - 3.5)


@pytest.fixture(scope="module")
def synthetic_bed():
    """A profile table of an isothermal equal-size bed at its theoretical equilibrium."""
    grid = uniform_grid(0.0, 6.0, 12)
    eq = equilibrium_for_inventory(grid, [0.15, 0.15], [1.0, 1.0], [1.0, 0.5], 0.8)
    nu = 4 * np.pi / 3 * eq.sum(axis=0)
    return pd.DataFrame(
        {
            "z": grid.centres,
            "n1": eq[0],
            "n2": eq[1],
            "nu": nu,
            "T": np.full(12, 0.8),
            "T_se": np.full(12, 0.01),
        }
    )


def test_bed_keeps_the_inventory_and_fits_the_temperature(synthetic_bed):
    bed = chute_bed(synthetic_bed, [1.0, 1.0], smoothing=0.0)
    assert bed["inventory"] == pytest.approx([0.15, 0.15], rel=1e-9)
    assert bed["T_coefficients"][0] == pytest.approx(0.8, rel=1e-9)
    assert bed["x1"] == pytest.approx(0.5)


def test_a_theory_made_series_gives_tau_ratio_one(synthetic_bed):
    bed = chute_bed(synthetic_bed, [1.0, 1.0], smoothing=0.0)
    t = np.linspace(0.0, 60.0, 61)
    made = predict_gap(bed, [1.0, 1.0], [1.0, 0.5], 0.0, t)
    out = compare_dynamics(
        t,
        made["gap"],
        synthetic_bed,
        [1.0, 1.0],
        [1.0, 0.5],
        0.0,
        smoothing=0.0,
        prediction_times=61,
        prediction_span=0.0,
    )
    assert out["ratio"] == pytest.approx(1.0, rel=1e-3)
    # the long-time prediction on the equilibrium bed is that bed's own gap
    z = synthetic_bed["z"].to_numpy()
    n1, n2 = synthetic_bed["n1"].to_numpy(), synthetic_bed["n2"].to_numpy()
    gap_eq = (z @ n1) / n1.sum() - (z @ n2) / n2.sum()
    assert out["gap_final_predicted"] == pytest.approx(gap_eq, abs=2e-3)
    assert out["tau_mode"] > 0 and out["tau_diffusive"] > 0


def test_fit_and_mode_agree_on_a_dilute_single_mode_bed():
    """Dilute equal-size bed, weak pressure diffusion: the gap relaxes on the slowest mode,
    tau = H^2/(pi^2 D12) (docs/theory.md §4, ideal gas), also when the measured series is
    hundreds of mode times long (the predicted approach must still be resolved)."""
    z = np.arange(20) * 0.5 + 0.25
    nu = np.full(z.size, 0.01)
    n = nu / (2 * 4 * np.pi / 3)
    table = pd.DataFrame(
        {"z": z, "n1": n, "n2": n, "nu": nu, "T": np.ones(z.size), "T_se": np.full(z.size, 0.01)}
    )
    d12 = float(transport.binary_diffusivity([n[0], n[0]], [1.0, 1.0], [1.0, 0.9], 1.0))
    tau_d = 10.0**2 / (np.pi**2 * d12)
    t = np.linspace(0.0, 300.0 * tau_d, 301)
    gap = -0.4 * (1.0 - np.exp(-t / (3.0 * tau_d)))
    out = compare_dynamics(t, gap, table, [1.0, 1.0], [1.0, 0.9], 0.0, smoothing=0.0)
    assert out["tau_predicted_resolved"]
    # a single cosine mode carries > 98 % of the gap: fit and mode agree within 5 %
    assert out["tau_predicted"] == pytest.approx(out["tau_mode"], rel=0.05)
    # lowest drift-diffusion mode: D (pi/H)^2 + v^2/(4D), v/D = (m1 - m2) g/T = 0.1 per R1
    assert out["tau_mode"] == pytest.approx(
        tau_d / (1.0 + (0.1 * 10.0) ** 2 / (4 * np.pi**2)), rel=0.01
    )
    assert out["ratio"] == pytest.approx(1.0 / 3.0, rel=0.06)


def test_ghd_prediction_scales_with_the_ghd_diffusivity():
    """Dilute equal-size bed: with restitution e the predicted tau_seg is Enskog's times
    [D12]_2 / D12^GHD(e) (a single diffusive mode), and GHD's inelastic D12 is larger."""
    from theory import ghd

    z = np.arange(20) * 0.5 + 0.25
    nu = np.full(z.size, 0.01)
    n = nu / (2 * 4 * np.pi / 3)
    table = pd.DataFrame(
        {"z": z, "n1": n, "n2": n, "nu": nu, "T": np.ones(z.size), "T_se": np.full(z.size, 0.01)}
    )
    state = [n[0], n[0]]
    d12 = float(transport.binary_diffusivity(state, [1.0, 1.0], [1.0, 0.9], 1.0))
    dg = float(ghd.binary_diffusivity(state, [1.0, 1.0], [1.0, 0.9], 0.8))
    tau_d = 10.0**2 / (np.pi**2 * d12)
    t = np.linspace(0.0, 300.0 * tau_d, 301)
    gap = -0.4 * (1.0 - np.exp(-t / (3.0 * tau_d)))
    out = compare_dynamics(
        t, gap, table, [1.0, 1.0], [1.0, 0.9], 0.0, smoothing=0.0, restitution=0.8
    )
    assert dg > d12
    assert out["tau_mode_ghd"] == pytest.approx(out["tau_mode"] * d12 / dg, rel=0.01)
    assert out["ratio_ghd"] == pytest.approx(out["tau_predicted_ghd"] / out["tau_measured"])
    assert out["restitution"] == 0.8  # recorded as given


def test_measured_tau_is_the_gates_fit_and_an_unresolved_one_gives_no_ratio(synthetic_bed):
    """compare_dynamics fits the measured gap with granseg.stats.fit_relaxation, the gate's fit
    (one tau_seg, the same number on the same series); a gap with no resolved approach gets no
    tau and no ratio, and still the prediction."""
    from granseg.stats import fit_relaxation

    rng = np.random.default_rng(13)
    t = np.linspace(0.0, 400.0, 401)
    gap = -0.3 * (1.0 - np.exp(-t / 40.0)) + 0.01 * rng.standard_normal(t.size)
    kw = dict(smoothing=0.0, prediction_times=61)
    out = compare_dynamics(t, gap, synthetic_bed, [1.0, 1.0], [1.0, 0.5], 0.0, t_min=5.0, **kw)
    fit = fit_relaxation(t, gap, t_min=5.0)
    assert fit.resolved and out["tau_measured"] == fit.tau and out["tau_measured_se"] == fit.tau_se
    assert out["tau_measured"] == pytest.approx(40.0, abs=4 * fit.tau_se)
    assert out["ratio"] == pytest.approx(out["tau_predicted"] / fit.tau)
    flat = -0.3 + 0.01 * rng.standard_normal(t.size)
    none = compare_dynamics(t, flat, synthetic_bed, [1.0, 1.0], [1.0, 0.5], 0.0, t_min=5.0, **kw)
    assert none["tau_measured"] is None and none["ratio"] is None
    assert not none["tau_measured_resolved"] and none["verdict"].startswith("no ratio")
    assert none["tau_predicted"] == pytest.approx(out["tau_predicted"]) and none["gap_predicted"]
