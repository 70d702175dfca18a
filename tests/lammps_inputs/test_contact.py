"""Contact-model helpers against the numbers of docs/theory.md §8 (no LAMMPS run)."""

import math

import pytest

from lammps_inputs import contact


def test_hooke_damping_gives_restitution():
    # docs/theory.md §8.1: eta_n = sqrt(4 m k / (1 + (pi/ln e)^2)); the damped oscillator then has
    # e = exp(-pi zeta / sqrt(1 - zeta^2)) with zeta = eta / (2 sqrt(m k)) (exact identity)
    k, e, m = 1.0e4, 0.7, 0.5
    eta = contact.hooke_damping(k, e, m)
    zeta = eta / (2.0 * math.sqrt(m * k))
    assert math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)) == pytest.approx(e, rel=1e-12)


def test_hooke_contact_time_value():
    # docs/theory.md §8.1: sqrt(pi^2 + ln^2 e) sqrt(m_eff/k) = 0.0224 for m_eff = 1/2, k = 1e4
    assert contact.hooke_contact_time(1.0e4, 0.7, 0.5) == pytest.approx(0.0224, abs=5e-5)
    # docs/theory.md §8.1: t_c >= 0.0079 for the smallest pair (R = 0.5 small-small, m_eff = 1/16)
    assert contact.hooke_contact_time(1.0e4, 0.7, 1.0 / 16.0) == pytest.approx(0.0079, abs=5e-5)


@pytest.mark.parametrize(("limit", "gamma"), [(False, 0.3181), (True, 0.3309)])
def test_hertz_calibration_constant(limit, gamma):
    # docs/theory.md §8.2: e = 0.7 at Gamma = 0.3181 (0.3309 with limit_damping); 4 digits quoted
    e, _ = contact.hertz_collision(gamma, limit_damping=limit)
    assert e == pytest.approx(0.700, abs=2e-4)


def test_hertz_restitution_depends_on_speed():
    # docs/theory.md §8.2 [V]: calibrated to 0.7 at v*, e = 0.732 at v*/2 and 0.665 at 2v*
    k, m, r, v = 1.0e5, 0.5, 0.25, 1.0
    g = contact.hertz_gamma_n(k, 0.7, m, r, v)
    e = contact.hertz_restitution(k, g, m, r, [0.5 * v, v, 2.0 * v])
    assert e == pytest.approx([0.732, 0.700, 0.665], abs=1e-3)  # 3 digits quoted
    # elastic limit: energy conservation gives x_max = (5/4)^{2/5} and the duration
    # 2 x_max int_0^1 du / sqrt(1 - u^{5/2}) = 2 x_max Gamma(2/5) sqrt(pi) / (5/2 Gamma(9/10))
    s_c = 2.0 * 1.25**0.4 * math.gamma(0.4) * math.sqrt(math.pi) / (2.5 * math.gamma(0.9))
    assert contact.hertz_collision(1e-12)[1] == pytest.approx(s_c, rel=1e-6)  # ODE tolerance


def test_hertz_tangent_stiffness_match():
    # dF/d(delta) of F = K sqrt(R) delta^{3/2} at delta* equals the Hooke stiffness
    kh, r, d = 1.0e4, 0.25, 1.0e-3
    kn = contact.hertz_stiffness_matching_hooke(kh, r, d)
    h = 1e-9
    f = lambda x: kn * math.sqrt(r) * x**1.5  # noqa: E731
    assert (f(d + h) - f(d - h)) / (2 * h) == pytest.approx(kh, rel=1e-5)


def test_timestep_check():
    t_c = contact.hooke_contact_time(1.0e4, 0.7, 0.25)
    assert contact.check_timestep(t_c / 50, t_c) == pytest.approx(50.0)
    assert contact.check_timestep(t_c / 80, t_c) == pytest.approx(80.0)
    with pytest.raises(ValueError, match="too large"):
        contact.check_timestep(t_c / 49, t_c)


def test_pair_table_frozen_partner_and_minimum():
    # density case rho = 0.5: the light-light pair (m_eff = 1/4) has the shortest contact;
    # against the frozen base m_eff is the mobile mass (docs/theory.md §11)
    pairs = {
        p.name: p
        for p in contact.pair_table(
            "hooke", k_n=1e4, e=0.7, diameters=(1.0, 1.0, 1.0), masses=(1.0, 0.5, 1.0)
        )
    }
    assert pairs["1-base"].m_eff == 1.0
    assert pairs["2-2"].m_eff == 0.25
    assert min(pairs.values(), key=lambda p: p.contact_time).name == "2-2"


def test_unit_table():
    # docs/theory.md §0: z = 2z/d, T = 2T/(m1 g d), n = n d^3/8
    assert contact.lj_to_theory("length", 3.0) == 6.0
    assert contact.lj_to_theory("temperature", 0.01) == pytest.approx(0.02)
    assert contact.lj_to_theory("number_density", 0.8) == pytest.approx(0.1)
    # a sphere of diameter 1 has radius 1 in R1 units... its volume fraction is invariant:
    nu_lj = 0.8 * math.pi / 6.0
    nu_th = contact.lj_to_theory("number_density", 0.8) * 4.0 * math.pi / 3.0
    assert nu_th == pytest.approx(nu_lj)
    assert contact.stiffness_from_theory(1.0e4) == 2.0e4  # docs/theory.md §8.1
    assert contact.sphere_density(1.0, 1.0) == pytest.approx(6.0 / math.pi)
    with pytest.raises(KeyError):
        contact.lj_to_theory("colour", 1.0)


def test_limited_hooke_restitution_closed_form_against_ode():
    # integrate m x'' = -k x - eta x' until the total force k x + eta x' first vanishes
    # (limit_damping); e = -x'/v there must equal exp(-s (pi - 2 atan s)), s = -ln e_c / pi
    from scipy.integrate import solve_ivp

    k, m, e_c = 1.0e4, 0.5, 0.7
    eta = contact.hooke_damping(k, e_c, m)

    def force_zero(_t, y):
        return k * y[0] + eta * y[1]

    force_zero.terminal, force_zero.direction = True, -1
    sol = solve_ivp(
        lambda _t, y: [y[1], -(k * y[0] + eta * y[1]) / m],
        (1e-9, 1.0),
        [1e-9, 1.0],
        events=force_zero,
        rtol=1e-11,
        atol=1e-14,
    )
    assert -sol.y_events[0][0][1] == pytest.approx(contact.hooke_limited_restitution(e_c), rel=1e-7)
    assert sol.t_events[0][0] == pytest.approx(
        contact.hooke_force_duration(k, e_c, m, limit_damping=True), rel=1e-6
    )
    # the inverse realises the target and lies below it
    c = contact.hooke_coefficient(0.7, limit_damping=True)
    assert contact.hooke_limited_restitution(c) == pytest.approx(0.7, rel=1e-12)
    assert c < 0.7
    assert contact.hooke_coefficient(0.7, limit_damping=False) == 0.7
