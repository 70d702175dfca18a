"""The GHD closure (theory.ghd): oracle, elastic limit, Haff's law, sum rules, chute equilibrium."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from theory import _kernels as K
from theory import ghd
from theory import transport as tr
from theory.equilibrium import chute_profile

ORACLE = Path(__file__).parents[1] / "data" / "ghd_mfix_oracle.csv"
# MFIX's GhdTheory compiles with pi = 3.14159265458979 (tests/data/ghd_mfix_oracle.md): every
# rate carries a relative offset of 1.6e-10 and the pressure 3.2e-10; its D_ij come from
# central differences with a relative step 1e-6 (noise up to ~1e-7 near e = 1).
RTOL_ORACLE = 1e-9
RTOL_ORACLE_D = 5e-7


def _oracle_states():
    table = pd.read_csv(ORACLE)
    # rows A and K are elastic: MFIX solves singular systems there (garbage by construction)
    return [row for _, row in table.iterrows() if not (row["e11"] == row["e12"] == row["e22"] == 1)]


def _state(row):
    R = np.array([row["R1"], row["R2"]], dtype=float)
    m = np.array([row["m1"], row["m2"]], dtype=float)
    n = np.array([row["phi1"], row["phi2"]]) / (4.0 * math.pi / 3.0 * R**3)
    e = np.array([[row["e11"], row["e12"]], [row["e12"], row["e22"]]], dtype=float)
    return n, R, m, e, float(row["T"])


@pytest.mark.parametrize("row", _oracle_states(), ids=lambda r: str(r["state"]))
def test_against_the_mfix_oracle(row):
    """Every HCS and diffusion quantity against MFIX's GhdTheory at the same state."""
    n, R, m, e, T = _state(row)
    c = ghd.transport_coefficients(n, R, m, e, T)
    np.testing.assert_allclose(c.temperatures, [row["T1"], row["T2"]], rtol=1e-12)
    np.testing.assert_allclose(c.cooling_rate, row["zeta0"], rtol=RTOL_ORACLE)
    np.testing.assert_allclose(c.pressure, row["p"], rtol=RTOL_ORACLE)
    scale_T = abs(row["DT1"]) + 1e-12
    np.testing.assert_allclose(
        c.DT, [row["DT1"], row["DT2"]], rtol=RTOL_ORACLE, atol=1e-9 * scale_T
    )
    D_ref = np.array([[row["D11"], row["D12"]], [row["D21"], row["D22"]]])
    np.testing.assert_allclose(c.D, D_ref, rtol=RTOL_ORACLE_D, atol=1e-9 * np.abs(D_ref).max())


def test_oracle_has_the_required_states():
    """At least three inelastic (e, m1/m2, sigma1/sigma2) states, and an unequal e matrix."""
    rows = _oracle_states()
    keys = {(r["e11"], r["m1"] / r["m2"], r["R1"] / r["R2"]) for r in rows}
    assert len(keys) >= 3
    assert any(r["e11"] != r["e22"] for r in rows)


def test_sum_rules():
    """Mass conservation of the fluxes: D^T_1 + D^T_2 = 0 and m_1 D_1j + m_2 D_2j = 0."""
    c = ghd.transport_coefficients([[0.05, 0.2], [0.01, 0.02]], [1.0, 0.6], [1.0, 0.3], 0.8)
    np.testing.assert_allclose(c.DT.sum(axis=-1), 0.0, atol=1e-14)
    np.testing.assert_allclose(c.D[..., 0, :] * 1.0 + c.D[..., 1, :] * 0.3, 0.0, atol=1e-14)
    # n T = n1 T1 + n2 T2
    n = np.array([[0.05, 0.2], [0.01, 0.02]])
    np.testing.assert_allclose((n * c.temperatures).sum(-1), n.sum(-1), rtol=1e-14)


