"""Tests of theory.transport: revised-Enskog first-Sonine coefficients (docs/theory.md §3.2-3.7)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from theory import closures, thermo
from theory import transport as tr

FOUR_PI_3 = 4.0 * np.pi / 3.0
SETTINGS = settings(max_examples=60, deadline=None)


def state_from_nu(nu: float, R: float, x1: float) -> np.ndarray:
    """Number densities (n1, n2) of a mixture with volume fraction nu and number fraction x1."""
    ntot = nu / (FOUR_PI_3 * (x1 + (1.0 - x1) * R**3))
    return ntot * np.array([x1, 1.0 - x1])


@st.composite
def physical_states(draw, nu_max: float = 0.5):
    """Random physical states: nu up to ~0.5, R in [0.3, 1], m2/m1 in [0.05, 1], T in [0.1, 10]."""
    R = draw(st.floats(0.3, 1.0))
    m = draw(st.floats(0.05, 1.0))
    nu = draw(st.floats(1e-6, nu_max))
    x1 = draw(st.floats(0.02, 0.98))
    T = draw(st.floats(0.1, 10.0))
    return state_from_nu(nu, R, x1), np.array([1.0, R]), np.array([1.0, m]), T


# ---------------------------------------------------------------------------------------------
# reference values (docs/theory.md §3.5 end, §3.7 table and "Further values")
# ---------------------------------------------------------------------------------------------
# States of the §3.7 table: T = 1, n1 = n2, defined by nu exactly (the table's n_i are rounded).
TABLE = {
    "R1_m0.5": dict(
        R=1.0,
        m=0.5,
        nu=0.30,
        D1=0.364993,
        D2=0.373707,
        kT=0.185303,
        A=(2.23469, 1.73907),
        B=(4.83999, 3.10753),
        alpha12=1.732467,
        t0=("9.8390", "13.9145"),
    ),
    "R0.7_m0.343": dict(
        R=0.7,
        m=0.343,
        nu=0.20,
        D1=0.842009,
        D2=0.871368,
        kT=0.164148,
        A=(1.50755, 0.82715),
        B=(3.34340, 1.32600),
        alpha12=0.841661,
        t0=("17.7051", "30.2310"),
    ),
    "R0.5_m0.125": dict(
        R=0.5,
        m=0.125,
        nu=0.40,
        D1=0.378482,
        D2=0.400238,
        kT=0.274806,
        A=(4.98292, 0.94758),
        B=(10.5155, 1.34554),
        alpha12=1.917088,
        t0=("1.4818", "4.1913"),
    ),
}


def quoted_rtol(text: str) -> float:
    """1e-5, or half a unit of the last quoted digit where the table quotes fewer digits."""
    decimals = len(text.split(".")[1])
    return max(1e-5, 0.5 * 10.0**-decimals / abs(float(text)))


@pytest.mark.parametrize("case", TABLE.values(), ids=TABLE.keys())
def test_reference_table(case):
    # docs/theory.md §3.7: every value is quoted to 6 significant digits, so a 1e-5 relative
    # tolerance exceeds the rounding of the quoted digits (at most 5e-6 relative).
    n = state_from_nu(case["nu"], case["R"], 0.5)
    radii, masses = np.array([1.0, case["R"]]), np.array([1.0, case["m"]])
    tc = tr.transport_coefficients(n, radii, masses, 1.0)
    rtol = 1e-5
    np.testing.assert_allclose(
        tr.binary_diffusivity(n, radii, masses, 1.0, order=1), case["D1"], rtol=rtol
    )
    np.testing.assert_allclose(
        tr.binary_diffusivity(n, radii, masses, 1.0, order=2), case["D2"], rtol=rtol
    )
    np.testing.assert_allclose(tc.D12, case["D2"], rtol=rtol)
    np.testing.assert_allclose(tc.kT, case["kT"], rtol=rtol)
    np.testing.assert_allclose(tc.A, case["A"], rtol=rtol)
    np.testing.assert_allclose(tc.B, case["B"], rtol=rtol)
    np.testing.assert_allclose(
        tr.zero_gravity_alpha12(n, radii, masses, 1.0), case["alpha12"], rtol=rtol
    )
    # "Further values": t_i0 from [D12]_2, quoted to 4 decimals (1.4818 carries only 3e-5
    # relative precision, so its tolerance is half its last digit).
    for i, text in enumerate(case["t0"]):
        np.testing.assert_allclose(tc.t0[i], float(text), rtol=quoted_rtol(text))


DILUTE = 1e-9  # nu ~ 1e-8: finite-density corrections are O(nu), far below the tolerances


def test_dilute_reference_values():
    # docs/theory.md §3.5 checks: dilute, equal sizes, m = 0.5, x1 = 0.5: k_T = 0.0690109 and
    # alpha_12 = k_T/(x1 x2) = 0.2760437; R = 0.7, m = 0.343: k_T = 0.109328 (7 and 6 digits
    # quoted; 1e-5 relative covers the quoted digits).
    n = np.array([DILUTE, DILUTE])
    np.testing.assert_allclose(
        tr.thermal_diffusion_ratio(n, [1.0, 1.0], [1.0, 0.5], 1.0), 0.0690109, rtol=1e-5
    )
    np.testing.assert_allclose(
        tr.zero_gravity_alpha12(n, [1.0, 1.0], [1.0, 0.5], 1.0), 0.2760437, rtol=1e-5
    )
    np.testing.assert_allclose(
        tr.thermal_diffusion_ratio(n, [1.0, 0.7], [1.0, 0.343], 1.0), 0.109328, rtol=1e-5
    )


# ---------------------------------------------------------------------------------------------
# Chapman-Cowling limits
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("x1", [0.05, 0.3, 0.5, 0.8, 0.97])
@pytest.mark.parametrize(
    "masses", [(1.0, 1.0 - 1e-6), (1.0, 1.0 - 2e-7), (3.0, 3.0 - 3e-6), (1.0, 1.0 + 1e-6)]
)
def test_isotopic_dilute_limit(x1, masses):
    # Chapman & Cowling first approximation for rigid spheres (A* = B* = C* = 1):
    # k_T/(x1 x2) = (105/118)(m1 - m2)/(m1 + m2) as (m1 - m2) -> 0 and nu -> 0. The formula is
    # first order in the mass difference: the neglected terms are O(dm/m) <= 1e-6 (at most
    # ~1e-7 relative here) plus O(nu) ~ 1e-9; the solve itself loses ~1e-16/1e-6 to cancellation.
    masses = np.array(masses)
    n = DILUTE * np.array([x1, 1.0 - x1])
    kT = tr.thermal_diffusion_ratio(n, [1.0, 1.0], masses, 1.0)
    expected = (105.0 / 118.0) * x1 * (1.0 - x1) * (masses[0] - masses[1]) / masses.sum()
    np.testing.assert_allclose(kT, expected, rtol=1e-6)


def test_mixed_order_trap_gives_105_over_116():
    # docs/theory.md §3.5 trap: dividing the three-term thermal solution by the one-term [D12]_1
    # gives the isotopic 105/116 instead of 105/118; with [D12]_2 it gives exactly k_T.
    x1, masses = 0.4, np.array([1.0, 1.0 - 1e-6])
    n = DILUTE * np.array([x1, 1.0 - x1])
    T = 2.0
    yT, _ = tr.sonine_solutions(n, [1.0, 1.0], masses, T)
    a1 = yT[0]
    a2 = -(n[0] / n[1]) * a1
    # v1 - v2 = T(alpha_1/m1 - alpha_2/m2) = -(n^2/(n1 n2)) D12 k_T  per unit grad ln T
    dv = T * (a1 / masses[0] - a2 / masses[1])
    pref = -n[0] * n[1] / n.sum() ** 2
    d1 = tr.binary_diffusivity(n, [1.0, 1.0], masses, T, order=1)
    d2 = tr.binary_diffusivity(n, [1.0, 1.0], masses, T, order=2)
    iso = x1 * (1.0 - x1) * (masses[0] - masses[1]) / masses.sum()
    np.testing.assert_allclose(pref * dv / d1, (105.0 / 116.0) * iso, rtol=1e-6)  # as above
    # same algebra, two routes (alpha_1^T from the full 3x3 solve; k_T from the ratio in which
    # det L cancels): round-off only, but k_T is proportional to m1 - m2 = 1e-6 here, so the
    # 1e-16 round-off of the O(1) brackets reaches ~1e-10 of k_T
    np.testing.assert_allclose(
        pref * dv / d2, tr.thermal_diffusion_ratio(n, [1, 1], masses, T), rtol=1e-9
    )


@SETTINGS
@given(physical_states())
def test_first_diffusivity_is_chapman_cowling_closed_form(state):
    # Chapman & Cowling rigid spheres: [D12]_1 = 3/(8 n sigma12^2) (kT/(2 pi mu12))^(1/2),
    # mu12 = m1m2/(m1+m2), sigma12 = R1 + R2; RET divides by g12 (docs/theory.md §3.4). The bracket
    # route alpha_1^D -> nT/L_11 must give the same (docs/theory.md §3.5). Round-off only: 1e-12.
    n, radii, masses, T = state
    g12 = thermo.contact_values(n, radii)[1, 0]
    mu12 = masses.prod() / masses.sum()
    cc = 3.0 / (8.0 * n.sum() * radii.sum() ** 2) * np.sqrt(T / (2.0 * np.pi * mu12)) / g12
    d1 = tr.binary_diffusivity(n, radii, masses, T, order=1)
    np.testing.assert_allclose(d1, cc, rtol=1e-12)
    L = tr.sonine_brackets(n, radii, masses, T)
    alpha_d = n.sum() * T / L[0, 0]
    rho = n @ masses
    bracket_route = -(n[0] * T * rho / (n.sum() ** 2 * masses.prod())) * alpha_d
    np.testing.assert_allclose(bracket_route, cc, rtol=1e-12)
    # the closed form of t_i0 (docs/theory.md §3.4) with order=1
    t0 = tr.diffusion_time_coefficients(n, radii, masses, T, order=1)
    t0_closed = (
        3.0
        * np.sqrt(masses[::-1] * masses.sum())
        / (8.0 * np.sqrt(np.pi) * rho * n * radii.sum() ** 2 * g12)
    )
    np.testing.assert_allclose(t0, t0_closed, rtol=1e-12)


@SETTINGS
@given(st.floats(0.05, 20.0), st.floats(0.05, 20.0))
def test_pair_brackets_onsager_symmetry_and_momentum_conservation(mi, mj):
    # docs/theory.md §3.5 checks on the bracket table itself (the private _pair_brackets):
    # (i) the 4x4 collision matrix over (alpha_i, alpha_j, beta_i, beta_j) is symmetric when the
    #     momentum rows are divided by their test-function mass m (Onsager reciprocity);
    # (ii) momentum is conserved in unlike collisions: the alpha-rows of i and j add to zero.
    # Exact algebra: round-off only.
    bij = tr._pair_brackets(mi, mj)
    bji = tr._pair_brackets(mj, mi)
    rows = {  # coefficient of (alpha_i, alpha_j, beta_i, beta_j) in each equation
        "alpha_i": np.array([bij["b00s"], bij["b00c"], bij["b01s"], bij["b01c"]]) / mi,
        "alpha_j": np.array([bji["b00c"], bji["b00s"], bji["b01c"], bji["b01s"]]) / mj,
        "beta_i": np.array([bij["b10s"], bij["b10c"], bij["b11s"], bij["b11c"]]),
        "beta_j": np.array([bji["b10c"], bji["b10s"], bji["b11c"], bji["b11s"]]),
    }
    M = np.stack(list(rows.values()))
    np.testing.assert_allclose(M, M.T, rtol=1e-13, atol=1e-15 * np.abs(M).max())
    np.testing.assert_allclose(
        mi * rows["alpha_i"] + mj * rows["alpha_j"], 0.0, atol=1e-14 * np.abs(M).max() * max(mi, mj)
    )


@SETTINGS
@given(physical_states(nu_max=0.6))
def test_sonine_solutions_match_a_lapack_solve(state):
    # The kernels solve L y = r by Cramer's rule; numpy.linalg.solve (LU with pivoting) of the
    # same L and r is the independent reference. cond(L) stays below ~1e3 over this range, so
    # both agree to ~1e-13; 1e-11 leaves a margin. alpha_1^T and k_T vanish for identical
    # species and are proportional to the mass difference near it, so they are compared on the
    # scale of the other unknowns (1e-12 of max |y|) and of k_T ~ 0.1 (1e-13) there.
    # k_T is the same-order ratio alpha_1^T / alpha_1^D (§3.5).
    n, radii, masses, T = state
    L = tr.sonine_brackets(n, radii, masses, T)
    r_T, r_D = tr.sonine_right_hand_sides(n, radii, masses, T)
    ref = np.linalg.solve(L, np.stack([r_T, r_D], axis=-1))
    y_T, y_D = tr.sonine_solutions(n, radii, masses, T)
    for y, r in ((y_T, ref[:, 0]), (y_D, ref[:, 1])):
        np.testing.assert_allclose(y, r, rtol=1e-11, atol=1e-12 * np.abs(r).max())
    np.testing.assert_allclose(
        tr.thermal_diffusion_ratio(n, radii, masses, T),
        ref[0, 0] / ref[0, 1],
        rtol=1e-11,
        atol=1e-13,
    )


@SETTINGS
@given(physical_states())
def test_second_diffusivity_not_below_first(state):
    # Successive Sonine approximations to D12 increase (Chapman & Cowling §9.81, variational
    # principle); docs/theory.md quotes 1.02-1.06 for the §3.7 states. Ratio bounded by 1.2 here.
    n, radii, masses, T = state
    ratio = tr.binary_diffusivity(n, radii, masses, T) / tr.binary_diffusivity(
        n, radii, masses, T, order=1
    )
    assert 1.0 - 1e-12 <= ratio < 1.2


# ---------------------------------------------------------------------------------------------
# identities over random states
# ---------------------------------------------------------------------------------------------
@SETTINGS
@given(physical_states())
def test_sum_of_A_is_compressibility(state):
    # docs/theory.md §3.3: A1 + A2 = p/(nT) (needed for sum_i d_i = 0). Round-off only.
    n, radii, masses, T = state
    A = tr.temperature_force_coefficients(n, radii, masses, T)
    np.testing.assert_allclose(A.sum(), thermo.pressure(n, radii, T) / (n.sum() * T), rtol=1e-12)


@SETTINGS
@given(physical_states())
def test_thermal_coefficients_consistent_with_kT(state):
    # docs/theory.md §3.5: a_i0 (from alpha^T) = +/- n k_T t_i0 with t_i0 from [D12]_2, and the
    # mass-average constraint n1 sqrt(m1) a10 + n2 sqrt(m2) a20 = 0, i.e. sum_i a_i0/t_i0 = 0.
    # docs/theory.md §3.6: B_i = n A_i/n_i + a_i0/(n_i t_i0). Two independent routes: round-off
    # only.
    n, radii, masses, T = state
    tc = tr.transport_coefficients(n, radii, masses, T)
    ntot = n.sum()
    np.testing.assert_allclose(
        tc.a0,
        np.array([1.0, -1.0]) * ntot * tc.kT * tc.t0,
        rtol=1e-9,
        atol=1e-14 * np.abs(ntot * tc.t0).max(),
    )
    scale = np.abs(tc.a0 / tc.t0).max() + 1e-300
    assert abs((tc.a0 / tc.t0).sum()) <= 1e-10 * scale
    assert abs(n @ (np.sqrt(masses) * tc.a0)) <= 1e-10 * np.abs(n * np.sqrt(masses) * tc.a0).max()
    np.testing.assert_allclose(tc.B, ntot * tc.A / n + tc.a0 / (n * tc.t0), rtol=1e-10)
    # the single-quantity functions agree with the gathered object
    np.testing.assert_allclose(
        tr.thermal_diffusion_coefficients(n, radii, masses, T), tc.a0, rtol=1e-14, atol=1e-300
    )
    np.testing.assert_allclose(
        tr.diffusion_time_coefficients(n, radii, masses, T), tc.t0, rtol=1e-14
    )
    np.testing.assert_allclose(
        tr.temperature_gradient_coefficients(n, radii, masses, T), tc.B, rtol=1e-14
    )


@SETTINGS
@given(physical_states())
def test_temperature_scaling(state):
    # Hard spheres have no energy scale: k_T, t_i0, a_i0, A_i, B_i and alpha_12 are
    # T-independent and D12 ~ T^(1/2) (docs/theory.md §3.4 closed form). Round-off only.
    n, radii, masses, T = state
    a = tr.transport_coefficients(n, radii, masses, T)
    b = tr.transport_coefficients(n, radii, masses, 3.7 * T)
    # k_T and a_i0 can vanish by cancellation (k_T changes sign in dense states), so they also
    # get an absolute round-off allowance: 1e-12 of O(1) k_T, of n t_i0 for a_i0.
    for name in ("t0", "A", "B"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-12)
    np.testing.assert_allclose(b.kT, a.kT, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b.a0, a.a0, rtol=1e-12, atol=1e-12 * np.abs(n.sum() * a.t0).max())
    np.testing.assert_allclose(b.D12, np.sqrt(3.7) * a.D12, rtol=1e-12)
    np.testing.assert_allclose(
        tr.zero_gravity_alpha12(n, radii, masses, 3.7 * T),
        tr.zero_gravity_alpha12(n, radii, masses, T),
        rtol=1e-10,
        atol=1e-12,
    )  # alpha_12 = O(1), and 0 for identical species


@SETTINGS
@given(st.floats(1e-6, 0.5), st.floats(0.02, 0.98), st.floats(0.3, 1.0), st.floats(0.1, 10.0))
def test_identical_species_have_no_thermal_diffusion(nu, x1, R, T):
    # docs/theory.md §3.5: identical species (same radius and mass) give k_T = 0 (1e-18 there);
    # then a_i0 = 0, B1 = B2 = p/(nT) and alpha_12 = 0. The species labels are arbitrary, so
    # any residue is round-off; abs tolerance 1e-13 on O(1) quantities.
    n = state_from_nu(nu, 1.0, x1)
    radii, masses = np.array([R, R]), np.array([R**3, R**3])
    n = n / R**3  # keep nu for radius R
    tc = tr.transport_coefficients(n, radii, masses, T)
    assert abs(tc.kT) < 1e-13
    np.testing.assert_allclose(tc.a0, 0.0, atol=1e-13 * np.abs(n.sum() * tc.t0).max())
    np.testing.assert_allclose(tc.B, thermo.pressure(n, radii, T) / (n.sum() * T), rtol=1e-12)
    assert abs(tr.zero_gravity_alpha12(n, radii, masses, T)) < 1e-9


@SETTINGS
@given(st.floats(0.05, 0.99), st.floats(1e-6, 0.6), st.floats(0.02, 0.98))
def test_heavier_goes_cold_equal_sizes(m, nu, x1):
    # docs/theory.md §3.5: the heavier species goes to the cold side (k_T > 0 when m1 > m2). For
    # equal sizes this holds at every nu <= 0.6 (scanned: min k_T ~ 9e-5 at m -> 1, nu -> 0).
    n = state_from_nu(nu, 1.0, x1)
    assert tr.thermal_diffusion_ratio(n, [1.0, 1.0], [1.0, m], 1.0) > 0.0


@SETTINGS
@given(st.floats(0.3, 0.99), st.floats(1e-6, 0.6), st.floats(0.02, 0.98))
def test_heavier_goes_cold_equal_density(R, nu, x1):
    # Equal material density (m2 = R^3), the paper's size-segregation cases: k_T > 0 for all
    # nu <= 0.6 (docs/theory.md §3.5 sign statement).
    n = state_from_nu(nu, R, x1)
    assert tr.thermal_diffusion_ratio(n, [1.0, R], [1.0, R**3], 1.0) > 0.0


@SETTINGS
@given(st.floats(0.3, 1.0), st.floats(0.05, 0.99), st.floats(0.02, 0.98))
def test_heavier_goes_cold_dilute(R, m, x1):
    # Dilute gas (Chapman & Cowling): heavier (and larger) species 1 to the cold side.
    n = state_from_nu(1e-6, R, x1)
    assert tr.thermal_diffusion_ratio(n, [1.0, R], [1.0, m], 1.0) > 0.0


@SETTINGS
@given(st.floats(0.3, 0.99), st.floats(0.02, 0.98))
def test_equal_masses_larger_goes_cold_dilute(R, x1):
    # docs/theory.md §3.5 / Chapman & Cowling §8.5: for equal masses the larger species goes to the
    # cold side (k_T > 0). Dilute statement: in this RET closure k_T changes sign for equal
    # masses at nu ~ 0.29-0.53 (depending on R and x1), which is reported, not tested.
    n = state_from_nu(1e-6, R, x1)
    assert tr.thermal_diffusion_ratio(n, [1.0, R], [1.0, 1.0], 1.0) > 0.0


@SETTINGS
@given(st.floats(1e-6, 0.5), st.floats(0.02, 0.98), st.floats(0.05, 0.99))
def test_alpha12_equal_sizes_is_B1_minus_B2(nu, x1, m):
    # docs/theory.md §3.7: alpha_12 reduces to B1 - B2 for equal sizes (mu_ik - T delta_ik/n_i is
    # the same for all (i,k), §1.4 d). The Jacobian is evaluated analytically: 1e-9 relative.
    n = state_from_nu(nu, 1.0, x1)
    B = tr.temperature_gradient_coefficients(n, [1.0, 1.0], [1.0, m], 1.0)
    np.testing.assert_allclose(
        tr.zero_gravity_alpha12(n, [1.0, 1.0], [1.0, m], 1.0), B[0] - B[1], rtol=1e-9
    )


@SETTINGS
@given(st.floats(0.3, 1.0), st.floats(0.05, 1.0), st.floats(0.02, 0.98))
def test_alpha12_dilute_is_kT_over_x1x2(R, m, x1):
    # docs/theory.md §3.7: alpha_12 -> k_T/(x1 x2) for a dilute gas; corrections O(nu) ~ 1e-8.
    n = state_from_nu(1e-8, R, x1)
    kT = tr.thermal_diffusion_ratio(n, [1.0, R], [1.0, m], 1.0)
    np.testing.assert_allclose(
        tr.zero_gravity_alpha12(n, [1.0, R], [1.0, m], 1.0),
        kT / (x1 * (1.0 - x1)),
        rtol=1e-6,
        atol=1e-12,
    )


# ---------------------------------------------------------------------------------------------
# closure choice, vectorisation, input validation
# ---------------------------------------------------------------------------------------------
@SETTINGS
@given(physical_states())
def test_closure_none(state):
    # closure="none": a_i0 = 0 and k_T = 0, so B_i = n A_i/n_i; D12, t0, A unchanged.
    n, radii, masses, T = state
    full = tr.transport_coefficients(n, radii, masses, T)
    none = tr.transport_coefficients(n, radii, masses, T, closure="none")
    assert none.closure == "none" and full.closure == "enskog"
    assert np.all(none.a0 == 0.0) and none.kT == 0.0
    np.testing.assert_allclose(none.B, n.sum() * full.A / n, rtol=1e-14)
    for name in ("D12", "t0", "A"):
        np.testing.assert_array_equal(getattr(none, name), getattr(full, name))


@SETTINGS
@given(physical_states(), st.sampled_from(closures.kernel_closures()))
def test_every_closure_sets_kT_only_and_keeps_the_identities(state, closure):
    # every closure with a kernel code (theory.closures.CLOSURES): D12, t0 and A are those of
    # any closure; a_i0 = s_i n k_T t_i0, sum_i a_i0/t_i0 = 0 and B_i from both forms of
    # docs/theory.md §3.6 (round-off; the "enskog" a_i0 comes from alpha^T, see
    # test_thermal_coefficients_consistent_with_kT); B_i also from the NumPy hook of the ODE
    n, radii, masses, T = state
    tc = tr.transport_coefficients(n, radii, masses, T, closure=closure)
    ref = tr.transport_coefficients(n, radii, masses, T, closure="none")
    assert tc.closure == closure and np.isfinite(tc.kT)
    for name in ("D12", "t0", "A"):
        np.testing.assert_array_equal(getattr(tc, name), getattr(ref, name))
    ntot, s = n.sum(), np.array([1.0, -1.0])
    np.testing.assert_allclose(
        tc.a0, s * ntot * tc.kT * tc.t0, rtol=1e-9, atol=1e-14 * np.abs(ntot * tc.t0).max()
    )
    assert abs((tc.a0 / tc.t0).sum()) <= 1e-10 * (np.abs(tc.a0 / tc.t0).max() + 1e-300)
    np.testing.assert_allclose(tc.B, ntot * tc.A / n + tc.a0 / (n * tc.t0), rtol=1e-10)
    np.testing.assert_allclose(tc.B, ntot / n * (tc.A + s * tc.kT), rtol=1e-12)
    np.testing.assert_allclose(
        tr.temperature_gradient_coefficients(n, radii, masses, T, closure=closure), tc.B, rtol=0
    )


def test_closures_without_a_kernel_code_are_refused():
    # GHD has its own chute equations (theory.equilibrium), no first-Sonine k_T kernel
    for name in (c.name for c in closures.CLOSURES.values() if c.code is None):
        with pytest.raises(ValueError, match="kernel code"):
            tr.transport_coefficients([0.01, 0.02], [1.0, 0.5], [1.0, 0.125], 1.0, closure=name)


def test_batch_equals_loop():
    # Vectorisation: a (3, 4) batch of states with per-state T equals the per-state loop.
    rng = np.random.default_rng(7)
    radii, masses = np.array([1.0, 0.6]), np.array([1.0, 0.3])
    nu = rng.uniform(1e-4, 0.5, size=(3, 4))
    x1 = rng.uniform(0.05, 0.95, size=(3, 4))
    n = np.stack([state_from_nu(a, 0.6, b) for a, b in zip(nu.ravel(), x1.ravel(), strict=True)])
    n = n.reshape(3, 4, 2)
    T = rng.uniform(0.2, 5.0, size=(3, 4))
    batch = tr.transport_coefficients(n, radii, masses, T)
    funcs = {
        "L": lambda *a: tr.sonine_brackets(*a),
        "D1": lambda *a: tr.binary_diffusivity(*a, order=1),
        "kT": tr.thermal_diffusion_ratio,
        "a0": tr.thermal_diffusion_coefficients,
        "t0": tr.diffusion_time_coefficients,
        "A": tr.temperature_force_coefficients,
        "B": tr.temperature_gradient_coefficients,
        "alpha12": tr.zero_gravity_alpha12,
    }
    batched = {k: f(n, radii, masses, T) for k, f in funcs.items()}
    for idx in np.ndindex(3, 4):
        one = tr.transport_coefficients(n[idx], radii, masses, T[idx])
        for name in ("D12", "t0", "a0", "kT", "A", "B"):
            np.testing.assert_allclose(getattr(batch, name)[idx], getattr(one, name), rtol=1e-13)
        for k, f in funcs.items():
            np.testing.assert_allclose(
                batched[k][idx], f(n[idx], radii, masses, T[idx]), rtol=1e-13
            )
    # a scalar T broadcasts over the batch
    np.testing.assert_allclose(
        tr.binary_diffusivity(n, radii, masses, 2.0)[1, 2],
        tr.binary_diffusivity(n[1, 2], radii, masses, 2.0),
        rtol=1e-13,
    )


def test_result_is_frozen():
    tc = tr.transport_coefficients([0.01, 0.02], [1.0, 0.5], [1.0, 0.125], 1.0)
    with pytest.raises(AttributeError):
        tc.kT = 0.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(closure="jenkins"), "closure"),
        (dict(n=[0.01, 0.0]), "positive"),
        (dict(n=[0.01, -0.01]), "positive"),
        (dict(n=[0.01, 0.01, 0.01]), "shape"),
        (dict(T=0.0), "temperature"),
        (dict(T=[1.0, 2.0]), "broadcast"),
        (dict(masses=[1.0, 0.0]), "masses"),
        (dict(radii=[1.0, -0.5]), "radii"),
        (dict(n=[0.3, 0.3]), "nu"),  # nu > 1: thermo refuses the state
    ],
)
def test_invalid_input_raises(kwargs, match):
    args = dict(n=[0.01, 0.02], radii=[1.0, 0.5], masses=[1.0, 0.125], T=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        tr.transport_coefficients(**args)


def test_invalid_order_raises():
    with pytest.raises(ValueError, match="order"):
        tr.binary_diffusivity([0.01, 0.02], [1.0, 0.5], [1.0, 0.125], 1.0, order=3)
    with pytest.raises(ValueError, match="order"):
        tr.diffusion_time_coefficients([0.01, 0.02], [1.0, 0.5], [1.0, 0.125], 1.0, order=0)
