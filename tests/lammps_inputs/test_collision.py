"""Two-sphere head-on collisions through the rendered ``collision.in.j2``.

See docs/theory.md §8, §11.
"""

import pytest

from lammps_inputs import contact
from lammps_inputs.cases import collision_params, read_collision_trace
from lammps_inputs.render import render_input
from lammps_inputs.run import run_lammps


def collide(tmp_path, **kw):
    p = collision_params(log_file="log.lammps", trace_file="trace.txt", **kw)
    render_input("collision.in.j2", p, tmp_path / "in.collision")
    run_lammps(tmp_path / "in.collision", tmp_path / "log.lammps", workdir=tmp_path)
    return p, read_collision_trace(
        tmp_path / "trace.txt", (p["diameter_1"], p["diameter_2"]), p["dt"]
    )


# pairs of the chute cases: equal spheres, a light partner (rho = 0.5), the smallest pair of
# the size cases (R = 0.5, m = 1/8) and a frozen base bead (m_eff = mobile mass)
PAIRS = {
    "1-1": dict(diameters=(1.0, 1.0), masses=(1.0, 1.0)),
    "1-2 light": dict(diameters=(1.0, 1.0), masses=(1.0, 0.5)),
    "2-2 small": dict(diameters=(0.5, 0.5), masses=(0.125, 0.125)),
    "1-base frozen": dict(diameters=(1.0, 1.0), masses=(1.0, 1.0), frozen_2=True),
}


# Contact starts at some phase within a timestep; that phase moves the realised e by up to
# +-0.53 % x (100 / steps per contact) (measured: most phases give 0.697, a few 0.707 at t_c/50;
# the spread is 0.53 % at t_c/100), so each case runs four phases evenly spread over a step.
PHASES = (0.0, 0.25, 0.5, 0.75)


@pytest.mark.parametrize("pair", list(PAIRS))
@pytest.mark.parametrize("speed", [0.1, 3.0])
def test_hooke_restitution_and_contact_time(tmp_path, pair, speed):
    kw = PAIRS[pair]
    m_eff = contact.effective_mass(kw["masses"][0], None if kw.get("frozen_2") else kw["masses"][1])
    t_c = contact.hooke_contact_time(1.0e4, 0.7, m_eff)
    es = []
    for phase in PHASES:
        _, res = collide(tmp_path, speed=speed, model="hooke", k_n=1.0e4, e=0.7, phase=phase, **kw)
        es.append(res["e"])
        # contact ends interpolated between steps: the error is a fraction of dt = t_c/50 (2 %)
        assert res["contact_time"] == pytest.approx(t_c, rel=0.01)
    # issue 5: the configured e within 0.5 % at the chute's dt = t_c/50, phase-averaged; a
    # single collision within 1.2 % (the phase effect above)
    assert sum(es) / len(es) == pytest.approx(0.7, rel=5e-3)
    assert es == pytest.approx([0.7] * len(es), rel=0.012)


@pytest.mark.parametrize("pair", ["2-2 small", "1-base frozen"])
def test_hooke_restitution_every_phase_at_fine_dt(tmp_path, pair):
    # with dt = t_c/120 every single collision is within 0.5 % of e (0.53 % x 100/120 = 0.44 %)
    for phase in PHASES:
        _, res = collide(
            tmp_path,
            speed=1.0,
            model="hooke",
            k_n=1.0e4,
            e=0.7,
            phase=phase,
            steps_per_contact=120,
            **PAIRS[pair],
        )
        assert res["e"] == pytest.approx(0.7, rel=5e-3)


def test_hertz_restitution_curve(tmp_path):
    # gran/hertz/history calibrated to e = 0.7 at v* = 1 (pair 1-1) follows the e(v) of the
    # dimensionless Hertz ODE (docs/theory.md §8.2); 1 % covers the dt = t_c/50 discretisation
    k, m_eff, r_eff = 1.0e5, 0.5, 0.25
    g = contact.hertz_gamma_n(k, 0.7, m_eff, r_eff, 1.0)
    for v in (0.3, 1.0, 3.0):
        _, res = collide(tmp_path, speed=v, model="hertz", k_n=k, gamma_n=g, limit_damping=False)
        expected = contact.hertz_restitution(k, g, m_eff, r_eff, v)
        assert res["e"] == pytest.approx(expected, rel=0.01)
        assert res["contact_time"] == pytest.approx(
            contact.hertz_contact_time(k, g, m_eff, r_eff, v), rel=0.02
        )
    # and e really depends on speed (docs/theory.md §11: 0.80 -> 0.64 for v = 0.1 -> 3)
    assert contact.hertz_restitution(k, g, m_eff, r_eff, 0.3) > 0.75


@pytest.mark.parametrize("pair", ["1-1", "2-2 small"])
def test_limit_damping_raises_e_as_the_clipped_oscillator(tmp_path, pair):
    # limit_damping with the coefficient 0.7 itself: the force pulse ends where the dashpot
    # would pull, and e rises to exp(-s (pi - 2 atan s)) = 0.7182 (docs/theory.md §8.1); the
    # calibrated coefficient 0.6792 brings it back to 0.7. Phase-averaged at dt = t_c/50.
    for e_coeff, expected in ((0.7, contact.hooke_limited_restitution(0.7)), (None, 0.7)):
        es = []
        for phase in PHASES:
            p, res = collide(
                tmp_path,
                speed=1.0,
                model="hooke",
                e=0.7,
                e_coeff=e_coeff,
                limit_damping=True,
                phase=phase,
                **PAIRS[pair],
            )
            es.append(res["e"])
        assert sum(es) / len(es) == pytest.approx(expected, rel=5e-3)
    assert contact.hooke_limited_restitution(0.7) == pytest.approx(0.7182, abs=1e-4)
    assert p["e_coeff"] == pytest.approx(0.6792, abs=1e-4)


def test_without_limit_damping_e_is_the_coefficient(tmp_path):
    es = [
        collide(tmp_path, speed=1.0, e=0.7, limit_damping=False, phase=ph)[1]["e"] for ph in PHASES
    ]
    assert sum(es) / len(es) == pytest.approx(0.7, rel=5e-3)