def test_haff_cooling_rate_of_one_species():
    """Identical species: T1 = T2 and zeta0 = (4 sqrt(pi)/3)(1-e^2) chi n sigma^2 sqrt(T/m)."""
    n = np.array([0.02, 0.03])
    T, e = 2.0, 0.85
    s = ghd.homogeneous_cooling_state(n, [1.0, 1.0], [1.0, 1.0], e, T)
    nu = 4.0 * math.pi / 3.0 * n.sum()
    chi = (1 - nu / 2) / (1 - nu) ** 3  # Carnahan-Starling = BMCSL for one size
    expected = 4.0 * math.sqrt(math.pi) / 3.0 * (1 - e**2) * chi * n.sum() * 4.0 * math.sqrt(T)
    assert s.ratio == pytest.approx(1.0, abs=1e-12)
    assert s.cooling_rate == pytest.approx(expected, rel=1e-12)


def test_heavier_species_is_hotter():
    """Non-equipartition (GD99 Fig. 1): the heavier species of equal size has T1/T2 > 1,
    growing with inelasticity; the ratio is 1 at e = 1."""
    ratios = [
        float(ghd.homogeneous_cooling_state([0.01, 0.01], [1.0, 1.0], [2.0, 1.0], e).ratio)
        for e in (1.0, 0.9, 0.7, 0.5)
    ]
    assert ratios[0] == 1.0
    assert ratios[1] > 1.0 and np.all(np.diff(ratios) > 0.0)


def test_temperature_scaling():
    """D_ij and D^T_i scale as T^(1/2), zeta0 as T^(1/2), p as T, T1/T2 not at all."""
    args = ([0.05, 0.1], [1.0, 0.7], [1.0, 0.343], 0.8)
    a = ghd.transport_coefficients(*args, 1.0)
    b = ghd.transport_coefficients(*args, 4.0)
    np.testing.assert_allclose(b.D, 2.0 * a.D, rtol=1e-8)
    np.testing.assert_allclose(b.DT, 2.0 * a.DT, rtol=1e-12)
    assert b.cooling_rate == pytest.approx(2.0 * a.cooling_rate, rel=1e-12)
    assert b.pressure == pytest.approx(4.0 * a.pressure, rel=1e-12)


def test_elastic_limit_is_continuous():
    """The e = 1 coefficients (regular: mass conservation closes the systems) are the limit
    of the inelastic ones: e = 1 - 1e-7 differs by O(1e-7)."""
    args = ([0.05, 0.2], [1.0, 0.5], [1.0, 0.125])
    a = ghd.transport_coefficients(*args, 1.0)
    b = ghd.transport_coefficients(*args, 1.0 - 1e-7)
    np.testing.assert_allclose(b.D, a.D, rtol=1e-5)
    np.testing.assert_allclose(b.DT, a.DT, rtol=1e-5)


@pytest.mark.parametrize("n", [[0.02, 0.1], [0.05, 0.3], [0.1, 0.2]])
def test_elastic_limit_is_revised_enskog_without_thermal_diffusion(n):
    """At e = 1 the GHD chute equilibrium equals the paper's Eq. 27 with k_T = 0 ("none").

    The first Sonine approximation has no thermal diffusion in the elastic limit (Chapman &
    Cowling's [k_T]_1 = 0); the "enskog" closure's k_T comes from the second Sonine term, so
    GHD must differ from it by exactly that. Tolerance 1e-7: the derivatives of the HCS
    quantities are central differences.
    """
    from theory import _ghd_kernels as GK

    r1, r2, m1, m2 = 1.0, 0.5, 1.0, 0.125
    y1, y2 = math.log(n[0]), math.log(n[1])
    T, dT, gz = 1.3, 0.2, 0.9
    got = GK.dlogn_dz_ghd(y1, y2, r1, r2, m1, m2, 1.0, 1.0, 1.0, T, dT, gz, 0.0, True, True)
    consts = K.bracket_constants(m1, m2)
    b1, b2 = K.temperature_coefficients(n[0], n[1], r1, r2, m1, m2, consts, K.CLOSURE_NONE)
    want = K.dlogn_dz(y1, y2, r1, r2, (m1 * gz + b1 * dT) / T, (m2 * gz + b2 * dT) / T)
    np.testing.assert_allclose(got[:2], want[:2], rtol=1e-7)
    b1e, b2e = K.temperature_coefficients(n[0], n[1], r1, r2, m1, m2, consts, K.CLOSURE_ENSKOG)
    enskog = K.dlogn_dz(y1, y2, r1, r2, (m1 * gz + b1e * dT) / T, (m2 * gz + b2e * dT) / T)
    assert abs(enskog[0] - got[0]) > 1e-3


