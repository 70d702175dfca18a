"""Tests of the event-driven hard-sphere engine (hardspheres.edmd).

Units R1 = m1 = g = 1 (docs/theory.md §0). Fast tests by default; long validations are marked
``slow`` and their measured numbers are quoted in the docstrings.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from granseg.eos import carnahan_starling_z
from hardspheres import _edmd_kernels as K
from hardspheres.edmd import (
    EDMDSystem,
    chute_system,
    enskog_collision_rate,
    haff_temperature,
    kolafa_z,
    make_base,
)


def two_body(e, m2=0.5, r2=0.7):
    """Two spheres on an oblique collision course in a big periodic box, no gravity."""
    pos = np.array([[5.0, 5.0, 5.0], [8.0, 5.6, 5.3]])
    vel = np.array([[1.0, 0.2, -0.1], [-0.5, 0.0, 0.0]])
    return EDMDSystem(
        pos,
        vel,
        np.array([1.0, r2]),
        np.array([1.0, m2]),
        np.array([0, 1]),
        np.array([[0.0, 20.0]] * 3),
        restitution=e,
    )


# --------------------------------------------------------------------------- collision rules
@pytest.mark.parametrize("e", [1.0, 0.9, 0.5])
def test_pair_collision_rule_exact(e):
    s = two_body(e)
    p0 = s.momentum()
    _, v0 = s.state_at_time()
    assert s.run(n_events=1) == 1
    assert s.event_counts()["pair"] == 1
    x, v = s.state_at_time()
    dr = x[0] - x[1]
    r = np.linalg.norm(dr)
    # contact found to round-off: |r - sigma| ~ 1e-15 sigma
    assert abs(r - 1.7) < 1e-12
    n = dr / r
    # momentum conserved exactly up to round-off (|p| ~ 1)
    np.testing.assert_allclose(s.momentum(), p0, atol=1e-12, rtol=0)
    g0 = v0[0] - v0[1]
    g1 = v[0] - v[1]
    # normal relative velocity reversed and scaled by e (docs/theory.md §7)
    assert g0 @ n < 0
    assert abs(g1 @ n + e * (g0 @ n)) < 1e-12
    # frictionless: tangential relative velocity unchanged
    np.testing.assert_allclose(g1 - (g1 @ n) * n, g0 - (g0 @ n) * n, atol=1e-12, rtol=0)
    # energy loss of the collision is (1-e^2) mu vn^2 / 2, and it is what the kernel books
    mu = 0.5 / 1.5
    ke_loss = 0.5 * mu * (1 - e * e) * (g0 @ n) ** 2
    ke0 = 0.5 * (v0[0] @ v0[0] + 0.5 * v0[1] @ v0[1])
    ke1 = 0.5 * (v[0] @ v[0] + 0.5 * v[1] @ v[1])
    assert abs((ke0 - ke1) - ke_loss) < 1e-12
    assert abs(s.fstats[K.F_ELOSS] - ke_loss) < 1e-12


def test_floor_bounce_exact_time_and_speed():
    # a sphere dropped from rest at height h above the floor lands at t = sqrt(2h/g)
    # and leaves with e times the impact speed (free fall, exact)
    h = 3.0
    s = EDMDSystem(
        np.array([[2.0, 2.0, h + 1.0]]),
        np.zeros((1, 3)),
        np.ones(1),
        np.ones(1),
        np.zeros(1, dtype=np.int64),
        np.array([[0.0, 6.0], [0.0, 6.0], [0.0, 20.0]]),
        periodic=(True, True, False),
        gravity=(0.0, 0.0, -1.0),
        restitution_base=0.8,
        floor_z=0.0,
    )
    s.run(n_events=1)
    assert abs(s.time - math.sqrt(2 * h)) < 1e-13
    _, v = s.state_at_time()
    assert abs(v[0, 2] - 0.8 * math.sqrt(2 * h)) < 1e-12


@pytest.mark.parametrize("offset", [-0.9, -0.4, 0.1])
def test_bead_collision_rule(offset):
    # a sphere falls onto a fixed bead (tilted gravity); at contact the normal velocity is
    # reversed times e_base and the tangential part is kept
    rb = 0.5
    beads = np.array([[3.0, 3.0, 0.0]])
    s = EDMDSystem(
        np.array([[3.0 + offset, 3.1, 2.2]]),
        np.array([[0.2, 0.0, 0.0]]),
        np.ones(1),
        np.ones(1),
        np.zeros(1, dtype=np.int64),
        np.array([[0.0, 6.0], [0.0, 6.0], [-0.5, 20.0]]),
        periodic=(True, True, False),
        gravity=(math.sin(0.4), 0.0, -math.cos(0.4)),
        restitution_base=0.7,
        floor_z=-0.5,
        beads=beads,
        bead_radius=rb,
    )
    dt = 1e-9
    s.run(n_events=1)
    assert s.event_counts()["bead"] == 1
    x, v = s.state_at_time()
    d = x[0] - beads[0]
    assert abs(np.linalg.norm(d) - 1.5) < 1e-12  # contact to round-off
    n = d / np.linalg.norm(d)
    # velocity just before: v_before = v_free(t) computed from the incoming free flight
    t = s.time
    v_in = np.array([0.2, 0.0, 0.0]) + t * np.array([math.sin(0.4), 0.0, -math.cos(0.4)])
    assert v_in @ n < 0
    assert abs(v[0] @ n + 0.7 * (v_in @ n)) < 1e-11
    np.testing.assert_allclose(v[0] - (v[0] @ n) * n, v_in - (v_in @ n) * n, atol=1e-11)
    # the contact is the *first* root: no earlier overlap along the parabola
    ts = np.linspace(0, t - dt, 20001)
    p = (
        np.array([3.0 + offset, 3.1, 2.2])[None]
        + np.outer(ts, [0.2, 0, 0])
        + 0.5 * np.outer(ts**2, [math.sin(0.4), 0, -math.cos(0.4)])
    )
    assert np.min(np.linalg.norm(p - beads[0], axis=1)) > 1.5 - 1e-12


def test_plane_crossing_return_trip_is_not_lost():
    # regression: leaving a level (D ~ 0, moving away, accelerated back) must give the
    # return time -2v/a, not inf from the cancellation in v + sqrt(v^2 + 2aD)
    for D in (0.0, 1e-18, 1e-12, 1e-6):
        t = K._exit_up(D, -3.3, 0.9063)
        assert t == pytest.approx((math.sqrt(3.3**2 + 2 * 0.9063 * D) + 3.3) / 0.9063, rel=1e-14)
    assert K._exit_up(1.0, 2.0, 0.0) == pytest.approx(0.5, rel=1e-15)
    assert K._exit_up(1.0, -2.0, 0.0) == math.inf
    assert K._exit_up(1.0, 1.0, -1.0) == math.inf  # turns before reaching the level


def test_bead_time_matches_bruteforce_first_root():
    """Parabola-sphere contact: the kernel's root equals the first sign change of f found by
    dense sampling + brentq on random cases, including grazing ones (never an earlier root)."""
    rng = np.random.default_rng(7)
    a = np.array([math.sin(0.44), 0.0, -math.cos(0.44)])
    n_hit = 0
    for _ in range(2000):
        d = rng.uniform(-2.5, 2.5, 3)
        if np.linalg.norm(d) <= 1.5:
            continue
        v = rng.normal(0, 1.5, 3)
        tau = rng.uniform(0.05, 3.0)
        got = K._bead_time(*d, *v, *a, 1.5, tau)

        def f(t, d=d, v=v):
            p = d + v * t + 0.5 * a * t * t
            return p @ p - 2.25

        ts = np.linspace(0, tau, 4001)
        ps = d + np.outer(ts, v) + 0.5 * np.outer(ts * ts, a)
        fs = np.einsum("ij,ij->i", ps, ps) - 2.25
        neg = np.flatnonzero(fs <= 0)
        if len(neg) == 0:
            # no sampled overlap: only a grazing dip thinner than the grid could exist
            if math.isfinite(got):
                assert f(got + 1e-9) <= 1e-6
            continue
        k = neg[0]
        want = brentq(f, ts[k - 1], ts[k], xtol=1e-15)
        assert got == pytest.approx(want, abs=1e-10)
        assert f(got) >= -1e-12  # returned on the no-overlap side
        n_hit += 1
    assert n_hit > 150  # the random cases did exercise contacts


# --------------------------------------------------------------------------- NumPy reference
def reference_edmd(pos, vel, sigma, L, n_coll):
    """Slow obvious O(N^2)-per-event elastic EDMD (equal masses), periodic cube."""
    pos = pos.copy()
    vel = vel.copy()
    t = 0.0
    n = len(pos)
    for _ in range(n_coll):
        best = (math.inf, -1, -1)
        for i in range(n):
            for j in range(i + 1, n):
                dr = pos[i] - pos[j]
                dr -= L * np.round(dr / L)
                dv = vel[i] - vel[j]
                b = dr @ dv
                if b >= 0:
                    continue
                c = dr @ dr - sigma**2
                disc = b * b - (dv @ dv) * c
                if disc < 0:
                    continue
                tt = c / (-b + math.sqrt(disc))
                if tt < best[0]:
                    best = (tt, i, j)
        tt, i, j = best
        pos += vel * tt
        t += tt
        dr = pos[i] - pos[j]
        dr -= L * np.round(dr / L)
        nrm = dr / np.linalg.norm(dr)
        vn = (vel[i] - vel[j]) @ nrm
        vel[i] -= vn * nrm
        vel[j] += vn * nrm
    return np.mod(pos, L), vel, t


def test_against_numpy_reference():
    s = EDMDSystem.random_box(40, 0.3, seed=11)
    p0, v0 = s.state_at_time()
    L = s.box[0, 1]
    pr, vr, tr = reference_edmd(p0, v0, 2.0, L, 40)
    s.run(n_events=40)
    p, v = s.state_at_time()
    # same sequence of collisions: same time and state to round-off amplified by 40 events
    assert s.time == pytest.approx(tr, rel=1e-9)
    dp = (p - pr + 0.5 * L) % L - 0.5 * L
    assert np.max(np.abs(dp)) < 1e-8
    assert np.max(np.abs(v - vr)) < 1e-8


# --------------------------------------------------------------------------- elastic box
def test_elastic_energy_and_momentum_conservation():
    s = EDMDSystem.random_box(500, 0.5, seed=3)
    e0 = s.kinetic_energy()
    p0 = s.momentum()
    s.run(n_events=300_000)
    # exact collisions: only round-off drifts the energy (1e-10 relative, issue 4)
    assert abs(s.kinetic_energy() / e0 - 1.0) < 1e-10
    np.testing.assert_allclose(s.momentum(), p0, atol=1e-10)
    rep = s.overlap_report()
    assert rep["n_overlaps"] == 0 and rep["max_relative_overlap"] < 1e-9
    assert s.event_counts()["overlap_executions"] == 0


def _eos_run(density, n, seed, n_equil, n_blocks, per_block):
    s = EDMDSystem.random_box(n, density, seed=seed)
    s.run(n_events=n_equil)
    T = 2.0 * s.kinetic_energy() / (3.0 * n)  # zero momentum: T = 2E/(3N), constant
    nd = n / s.volume()
    Z, W = [], []
    for _ in range(n_blocks):
        s.reset_stats()
        s.run(n_events=per_block)
        Z.append(s.collision_pressure(T) / (nd * T))
        W.append(2.0 * s.event_counts()["pair"] / (n * (s.time - s.t_stats)))
    Z, W = np.array(Z), np.array(W)
    se = lambda x: x.std(ddof=1) / math.sqrt(len(x))  # noqa: E731
    nu = math.pi / 6 * density
    return (
        Z.mean(),
        se(Z),
        carnahan_starling_z(nu),
        W.mean(),
        se(W),
        enskog_collision_rate(nd, 2.0, T, nu=nu),
    )


@pytest.mark.parametrize("density", [0.5, 0.75])
def test_pressure_and_collision_rate_vs_carnahan_starling_enskog(density):
    z, z_se, z_cs, w, w_se, w_e = _eos_run(density, 500, 5, 100_000, 10, 40_000)
    # tolerance: 3 standard errors of the block means, plus 1 % for CS's own error at
    # nu <= 0.39 (< 0.5 %, Kolafa et al.) and the O(1/N) finite-size shift for N = 500
    assert abs(z - z_cs) < 3 * z_se + 0.01 * z_cs, (z, z_se, z_cs)
    # Enskog rate with the CS contact value: same accuracy as the pressure, since
    # Z - 1 = (omega / omega_E)(Z_CS - 1) exactly for elastic spheres
    assert abs(w - w_e) < 3 * w_se + 0.015 * w_e, (w, w_se, w_e)


@pytest.mark.slow
@pytest.mark.parametrize("density", [0.5, 0.75])
def test_pressure_vs_carnahan_starling_long(density):
    """N = 2000, 2e6 production collisions. Measured (2 cores, shared): see the report."""
    z, z_se, z_cs, w, w_se, w_e = _eos_run(density, 2000, 8, 400_000, 20, 100_000)
    assert abs(z - z_cs) < 3 * z_se + 0.005 * z_cs, (z, z_se, z_cs)
    assert abs(w - w_e) < 3 * w_se + 0.01 * w_e, (w, w_se, w_e)
    # the more accurate Kolafa equation of state, within the run's error bar alone (plus
    # 0.05 % for the O(1/N) shift of a 2000-sphere NVE box)
    z_k = kolafa_z(math.pi / 6 * density)
    assert abs(z - z_k) < 3 * z_se + 5e-4 * z_k, (z, z_se, z_k)


def test_kolafa_lies_above_carnahan_starling_by_the_known_amount():
    # Z_K - Z_CS = nu^3 (1 - 2 nu) / (3 (1 - nu)^3): 0.22 % at rho sigma^3 = 0.5, 0.29 % at 0.75
    for density, rel in ((0.5, 0.0022), (0.75, 0.0029)):
        nu = math.pi / 6 * density
        assert kolafa_z(nu) / carnahan_starling_z(nu) - 1 == pytest.approx(rel, abs=1e-4)
        assert kolafa_z(nu) - carnahan_starling_z(nu) == pytest.approx(
            nu**3 * (1 - 2 * nu) / (3 * (1 - nu) ** 3), rel=1e-12
        )


@pytest.mark.slow
def test_elastic_energy_conservation_1e7_events():
    s = EDMDSystem.random_box(1000, 0.5, seed=4)
    e0 = s.kinetic_energy()
    s.run(n_events=10_000_000)
    assert abs(s.kinetic_energy() / e0 - 1.0) < 1e-10
    assert s.overlap_report()["n_overlaps"] == 0


# --------------------------------------------------------------------------- cooling
def test_homogeneous_cooling_follows_haff():
    e = 0.9
    nu = 0.05
    s = EDMDSystem.random_box(4000, nu * 6 / math.pi, seed=2, restitution=1.0)
    # melt the lattice start elastically first: a lattice has no pairs near contact, and its
    # collision rate (hence cooling) would lag the Enskog value at the start
    s.run(n_events=10 * s.n)
    s.set_restitution(e)
    s.reset_stats()
    t0 = s.time
    T0 = s.temperature()
    ke0 = s.kinetic_energy()
    n = s.n / s.volume()
    w0 = enskog_collision_rate(n, 2.0, T0, nu=nu)
    tau = 6.0 / ((1 - e * e) * w0)
    ts = np.array([0.25, 0.5, 1.0]) * tau
    Ts = []
    for t in ts:
        s.run(t_stop=t0 + t)
        Ts.append(s.temperature())
    Ts = np.array(Ts)
    # energy balance: the kinetic energy lost equals the dissipation booked at collisions
    assert abs(ke0 - s.kinetic_energy() - s.fstats[K.F_ELOSS]) < 1e-9 * ke0
    # Haff's law with the Enskog rate. Tolerance 2 %: seed-to-seed scatter of T at N = 4000
    # is ~0.5 %, the Sonine (a2) correction to the cooling rate at e = 0.9 is 0.3 %, and
    # velocity correlations slow the cooling by ~1 % at nu = 0.05 by t = tau (measured:
    # +0.3 to +0.9 % at nu = 0.05, growing to +2 % at nu = 0.1 and 2 tau, before clustering)
    np.testing.assert_allclose(Ts, haff_temperature(ts, T0, w0, e), rtol=0.02)
    assert Ts[-1] < T0 / 3.5  # the cooling is far from trivial (Haff: T0/4 at t = tau)


# --------------------------------------------------------------------------- chute
def _chute(seed=3, layout="square", **kw):
    args = dict(
        n1=150,
        n2=150,
        radius_ratio=1.0,
        density_ratio=0.5,
        restitution=0.9,
        restitution_base=0.9,
        beta_deg=25.0,
        box_width=20.0,
        base_bead_radius=0.5,
        base_layout=layout,
        lid_height=None,
        seed=seed,
    )
    args.update(kw)
    return chute_system(**args)


@pytest.mark.parametrize("layout", ["square", "hex", "random"])
def test_chute_no_overlap_nothing_below_base(layout):
    s = _chute(layout=layout, base_jitter=0.3)
    s.run(n_events=60_000)
    rep = s.overlap_report()
    assert rep["n_overlaps"] == 0, rep
    assert rep["max_relative_overlap"] < 1e-9
    assert rep["min_floor_gap"] >= -1e-12
    pos, _ = s.state_at_time()
    # every particle stays above the base beads' top surface region (above the floor)
    assert np.all(pos[:, 2] >= s.floor_z + s.radius - 1e-12)
    c = s.event_counts()
    assert c["bead"] > 1000 and c["pair"] > 10_000  # the flow did touch the base
    assert c["overlap_executions"] == 0


@pytest.mark.slow
def test_chute_no_overlap_1e7_events():
    """10^7 collisions of the steady 600-particle chute (beta = 12 deg, square base of
    spacing 1.5 bead diameters; at 25 deg the flow runs away and 10^7 collisions would take
    thousands of time units of ever faster flow). Checked every 10^6 collisions."""
    s = _chute(n1=300, n2=300, box_width=30.0, beta_deg=12.0, base_spacing=1.5)
    for _ in range(10):
        s.run(n_events=1_000_000)
        rep = s.overlap_report()
        assert rep["n_overlaps"] == 0 and rep["min_floor_gap"] >= -1e-12, rep
        pos, _ = s.state_at_time()
        assert np.all(pos[:, 2] >= s.floor_z + s.radius - 1e-12)
    assert s.n_collisions >= 10_000_000
    assert s.event_counts()["overlap_executions"] == 0


def test_inelastic_collapse_guard_on_floor():
    # a sphere bouncing on the floor with e = 0.5 would bounce infinitely often before
    # t_inf = t1 (1+e)/(1-e) (geometric series); the TC rule makes the late bounces elastic
    s = EDMDSystem(
        np.array([[2.0, 2.0, 2.0]]),
        np.zeros((1, 3)),
        np.ones(1),
        np.ones(1),
        np.zeros(1, dtype=np.int64),
        np.array([[0.0, 6.0], [0.0, 6.0], [0.0, 20.0]]),
        periodic=(True, True, False),
        gravity=(0.0, 0.0, -1.0),
        restitution_base=0.5,
        floor_z=0.0,
        tc=1e-4,
    )
    s.run(t_stop=20.0)
    c = s.event_counts()
    assert c["tc_elastic"] > 0
    # after the guard engages the flight time is ~t_c: about (20 - t_inf)/t_c bounces
    assert c["floor"] < 3e5
    pos, _ = s.state_at_time()
    assert pos[0, 2] >= 1.0 - 1e-12


def test_make_base_layouts():
    rng = np.random.default_rng(0)
    for layout in ("square", "hex", "random"):
        b = make_base(layout, 30.0, 0.5, rng, jitter=0.2)
        d = b[:, None, :2] - b[None, :, :2]
        d -= 30.0 * np.round(d / 30.0)
        r = np.sqrt((d**2).sum(-1)) + np.eye(len(b)) * 9
        assert r.min() >= 1.0 - 1e-9  # beads never overlap in the plane
        assert np.all(np.abs(b[:, 2]) <= 0.1 + 1e-12)  # jitter 0.2 r_b
        frac = len(b) * math.pi * 0.25 / 900
        # area fractions: square pi/4, hex ~0.9 (pi/(2 sqrt 3) on a periodic grid),
        # random sequential addition ~0.547 at saturation
        lo, hi = {"square": (0.78, 0.79), "hex": (0.85, 0.91), "random": (0.50, 0.56)}[layout]
        assert lo <= frac <= hi, (layout, frac)
