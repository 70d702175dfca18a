"""Convergence gate: segregation watched, MSER cap, relaxation time, correlation-time blocks."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.signal import lfilter

from analysis.convergence.gate import assess_convergence
from analysis.convergence.stationarity import block_se_curve, correlation_time, mser_truncation
from analysis.observables.frame import frame_observables, segregation_slope
from analysis.observables.profiles import bin_profiles
from analysis.reading.records import run_record_frames
from granseg.frames import Frame, write_frame
from granseg.stats import fit_relaxation

#: The figure arguments of the convergence kind besides its case (analysis.report.figure_kinds).
_FIGURE = {"name": "convergence_c", "paper_figure": None, "title": None, "comparison": {}}


def _ar1(rng, n, phi=0.8, sigma=1.0):
    eps = rng.normal(scale=sigma, size=n)
    eps[0] /= np.sqrt(1 - phi**2)
    return lfilter([1.0], [1.0, -phi], eps)


def _run(rng, tau_gap, n=1000, dt=2.0, amp=1.0):
    """Synthetic chute run from the mixed start: flat KE, u_x, z_com; gap and slope relax."""
    t = dt * np.arange(n)
    relax = np.exp(-t / tau_gap) if tau_gap else np.zeros(n)
    obs = {
        "ke": 10.0 + _ar1(rng, n, sigma=0.1),
        "ux": 3.0 + _ar1(rng, n, sigma=0.05),
        "z_com": 6.0 + _ar1(rng, n, sigma=0.05),
        "gap": -1.0 + amp * relax + _ar1(rng, n, sigma=0.05),
        "slope": -0.4 + 0.3 * amp * relax + _ar1(rng, n, sigma=0.05),
    }
    return t, obs


def test_gate_refuses_a_gap_that_still_relaxes_while_energy_and_velocity_are_flat():
    # tau_seg = 1500 in a run of 2000: the flow observables are steady long before the
    # segregation is; the old gate (KE, u_x, z_com only) would have accepted this run
    rng = np.random.default_rng(1)
    t, obs = _run(rng, tau_gap=1500.0)
    old = assess_convergence(t, obs, watched=("ke", "ux", "z_com"))
    assert old.converged
    rep = assess_convergence(t, obs)
    assert not rep.converged
    assert any(r.startswith("gap") for r in rep.reasons)
    series = rep.to_dict()["series"]
    assert all(series[c]["stationary"] for c in ("ke", "ux", "z_com"))
    assert not series["gap"]["stationary"] and series["gap"]["mser_at_cap"]
    # the relaxation is measured from the mixed start and sets the further time needed:
    # a window from 3 tau to 6 tau, i.e. about 9000 - 2000 more
    assert rep.tau_seg == pytest.approx(1500.0, rel=0.3)
    assert rep.needed_time == pytest.approx(6 * rep.tau_seg - rep.t_end, rel=1e-9)


def test_gate_passes_a_run_whose_segregation_has_relaxed():
    rng = np.random.default_rng(2)
    t, obs = _run(rng, tau_gap=100.0)
    rep = assess_convergence(t, obs)
    assert rep.converged and rep.reasons == [] and rep.needed_time == 0.0
    fit = rep.to_dict()["fit"]
    assert abs(rep.tau_seg - 100.0) < max(3 * fit["tau_se"], 15.0)
    # window: after 3 tau_seg, longer than 3 tau_seg; the transient left biases the gap by
    # less than its standard error
    assert rep.t_start >= 3 * rep.tau_seg and rep.t_end - rep.t_start >= 3 * rep.tau_seg
    gap = rep.to_dict()["gap"]
    assert abs(gap["mean"] - (-1.0)) < 3 * gap["se"]
    # blocks: at least 5 tau_corr of the slowest series (AR(1) phi = 0.8: tau = 4 frames = 8)
    d = rep.to_dict()
    assert d["block_length"] >= 5 * max(rep.tau_corr.values()) and d["n_blocks"] >= 5
    assert max(rep.tau_corr.values()) == pytest.approx(8.0, rel=0.4)
    json.dumps(d, allow_nan=False)  # JSON-safe


def test_gate_passes_stationary_runs_without_false_refusals():
    # 30 stationary AR(1) runs (g = 9): at z_max = 4 the gate should refuse almost none
    rng = np.random.default_rng(3)
    refused = sum(not assess_convergence(*_run(rng, tau_gap=None)).converged for _ in range(30))
    assert refused <= 1


def test_production_window_must_span_several_relaxation_times():
    rng = np.random.default_rng(4)
    t, obs = _run(rng, tau_gap=150.0)
    ok = assess_convergence(t, obs, min_production_taus=3.0)
    assert ok.converged
    rep = assess_convergence(t, obs, min_production_taus=12.0)
    assert not rep.converged and any(r.startswith("window") for r in rep.reasons)
    want = max(rep.t_start, 3 * rep.tau_seg) + 12 * rep.tau_seg - rep.t_end
    assert rep.needed_time == pytest.approx(want, rel=1e-9) and rep.needed_time > 0


def test_window_too_short_for_blocks_of_the_correlation_time_is_not_converged():
    # phi = 0.995: tau_corr ~ 200 frames; 5 blocks of 5 tau_corr need 5000 frames of 1200
    rng = np.random.default_rng(5)
    n = 1200
    t = np.arange(n, dtype=float)
    obs = {c: _ar1(rng, n, phi=0.995) for c in ("ke", "ux", "z_com", "slope")}
    obs["gap"] = _ar1(rng, n, phi=0.8)
    rep = assess_convergence(t, obs, z_max=1e9)  # drift tests off: blocking only
    assert not rep.converged
    assert any("blocks" in r or "correlation time" in r for r in rep.reasons)
    assert rep.n_blocks == 5 and rep.needed_time > 0


def test_mser_cap_and_missing_segregation_series():
    x = np.arange(400.0) + np.random.default_rng(6).normal(size=400)
    d, at_cap = mser_truncation(x, max_fraction=0.5)
    assert at_cap and d == 200
    d, at_cap = mser_truncation(np.r_[np.full(50, 9.0), np.zeros(350)], max_fraction=0.5)
    assert not at_cap and d == 50
    rng = np.random.default_rng(7)
    t, obs = _run(rng, tau_gap=None)
    del obs["gap"], obs["slope"]
    rep = assess_convergence(t, obs)
    assert not rep.converged and any("segregation not watched" in r for r in rep.reasons)


def test_relaxation_fit_and_correlation_time_of_known_series():
    rng = np.random.default_rng(8)
    t = np.linspace(0, 1000, 2001)
    x = 2.0 - 1.5 * np.exp(-t / 120.0) + 0.05 * _ar1(rng, t.size)
    fit = fit_relaxation(t, x)
    assert fit.resolved and abs(fit.tau - 120.0) < 3 * fit.tau_se
    assert fit.g_inf == pytest.approx(2.0, abs=0.02) and fit.g0 == pytest.approx(0.5, abs=0.05)
    assert not fit_relaxation(t, 0.05 * _ar1(rng, t.size)).resolved  # nothing to fit
    # AR(1): g = (1 + phi)/(1 - phi) = 9, tau_int = (g - 1)/2 = 4 samples
    tau, resolved = correlation_time(_ar1(rng, 40000, phi=0.8), dt=0.5)
    assert resolved and tau == pytest.approx(2.0, rel=0.15)


def test_block_se_rises_to_the_correlated_plateau():
    rng = np.random.default_rng(9)
    phi, n = 0.9, 2**15
    x = _ar1(rng, n, phi=phi)
    curve = block_se_curve(x)
    se = curve.set_index("block_frames")["se"]
    sigma = 1 / math.sqrt(1 - phi**2)
    plateau = math.sqrt((1 + phi) / (1 - phi)) * sigma / math.sqrt(n)
    assert se[1] == pytest.approx(sigma / math.sqrt(n), rel=0.05)  # naive error
    assert se[256] == pytest.approx(plateau, rel=0.2)  # 128 blocks
    assert se[1] < se[8] < se[64]


def test_segregation_slope_is_the_ln_ratio_slope_of_barometric_species():
    # n1 ~ exp(-z/2), n2 ~ exp(-z/4): ln(n1/n2) = const - z/4
    rng = np.random.default_rng(10)
    z1, z2 = rng.exponential(2.0, 20000), rng.exponential(4.0, 20000)
    z = np.r_[z1, z2]
    lab = np.r_[np.ones(z1.size, bool), np.zeros(z2.size, bool)]
    m = segregation_slope(z, lab)
    assert m == pytest.approx(-0.25, abs=0.01)
    # a window keeps the slope (the ratio is exactly exponential at every height)
    assert segregation_slope(z, lab, (1.0, 6.0)) == pytest.approx(-0.25, abs=0.02)
    # separated labels have no finite maximum-likelihood slope
    assert math.isnan(
        segregation_slope(
            np.r_[np.zeros(10), np.ones(10) + 5], np.r_[np.ones(10, bool), np.zeros(10, bool)]
        )
    )


def test_gap_and_centre_of_mass_are_measured_from_the_base():
    f = Frame(
        step=3,
        box=np.zeros((3, 2)),
        ids=np.arange(4),
        types=np.array([1, 1, 2, 2]),
        radius=np.ones(4),
        pos=np.array([[0, 0, 11.0], [0, 0, 13.0], [0, 0, 15.0], [0, 0, 19.0]]),
        vel=None,
    )
    obs = frame_observables(f, {1: 1.0, 2: 0.5}, z_origin=10.0)
    assert obs["gap"] == pytest.approx(2.0 - 7.0)
    assert obs["z_com"] == pytest.approx((1 + 3 + 0.5 * 5 + 0.5 * 9) / 3)


def test_run_record_frames_reads_both_record_layouts():
    steps = np.array([100, 200, 300])
    contract = {
        "length_scale": 2.0,
        "z_origin": 1.5,
        "frame_times": [1.0, 2.0, 3.0],
        "analysis_start": 2.0,
    }
    r = run_record_frames(contract, steps, 2.0, math.sqrt(2.0))
    assert r["z_origin"] == 3.0 and r["t_min"] == pytest.approx(2 * math.sqrt(2))
    assert r["times"] == pytest.approx(np.array([1.0, 2.0, 3.0]) * math.sqrt(2))
    dem = {"z_origin": 3.0, "dt": 0.01}  # z_origin already in R1
    r = run_record_frames(dem, steps, 2.0, math.sqrt(2.0))
    assert r["z_origin"] == 3.0 and r["t_min"] is None
    assert r["times"] == pytest.approx(steps * 0.01 * math.sqrt(2))
    edmd = {"frames": {"times": [300.0, 302.0, 304.0]}}
    assert run_record_frames(edmd, steps)["times"].tolist() == [300.0, 302.0, 304.0]
    assert run_record_frames({}, steps)["times"].tolist() == [100.0, 200.0, 300.0]  # MC sweeps
    with pytest.raises(ValueError, match="different runs"):
        run_record_frames({"frame_times": [1.0]}, steps)


def test_bin_profiles_records_the_engine_decision_and_flags_disagreement(tmp_path):
    rng = np.random.default_rng(11)
    path = tmp_path / "f.dump"
    n = 60
    with open(path, "w") as fh:
        for k in range(120):
            z = 1.0 + rng.exponential(3.0, n)
            pos = np.column_stack([rng.uniform(0, 10, n), rng.uniform(0, 10, n), z])
            write_frame(
                fh,
                Frame(
                    step=k,
                    box=np.array([[0, 10.0], [0, 10], [0, 100]]),
                    ids=np.arange(1, n + 1),
                    types=1 + np.arange(n) % 2,
                    radius=np.ones(n),
                    pos=pos,
                    vel=rng.normal(size=(n, 3)),
                ),
            )
    kw = dict(bin_width=1.0, z_max=30.0, masses={1: 1.0, 2: 0.5}, n_blocks=5, discard_frames="auto")
    bin_profiles(
        path,
        tmp_path / "a.csv",
        tmp_path / "a.json",
        **kw,
        loop_convergence={"converged": False, "reason": "budget"},
    )
    meta = json.loads((tmp_path / "a.json").read_text())
    assert meta["converged"] is True
    assert meta["convergence_engine"]["reason"] == "budget"
    assert meta["convergence_agreement"].startswith("DISAGREE")


def test_convergence_panel_of_a_refused_run(tmp_path):
    # heavy species sinking throughout the run: the gap still falls at the end
    rng = np.random.default_rng(12)
    path = tmp_path / "sink.dump"
    n = 80
    with open(path, "w") as fh:
        for k in range(150):
            types = 1 + np.arange(n) % 2
            z = 1.0 + rng.exponential(3.0, n)
            z[types == 1] *= 1.0 - 0.003 * k  # species 1 creeps down
            pos = np.column_stack([rng.uniform(0, 10, n), rng.uniform(0, 10, n), z])
            write_frame(
                fh,
                Frame(
                    step=k,
                    box=np.array([[0, 10.0], [0, 10], [0, 100]]),
                    ids=np.arange(1, n + 1),
                    types=types,
                    radius=np.ones(n),
                    pos=pos,
                    vel=rng.normal(size=(n, 3)),
                ),
            )
    bin_profiles(
        path,
        tmp_path / "p.csv",
        tmp_path / "p.json",
        bin_width=1.0,
        z_max=30.0,
        masses={1: 1.0, 2: 0.5},
        n_blocks=5,
        discard_frames="auto",
        convergence_csv=tmp_path / "c.csv",
    )
    from analysis.report.figures import figure_convergence

    table = figure_convergence(
        [tmp_path / "c.csv"],
        [tmp_path / "p.json"],
        tmp_path / "f.png",
        tmp_path / "f.csv",
        **_FIGURE,
        cases=[{"case": "sink", "label": "sinking"}],
    )
    case_row = table[table["series"] == "case"].iloc[0]
    assert not case_row["converged"] and "gap" in case_row["reasons"]
    gap_row = table[table["series"] == "gap"].iloc[0]
    assert not gap_row["stationary"] and gap_row["drift"] < 0
    assert (tmp_path / "f.png").stat().st_size > 10_000


def test_window_check_flags_a_window_shorter_than_ten_tau_int():
    from analysis.convergence.gate import window_check

    rng = np.random.default_rng(21)
    # AR(1) with phi = 0.9: tau_int = 19 frames; 4000 frames = 210 tau_int, not short (the
    # estimate from 4000 frames scatters by ~30 %, with a heavy upper tail: 47 for this seed)
    long = window_check(-1.0 + _ar1(rng, 4000, phi=0.9, sigma=0.05), dt=2.0)
    assert 5 < long["gap_tau_int"]["frames"] < 60
    assert long["gap_tau_int"]["time"] == pytest.approx(2.0 * long["gap_tau_int"]["frames"])
    assert long["window_over_tau_int"] > 10 and long["short_window"] is False
    # phi = 0.9999: tau_int = 2e4 frames, 2000 frames = 0.1 tau_int: Sokal's window finds no
    # W >= 5 tau_int(W) (or a ratio below 10), and the window is short
    short = window_check(-1.0 + _ar1(rng, 2000, phi=0.9999, sigma=0.05), dt=2.0)
    assert short["short_window"] is True
    assert not short["gap_tau_int"]["window_resolved"] or short["window_over_tau_int"] < 10
    # the cross-check from the relaxation time: exp(-|t|/tau_seg) gives tau_int = 2 tau_seg/dt
    # (to O(dt/tau_seg)^2): tau_seg = 100, dt = 2 -> 100 frames; 4000 frames = 40 tau_int
    x = -1.0 + _ar1(rng, 4000, phi=0.9, sigma=0.05)
    ok = window_check(x, dt=2.0, tau_seg=100.0)
    assert ok["gap_tau_int"]["from_tau_seg_frames"] == pytest.approx(100.0, rel=1e-3)
    assert ok["window_over_tau_int_from_tau_seg"] == pytest.approx(40.0, rel=1e-3)
    assert ok["short_window_tau_seg"] is False
    assert window_check(x, dt=2.0, tau_seg=500.0)["short_window_tau_seg"] is True  # 8 tau_int
    assert window_check(x, dt=2.0, tau_seg=500.0)["short_window"] is True  # either estimate flags
    assert window_check(x, dt=2.0)["short_window_tau_seg"] is None
    # first and last thirds: means with blocking SEs and their difference in SE
    th = ok["window_thirds"]
    k = x.size // 3
    assert th["gap_first"] == pytest.approx(x[:k].mean())
    assert th["gap_last"] == pytest.approx(x[-k:].mean())
    assert th["difference_in_se"] == pytest.approx(
        (th["gap_last"] - th["gap_first"]) / math.hypot(th["gap_first_se"], th["gap_last_se"])
    )


def test_bin_profiles_of_a_chute_writes_blocks_and_the_window_check(tmp_path):
    from analysis.comparison.agreement import ln_ratio_slope
    from analysis.observables.profiles import read_profile_blocks, read_profiles

    rng = np.random.default_rng(13)
    path = tmp_path / "f.dump"
    n = 200
    with open(path, "w") as fh:
        for k in range(120):
            types = 1 + np.arange(n) % 2
            z = 1.0 + rng.exponential(np.where(types == 1, 2.0, 4.0))
            pos = np.column_stack([rng.uniform(0, 10, n), rng.uniform(0, 10, n), z])
            write_frame(
                fh,
                Frame(
                    step=k,
                    box=np.array([[0, 10.0], [0, 10], [0, 100]]),
                    ids=np.arange(1, n + 1),
                    types=types,
                    radius=np.ones(n),
                    pos=pos,
                    vel=rng.normal(size=(n, 3)),
                ),
            )
    kw = dict(bin_width=1.0, z_max=30.0, masses={1: 1.0, 2: 0.5}, n_blocks=5, discard_frames="auto")
    bin_profiles(
        path,
        tmp_path / "profiles.csv",
        tmp_path / "profiles.json",
        meta={"case": "c", "engine": "edmd"},
        convergence_csv=tmp_path / "convergence.csv",
        blocks_path=tmp_path / "profiles_blocks.npz",
        **kw,
    )
    meta = json.loads((tmp_path / "profiles.json").read_text())
    prof = read_profiles(tmp_path / "profiles.csv")
    blocks = read_profile_blocks(tmp_path / "profiles.csv")
    nb = meta["n_blocks"]
    assert blocks["n1"].shape == (nb, len(prof)) and blocks["n2"].shape == (nb, len(prof))
    # the block means average to the table's densities (blocks of near-equal frame counts)
    w = blocks["frames_in_block"][:, None] / blocks["frames_in_block"].sum()
    assert np.allclose((w * blocks["n1"]).sum(axis=0), prof["n1"], rtol=1e-8)
    # independent frames: tau_int ~ 1, the window of 120 frames is not short
    assert meta["window_frames"] == meta["frames_used"]
    assert meta["gap_tau_int"]["frames"] == pytest.approx(1.0, abs=0.5)
    assert meta["short_window"] is False
    assert set(meta["window_thirds"]) >= {"gap_first", "gap_last", "difference_in_se"}
    fit = ln_ratio_slope(prof, 0.3, z_min=1.0, blocks=blocks)
    assert fit["slope_se_method"] == "blocks" and fit["n_blocks_used"] >= 2
    # the slope of exp(-z/2) over exp(-z/4): -1/4; block SE and WLS SE of the same order
    assert abs(fit["slope"] + 0.25) < 5 * fit["slope_se"]
    assert 0.3 < fit["slope_se"] / fit["slope_se_fit"] < 3
    # a box case records no window check
    bin_profiles(
        path, tmp_path / "b.csv", tmp_path / "b.json", meta={"case": "b", "engine": "mc"}, **kw
    )
    assert "short_window" not in json.loads((tmp_path / "b.json").read_text())
    # the convergence panel's table carries the flag
    from analysis.report.figures import figure_convergence

    table = figure_convergence(
        [tmp_path / "convergence.csv"],
        [tmp_path / "profiles.json"],
        tmp_path / "f.png",
        tmp_path / "f.csv",
        **_FIGURE,
        cases=[{"case": "c", "label": "c"}],
    )
    assert table.iloc[0]["short_window"] == False  # noqa: E712


def test_gate_settings_are_resolved_once_with_the_engine_override():
    """analysis.convergence.settings.gate_settings: the one dict of the gate's arguments for the
    loop and bin_profiles; the engine's min_production_tau overrides profiles.convergence, the
    relative
    tolerance is a chute criterion, and every key is an argument of the gate."""
    import inspect

    from analysis.convergence.settings import GATE_SETTINGS, gate_settings

    profiles = {
        "n_blocks": 10,
        "stationarity_rel_tol": 0.02,
        "convergence": {"min_production_taus": 3.0, "min_blocks": 5, "transient_taus": 2.0},
    }
    engine = {"chunk": 200.0, "min_time": 600.0, "max_time": 2500.0, "min_production_tau": 6.0}
    chute = gate_settings(profiles, engine, chute=True)
    assert chute["min_production_taus"] == 6.0  # the engine's override
    assert chute["rel_tol"] == 0.02 and chute["min_blocks"] == 5 and chute["transient_taus"] == 2.0
    box = gate_settings(profiles, {**engine, "min_production_tau": None}, chute=False)
    assert box["min_production_taus"] == 3.0 and box["rel_tol"] == 0.0
    # without profiles.convergence.min_blocks, n_blocks is the fewest blocks
    assert gate_settings({"n_blocks": 10}, chute=True)["min_blocks"] == 10
    params = inspect.signature(assess_convergence).parameters
    assert set(chute) == set(GATE_SETTINGS) <= set(params)
    with pytest.raises(ValueError, match="unknown keys"):
        gate_settings({"convergence": {"min_production_tau": 6.0}}, chute=True)
    # the gate records exactly the settings it was given
    rng = np.random.default_rng(11)
    t, obs = _run(rng, tau_gap=100.0)
    crit = assess_convergence(t, obs, **chute).details["criteria"]
    assert {k: crit[k] for k in chute} == chute
