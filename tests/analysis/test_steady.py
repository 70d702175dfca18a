"""Steady-state detection: MSER truncation, drift refusal, observables, auto-discard in binning."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
from scipy.signal import lfilter

from analysis.convergence.stationarity import detect_steady_state, drift_test, is_stationary
from analysis.observables.frame import frame_observables, observable_series
from analysis.observables.profiles import bin_profiles
from granseg.frames import Frame, write_frame
from granseg.stats import blocking_analysis


def _ar1(rng, n, phi=0.5, sigma=1.0):
    eps = rng.normal(scale=sigma, size=n)
    eps[0] /= np.sqrt(1 - phi**2)
    return lfilter([1.0], [1.0, -phi], eps)


def test_transient_is_cut_where_its_bias_is_below_the_noise():
    rng = np.random.default_rng(10)
    n, tau, amp = 5000, 100.0, 5.0
    t = np.arange(n)
    transient = amp * np.exp(-t / tau)
    x = 2.0 + transient + _ar1(rng, n)
    d = detect_steady_state(x)
    assert 0 < d < n // 2
    # MSER's aim: the transient left in the kept data biases its mean by less than its SE
    se = blocking_analysis(x[d:]).se
    assert transient[d:].mean() < 2 * se
    assert transient.mean() > 2 * se  # and without the cut it would not be
    assert is_stationary(x[d:])


def test_stationary_series_is_kept_whole_and_accepted():
    rng = np.random.default_rng(11)
    x = 1.0 + _ar1(rng, 4000, phi=0.8)
    assert detect_steady_state(x) < 400  # nothing to cut (MSER noise only)
    assert is_stationary(x)
    assert is_stationary(np.full(100, 3.0))  # a constant is stationary
    d = drift_test(np.full(100, 3.0))
    assert d.z == 0.0 and d.drift == 0.0


def test_drifting_series_is_refused_with_a_significant_statistic():
    # e.g. the mean velocity of a runaway chute flow grows linearly (docs/theory.md §11)
    rng = np.random.default_rng(12)
    n, slope = 6000, 2e-3  # drift 12 over noise of sd 2.3 (g = 19)
    x = slope * np.arange(n) + _ar1(rng, n, phi=0.9)
    d = detect_steady_state(x)  # MSER cuts a trend as late as allowed
    assert not is_stationary(x[d:])
    assert drift_test(x[d:]).z > 4
    # the slope and its correlation-corrected error: true slope within 3 SE
    d_all = drift_test(x)
    assert abs(d_all.slope - slope) < 3 * d_all.slope_se
    assert d_all.statistical_inefficiency > 10  # AR(1) phi = 0.9 has g = 19
    # a caller may accept a drift that is physically negligible: 12 over a mean of 6
    assert is_stationary(x, rel_tol=2.5)
    assert not is_stationary(x, rel_tol=1.5)
    assert not is_stationary(np.arange(1000.0))  # noiseless ramp: z = inf


def test_drift_statistic_has_unit_spread_on_stationary_ar1():
    # the correlation correction must make z ~ |N(0,1)|: without it (g = 1) an AR(1) with
    # phi = 0.9 would give z about sqrt(19) times larger
    rng = np.random.default_rng(13)
    z = np.array([drift_test(_ar1(rng, 4096, phi=0.9)).z for _ in range(60)])
    # E[z^2] = 1 for a standard normal; 60 samples: sd of mean(z^2) ~ 0.18, and g's own
    # estimate scatters by ~15 %
    assert 0.4 < np.mean(z**2) < 1.7


def test_frame_observables_by_hand():
    f = Frame(
        step=7,
        box=np.zeros((3, 2)),
        ids=np.arange(4),
        types=np.array([1, 2, 2, 3]),
        radius=np.ones(4),
        pos=np.array([[0, 0, 1.0], [0, 0, 3.0], [0, 0, 5.0], [0, 0, 0.0]]),
        vel=np.array([[1.0, 0, 0], [0, 2.0, 0], [3.0, 0, 0], [9.0, 9, 9]]),
    )
    obs = frame_observables(f, {1: 1.0, 2: 0.5})
    # base bead (type 3) excluded; masses 1, 0.5, 0.5
    assert obs["step"] == 7
    assert np.isclose(obs["z_com"], (1 * 1 + 0.5 * 3 + 0.5 * 5) / 2)
    assert np.isclose(obs["ux"], (1 * 1 + 0.5 * 0 + 0.5 * 3) / 2)
    assert np.isclose(obs["ke"], (0.5 * 1 * 1 + 0.5 * 0.5 * 4 + 0.5 * 0.5 * 9) / 3)
    f.vel = None
    assert np.isnan(frame_observables(f, {1: 1.0, 2: 0.5})["ke"])


def _settling_dump(path, n_frames, drift=0.0, seed=14, n=60):
    """Particles whose mean height relaxes from 8 to 4 (tau = 20 frames), plus optional drift."""
    rng = np.random.default_rng(seed)
    with open(path, "w") as fh:
        for k in range(n_frames):
            zbar = 4.0 + 4.0 * np.exp(-k / 20.0) + drift * k
            z = 1.0 + rng.exponential(zbar - 1.0, n)
            pos = np.column_stack([rng.uniform(0, 10, n), rng.uniform(0, 10, n), z])
            vel = rng.normal(size=(n, 3))
            vel[:, 0] += drift * k
            write_frame(
                fh,
                Frame(
                    step=k,
                    box=np.array([[0, 10.0], [0, 10], [0, 100]]),
                    ids=np.arange(1, n + 1),
                    types=1 + np.arange(n) % 2,
                    radius=np.ones(n),
                    pos=pos,
                    vel=vel,
                ),
            )
    return path


def test_bin_profiles_auto_discard_and_refusal(tmp_path):
    masses = {1: 1.0, 2: 0.5}
    path = _settling_dump(tmp_path / "settle.dump", 300)
    obs = observable_series(path, masses)
    assert len(obs) == 300 and obs["z_com"].iloc[:10].mean() > obs["z_com"].iloc[-100:].mean()
    bin_profiles(
        path,
        tmp_path / "p.csv",
        tmp_path / "p.json",
        bin_width=1.0,
        z_max=20.0,
        masses=masses,
        n_blocks=5,
        discard_frames="auto",
        meta={"case": "settle"},
        convergence_csv=tmp_path / "c.csv",
    )
    meta = json.loads((tmp_path / "p.json").read_text())
    d = meta["frames_discarded"]
    assert meta["converged"] and meta["convergence"]["reasons"] == []
    assert d == meta["steady_state"]["discard"] and 20 <= d < 150  # > one tau, < half
    assert meta["frames_used"] == 300 - d
    series = pd.read_csv(tmp_path / "c.csv")
    assert len(series) == 300 and series["in_window"].sum() == 300 - d
    assert {"t", "ke", "ux", "z_com", "gap", "slope"} <= set(series.columns)
    # a drifting run is binned and recorded as not converged, with the drifting series named
    drifting = _settling_dump(tmp_path / "run.dump", 300, drift=0.02)
    bin_profiles(
        drifting,
        tmp_path / "q.csv",
        tmp_path / "q.json",
        bin_width=1.0,
        z_max=20.0,
        masses=masses,
        n_blocks=5,
        discard_frames="auto",
    )
    meta = json.loads((tmp_path / "q.json").read_text())
    assert meta["converged"] is False
    assert any(r.startswith(("z_com", "ux")) for r in meta["convergence"]["reasons"])


def _flowing_dump(path, n_frames, drift, n=600, seed=3):
    """A steady flow (u_x = 1, mean height 5) whose height and speed creep by `drift` a frame."""
    rng = np.random.default_rng(seed)
    with open(path, "w") as fh:
        for k in range(n_frames):
            z = 1.0 + rng.exponential(4.0 + drift * k, n)
            pos = np.column_stack([rng.uniform(0, 10, n), rng.uniform(0, 10, n), z])
            vel = rng.normal(size=(n, 3))
            vel[:, 0] += 1.0 + drift * k
            write_frame(
                fh,
                Frame(
                    step=k,
                    box=np.array([[0, 10.0], [0, 10], [0, 100]]),
                    ids=np.arange(1, n + 1),
                    types=1 + np.arange(n) % 2,
                    radius=np.ones(n),
                    pos=pos,
                    vel=vel,
                ),
            )
    return path


def test_relative_tolerance_accepts_negligible_drift_only(tmp_path):
    # height and u_x creep by 5e-4 per frame: u_x by ~12 % over the window, resolved by 600
    # particles (|b|/SE ~ 10 > 4) but below rel_tol = 0.2; a creep of 0.01 per frame (u_x
    # tripling, a runaway) is refused at the same tolerance
    masses = {1: 1.0, 2: 0.5}
    kw = dict(bin_width=1.0, z_max=60.0, masses=masses, n_blocks=5, discard_frames="auto")

    def converged(name, **extra):
        bin_profiles(dump, tmp_path / f"{name}.csv", tmp_path / f"{name}.json", **kw, **extra)
        return json.loads((tmp_path / f"{name}.json").read_text())["converged"]

    dump = _flowing_dump(tmp_path / "creep.dump", 300, drift=5e-4)
    assert not converged("a")
    assert converged("b", stationarity_rel_tol=0.2)
    dump = _flowing_dump(tmp_path / "run.dump", 300, drift=1e-2)
    assert not converged("c", stationarity_rel_tol=0.2)


def test_relaxation_mean_se_matches_the_scatter_of_window_means():
    """An AR(1) series with correlation time tau: the formula gives the replicas' scatter."""
    from analysis.convergence.gate import relaxation_mean_se

    rng = np.random.default_rng(7)
    tau, dt, n, reps = 20.0, 1.0, 100, 4000  # windows of 5 tau
    a = np.exp(-dt / tau)
    x = np.empty((reps, n))
    x[:, 0] = rng.standard_normal(reps)
    for i in range(1, n):
        x[:, i] = a * x[:, i - 1] + np.sqrt(1 - a * a) * rng.standard_normal(reps)
    scatter = x.mean(axis=1).std(ddof=1)
    # with the true variance (1) the formula is exact for the continuous process
    exact = relaxation_mean_se(np.array([-1.0, 1.0]) / np.sqrt(2.0), tau, n * dt)  # s^2 = 1
    assert abs(exact / scatter - 1) < 0.08
    # from each window's own sample variance it is lower on average (the slow mode is
    # under-sampled: about 0.79 of the scatter here), but within 30 %
    est = np.mean([relaxation_mean_se(w, tau, n * dt) for w in x[:500]])
    assert 0.7 < est / scatter < 1.0


def test_reported_gap_error_is_the_largest_estimate():
    """A slowly wandering gap: the error reported by the gate is not the short-block one."""
    rng = np.random.default_rng(3)
    n, tau = 3000, 300.0
    t = np.arange(n, dtype=float)
    a = np.exp(-1 / tau)
    g = np.empty(n)
    g[0] = 0.0
    for i in range(1, n):
        g[i] = a * g[i - 1] + np.sqrt(1 - a * a) * 0.2 * rng.standard_normal()
    gap = -2.0 + 1.5 * np.exp(-t / tau) + g
    obs = {
        "ke": 1 + 0.01 * rng.standard_normal(n),
        "ux": 1 + 0.01 * rng.standard_normal(n),
        "gap": gap,
        "slope": gap / 10.0,
    }
    from analysis.convergence.gate import assess_convergence

    rep = assess_convergence(t, obs)
    gd = rep.details["gap"]
    known = [v for k, v in gd.items() if k.startswith("se_") and k != "se_method" and v]
    assert gd["se"] == max(known)
    # the relaxation is resolved, and its estimate exceeds the short-block one
    assert rep.tau_seg is not None
    assert gd["se_method"] == "se_tau_seg"
    assert gd["se"] > 1.3 * gd["se_blocks"]