def test_elastic_mutual_diffusivity_is_first_enskog_approximation():
    """At e = 1 and uniform T, p, the GHD flux is the first-approximation Enskog flux:
    D_mut equals [D12]_1 times the thermodynamic factor of the BMCSL mixture at constant p."""
    n = np.array([0.04, 0.15])
    R, m = np.array([1.0, 0.6]), np.array([1.0, 0.4])
    d_mut = float(ghd.mutual_diffusivity(n, R, m, 1.0))
    d12 = float(tr.binary_diffusivity(n, R, m, 1.0, order=1))
    # j_1 = -(n^2 m1 m2/rho) D12 d_1, with d_1 = (n1/(n p)) (grad mu_1 - grad mu_2)-form at
    # constant T, p: d_1 = (x1/T) sum_k (mu_1k - (rho_1... ) -> evaluate numerically below
    jac = K.jacobian_excess(n[0], n[1], R[0], R[1])
    mu = np.array([[1 / n[0] + jac[0], jac[1]], [jac[1], 1 / n[1] + jac[2]]])  # mu_ik / T
    c = ghd.transport_coefficients(n, R, m, 1.0)
    dn = np.array([1.0, -c.dp_dn[0] / c.dp_dn[1]])  # a gradient at constant p (per unit dn1)
    rho, ntot = n @ m, n.sum()
    # Enskog diffusion force at uniform T with grad p = 0: d_1 = (n1 rho2/(n rho)) grad ln...
    # = (n_1/n) [grad(mu_1/T) - (m_1/rho) sum_j n_j grad(mu_j/T)] (Chapman-Cowling §8.1)
    gmu = mu @ dn
    d1 = (n[0] / ntot) * (gmu[0] - m[0] / rho * (n @ gmu))
    j1_enskog = -(ntot**2 * m[0] * m[1] / rho) * d12 * d1
    assert -m[0] * d_mut * dn[0] == pytest.approx(j1_enskog, rel=1e-7)


def test_chute_profile_ghd_elastic_equals_none_closure():
    """The integrated profiles agree too (compiled polynomial-T path)."""

    class Linear:
        coefficients = (1.5, -0.05)

        def __call__(self, z):
            z = np.asarray(z, dtype=float)
            return 1.5 - 0.05 * z, np.full_like(z, -0.05)

    z = np.linspace(0.0, 20.0, 11)
    common = ([0.05, 0.2], [1.0, 0.5], [1.0, 0.125], Linear())
    a = chute_profile(z, 2.0, *common, beta_deg=20.0, closure="none")
    b = chute_profile(z, 2.0, *common, beta_deg=20.0, closure="ghd", restitution=1.0)
    np.testing.assert_allclose(b, a, rtol=1e-6)


def test_chute_profile_ghd_isothermal_hydrostatics():
    """With uniform T and identical species the GHD equilibrium is hydrostatic, dp/dz = -rho g,
    for any e (the pressure of the HCS at that T): check against finite differences."""
    z = np.linspace(1.0, 6.0, 51)
    n = chute_profile(
        z, 1.0, [0.03, 0.03], [1.0, 1.0], [1.0, 1.0], 2.0, closure="ghd", restitution=0.8
    )
    p = ghd.homogeneous_cooling_state(n.T, [1.0, 1.0], [1.0, 1.0], 0.8, 2.0).pressure
    dpdz = np.gradient(p, z)
    rho = n.sum(axis=0)
    np.testing.assert_allclose(dpdz[2:-2], -rho[2:-2], rtol=2e-3)
    # identical species stay mixed
    np.testing.assert_allclose(n[0], n[1], rtol=1e-9)


