"""Tests of the homogeneous cooling state measured by EDMD (hardspheres.hcs) against the
Maxwellian-approximation theory of Garzó & Dufty (1999) (theory.ghd).

Units R1 = m1 = g = 1. The fast tests run 10 independent seeds per state (about 25 s in all on
a shared 2-core machine); the ``slow`` one repeats them at the settings of docs/hcs.md (50
seeds per state), whose measured numbers are the table there.

Model tolerances (set from the literature, not from these runs)
---------------------------------------------------------------
Every comparison allows 3 standard errors of the measurement plus a model tolerance for what
the theory leaves out:

* ``T1/T2``, 3 %: the Maxwellian (leading Sonine) approximation against DSMC solutions of the
  kinetic equation for the HCS of mixtures (Montanero & Garzó, Granular Matter 4, 17 (2002)),
  and Enskog theory against MD of HCS mixtures (Dahl, Hrenya, Garzó & Dufty, Phys. Rev. E 66,
  041301 (2002)), agree to a few per cent at low density and moderate dissipation, the
  disagreement growing with density, inelasticity and mass disparity; theory/ghd.py quotes "a
  few per cent in T1/T2 for e >~ 0.7". 3 % is taken for ν <= 0.15, e >= 0.7, m1/m2 <= 8.
* ``ζ*`` of a single species at e = 0.9, ν = 0.1, 3 %: the Sonine correction
  :math:`\\zeta = \\zeta_0(1 + 3a_2/16)` is -0.3 % (a2 = -0.015 at e = 0.9; van Noije & Ernst,
  Granular Matter 1, 57 (1998)); the Carnahan-Starling contact value is exact to < 0.1 % at
  ν = 0.1; pre-collisional velocity correlations, which Enskog neglects, lower the collision
  rate and the mean energy lost per collision in the HCS (Soto, Piasecki & Mareschal, Phys.
  Rev. E 64, 031306 (2001), hard disks), by 1-2 % at ν ≈ 0.05-0.1 and e = 0.9 in the project's
  own Haff test (tests/hardspheres/test_edmd.py: +0.3 to +2 % slower cooling).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hardspheres.edmd import enskog_collision_rate, haff_temperature
from hardspheres.hcs import (
    DEFAULT_STATES,
    PRECISE_SETTINGS,
    HCSState,
    binary_periodic_system,
    measure_cooling,
    table_markdown,
    temperature_ratio_table,
)
from theory.ghd import homogeneous_cooling_state

RATIO_TOL = 0.03  # model tolerance on T1/T2, relative (module docstring)
ZETA_TOL = 0.03  # model tolerance on the monodisperse cooling rate, relative
FAST = dict(collisions_per_particle=80.0, samples=160, discard_fraction=0.25, melt=10.0)
FAST_SEEDS = range(10)
PRECISE_SEED = 2026  # docs/hcs.md

MONO, *BINARY = DEFAULT_STATES


def _theory(state: HCSState):
    return homogeneous_cooling_state(
        np.array(state.number_densities()), np.array(state.radii), np.array(state.masses),
        state.restitution, T=1.0,
    )  # fmt: skip


@pytest.fixture(scope="module")
def fast_ensembles():
    """One ensemble per default state (computed once for the module)."""
    return {st.name: st.ensemble(FAST_SEEDS, **FAST) for st in DEFAULT_STATES}


# --------------------------------------------------------------------------- the start
def test_start_is_a_valid_equilibrium_fluid():
    s = binary_periodic_system(300, 0.4, 0.2, (1.0, 0.5), (1.0, 0.125), 0.8, seed=5, melt=0.0)
    n1 = int(round(0.4 * 300))
    assert s.n == 300 and int(np.sum(s.species == 0)) == n1
    assert s.overlap_report()["n_overlaps"] == 0
    np.testing.assert_allclose(s.momentum(), 0.0, atol=1e-10)
    for sp in (0, 1):  # each species exactly at the temperature
        sel = s.species == sp
        v = s.vel[sel]
        assert np.sum(s.mass[sel, None] * v * v) / (3 * sel.sum()) == pytest.approx(1.0)
    # the box has the requested volume fraction
    nu = 4 / 3 * math.pi * np.sum(s.radius**3) / s.volume()
    assert nu == pytest.approx(0.2, rel=1e-12)
    np.testing.assert_array_equal(s.epp, np.full((2, 2), 0.8))
    # the elastic melt keeps T (energy conserved) and the restitution is restored after it
    m = binary_periodic_system(300, 0.4, 0.2, (1.0, 0.5), (1.0, 0.125), 0.8, seed=5, melt=5.0)
    assert m.temperature() == pytest.approx(1.0, rel=1e-9)
    assert m.overlap_report()["n_overlaps"] == 0
    np.testing.assert_array_equal(m.epp, np.full((2, 2), 0.8))


def test_invalid_inputs_are_rejected():
    with pytest.raises(ValueError):
        binary_periodic_system(100, 0.5, 0.5, (1.0, 1.0), (1.0, 1.0), 0.9, seed=1)
    with pytest.raises(ValueError):
        binary_periodic_system(100, 0.01, 0.1, (1.0, 1.0), (1.0, 1.0), 0.9, seed=1)  # N1 = 1
    with pytest.raises(ValueError):
        binary_periodic_system(100, 1.5, 0.1, (1.0, 1.0), (1.0, 1.0), 0.9, seed=1)
    s = binary_periodic_system(100, 0.5, 0.1, (1.0, 1.0), (1.0, 1.0), 0.9, seed=1, melt=0)
    with pytest.raises(ValueError):
        measure_cooling(s, 10, 4)
    with pytest.raises(ValueError):
        measure_cooling(s, 10, 20, discard_fraction=1.0)


def test_seed_is_recorded_and_reproducible():
    def run(seed):
        s = binary_periodic_system(200, 0.5, 0.1, (1.0, 0.7), (1.0, 0.35), 0.8, seed=seed)
        return measure_cooling(s, 20, 40, seed=seed)

    a, b, c = run(7), run(7), run(8)
    assert a.seed == b.seed == 7 and c.seed == 8
    np.testing.assert_array_equal(a.temperatures, b.temperatures)
    np.testing.assert_array_equal(a.time, b.time)
    assert a.ratio == b.ratio and a.cooling_rate == b.cooling_rate
    assert not np.array_equal(a.temperatures, c.temperatures)
    ens = HCSState("x", 0.8, 2.0, 1.0, 0.1, 0.5, 200).ensemble([3, 4], **FAST)
    assert ens.seeds == (3, 4) and tuple(r.seed for r in ens.runs) == (3, 4)
    table = temperature_ratio_table(
        [HCSState("x", 0.8, 2.0, 1.0, 0.1, 0.5, 200)], seed=11, n_runs=2,
        collisions_per_particle=20, samples=40,
    )  # fmt: skip
    assert table["seeds"].tolist() == ["11-12"]
    assert np.isnan(table["ratio_pred"]).all()  # no theory passed


def test_measured_series_are_consistent():
    s = binary_periodic_system(400, 0.5, 0.1, (1.0, 0.7), (1.0, 0.35), 0.8, seed=2)
    r = measure_cooling(s, 40, 80, seed=2)
    assert r.collisions[-1] == pytest.approx(40.0, rel=0.01)
    assert np.all(np.diff(r.time) > 0) and np.all(np.diff(r.temperature) < 0)
    # species counts add up: x1 c1 + x2 c2 = c
    x = np.array(r.n_particles) / 400
    np.testing.assert_allclose(r.species_collisions @ x, r.collisions, rtol=1e-12)
    np.testing.assert_allclose(r.temperatures @ x, r.temperature, rtol=1e-12)
    assert r.first_sample == math.ceil(0.25 * 81)
    assert r.ratio_flow_shift == pytest.approx(r.ratio_global - r.ratio)


# --------------------------------------------------------------------------- monodisperse
def _check_mono(ens):
    pred = _theory(MONO)
    zeta0 = float(pred.cooling_rate)
    # Haff's law (hardspheres.edmd.haff_temperature with the Enskog rate) is the same rate:
    # T(t) = T0/(1 + zeta0 sqrt(T0) t/2)^2, so 2 (T^-1/2 - T0^-1/2)/t = zeta0 at any t, T0
    n = sum(MONO.number_densities())
    T0, t = 0.7, 3.0
    w0 = enskog_collision_rate(n, 2.0, T0, nu=MONO.volume_fraction)
    zeta_haff = 2.0 * (haff_temperature(t, T0, w0, MONO.restitution) ** -0.5 - T0**-0.5) / t
    assert zeta_haff == pytest.approx(zeta0, rel=1e-9)
    assert float(pred.ratio) == pytest.approx(1.0, abs=1e-12)
    assert abs(ens.cooling_rate - zeta0) < 3 * ens.cooling_rate_se + ZETA_TOL * zeta0, (
        ens.cooling_rate,
        ens.cooling_rate_se,
        zeta0,
    )
    # identical species: no non-equipartition beyond the error bar, local or global
    assert abs(ens.ratio - 1.0) < 3 * ens.ratio_se, (ens.ratio, ens.ratio_se)
    assert abs(ens.ratio_global - 1.0) < 3 * ens.ratio_global_se
    assert ens.flow_fraction < 0.05 and ens.flow_excess < 2.0


def _check_binary(state, ens):
    pred = float(_theory(state).ratio)
    allowed = 3 * ens.ratio_se + RATIO_TOL * pred
    assert abs(ens.ratio - pred) < allowed, (state.name, ens.ratio, ens.ratio_se, pred)
    # the state discriminates: equipartition fails the same test
    assert abs(ens.ratio - 1.0) > allowed and abs(pred - 1.0) > allowed
    # homogeneous: the collective flow holds under 5 % of the kinetic energy, and the
    # correction it makes to the ratio is a small one
    assert ens.flow_fraction < 0.05 and ens.flow_excess < 2.0
    assert abs(ens.ratio_global - ens.ratio) < 0.025 * ens.ratio


def test_monodisperse_cooling_rate_is_haffs(fast_ensembles):
    _check_mono(fast_ensembles[MONO.name])


@pytest.mark.parametrize("state", BINARY, ids=[s.name for s in BINARY])
def test_binary_temperature_ratio_matches_theory(state, fast_ensembles):
    _check_binary(state, fast_ensembles[state.name])


# --------------------------------------------------------------------------- precise (docs)
@pytest.mark.slow
def test_precise_table_matches_theory():
    """The table of docs/hcs.md (50 seeds per state; about 2 min on one core)."""
    table = temperature_ratio_table(
        DEFAULT_STATES, seed=PRECISE_SEED, theory=homogeneous_cooling_state, **PRECISE_SETTINGS
    )
    print(table_markdown(table))
    assert len(table) == len(DEFAULT_STATES)
    for st, row in zip(DEFAULT_STATES, table.to_dict("records"), strict=True):
        assert row["ratio_pred"] == pytest.approx(float(_theory(st).ratio))
        if st is MONO:
            z0 = row["zeta_pred"]
            assert abs(row["zeta"] - z0) < 3 * row["zeta_se"] + ZETA_TOL * z0
            assert abs(row["ratio"] - 1.0) < 3 * row["ratio_se"]
        else:
            allowed = 3 * row["ratio_se"] + RATIO_TOL * row["ratio_pred"]
            assert abs(row["ratio"] - row["ratio_pred"]) < allowed, row
            assert abs(row["ratio"] - 1.0) > allowed
        assert row["flow_fraction"] < 0.05 and row["flow_excess"] < 2.0