def test_imposed_ratio_one_at_e1_changes_nothing():
    """temperature_ratio=1 at e = 1 is the HCS ratio itself."""
    a = ghd.transport_coefficients([0.05, 0.1], [1.0, 0.5], [1.0, 0.2], 1.0)
    b = ghd.transport_coefficients([0.05, 0.1], [1.0, 0.5], [1.0, 0.2], 1.0, temperature_ratio=1.0)
    np.testing.assert_allclose(b.D, a.D, rtol=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(closure="ghd"), "restitution"),
        (dict(closure="ghd", restitution=1.2), r"\(0, 1\]"),
        (dict(closure="ghd", restitution=[[0.9, 0.8], [0.7, 0.9]]), "symmetric"),
        (dict(closure="none", restitution=0.9), "closure='ghd'"),
        (dict(closure="ghd", restitution=0.9, temperature_ratio=-1.0), "temperature_ratio"),
    ],
)
def test_bad_inputs_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        chute_profile([1.0, 2.0], 1.0, [0.02, 0.02], [1.0, 0.5], [1.0, 0.125], 1.0, **kwargs)


def test_validity_statements():
    n = np.array([[0.1, 0.3], [0.001, 0.002]])
    msgs = ghd.validity(n, [1.0, 0.5], [0.0, 2.0], frictional=True)
    assert any("frictional" in m for m in msgs)
    assert any("Knudsen" in m for m in msgs)
    assert ghd.validity([[0.01, 0.01]], [1.0, 0.5], [0.0], frictional=False) == []


def test_transient_with_ghd_diffusion_keeps_the_steady_state_and_scales_the_rate():
    """prescribed_bed_transient(restitution=e): the same steady state (only D12 changes), and
    the slowest-mode time scaled by [D12]_2 / D12^GHD of the bed (near-uniform composition)."""
    from theory import transient as tr

    g = tr.uniform_grid(0.0, 4.0, 16)
    nu = np.full(16, 0.3)
    n1 = 0.5 * nu / (4 * np.pi / 3)
    args = (g, nu, n1, [1.0, 1.0], [1.0, 0.9], 1.0)
    a = tr.prescribed_bed_transient(*args, t_end=400.0)
    b = tr.prescribed_bed_transient(*args, t_end=400.0, restitution=0.8)
    np.testing.assert_allclose(b.n[-1], a.n[-1], rtol=1e-4)
    ta, _ = tr.slowest_mode(a, [1.0, 1.0], [1.0, 0.9], 1.0, nu=nu)
    tb, _ = tr.slowest_mode(b, [1.0, 1.0], [1.0, 0.9], 1.0, nu=nu)
    n_mean = a.n[-1].mean(axis=-1)
    d2 = float(tr._tr.binary_diffusivity(n_mean, [1.0, 1.0], [1.0, 0.9], 1.0))
    dg = float(ghd.binary_diffusivity(n_mean, [1.0, 1.0], [1.0, 0.9], 0.8))
    assert tb / ta == pytest.approx(d2 / dg, rel=0.01)
    assert dg > float(ghd.binary_diffusivity(n_mean, [1.0, 1.0], [1.0, 0.9], 1.0))
    assert b.settings["restitution"] == [[0.8, 0.8], [0.8, 0.8]]


def test_ghd_binary_diffusivity_elastic_is_first_enskog():
    n = np.array([[0.04, 0.15], [0.01, 0.01]])
    np.testing.assert_allclose(
        ghd.binary_diffusivity(n, [1.0, 0.6], [1.0, 0.4], 1.0, 2.0),
        tr.binary_diffusivity(n, [1.0, 0.6], [1.0, 0.4], 2.0, order=1),
        rtol=1e-12,
    )
