"""Tests of theory.ablations: chute theory with pressure / temperature diffusion switched off."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from theory.ablations import (
    chute_ablations,
    densities_from_volume_fraction,
    equal_size_temperature_diffusion,
    solve_chute_theory,
)
from theory.fits import PolynomialTemperature
from theory.transport import transport_coefficients


def test_densities_from_volume_fraction():
    n = densities_from_volume_fraction(0.2, 0.25, [1.0, 0.7])
    assert 4 * math.pi / 3 * (n[0] + n[1] * 0.7**3) == pytest.approx(0.2, rel=1e-14)
    assert n[0] / n.sum() == pytest.approx(0.25, rel=1e-14)
    with pytest.raises(ValueError, match="nu0"):
        densities_from_volume_fraction(0.7, 0.5, [1.0, 1.0])


def test_equal_size_temperature_diffusion_numbers():
    # docs/theory.md §10 item 1 and §3.7 row 1: B1 - B2 = 0.276 at nu -> 0 and 1.732467 at nu = 0.3
    table = equal_size_temperature_diffusion(0.5, (1e-9, 0.3))
    assert table["B1_minus_B2"].iloc[0] == pytest.approx(0.2760437, rel=1e-5)
    assert table["B1_minus_B2"].iloc[1] == pytest.approx(1.732467, rel=1e-5)
    # dilute: only thermal diffusion acts (A_i -> x_i), B1 - B2 = k_T/(x1 x2) = 0.2760437 (§3.5)
    assert table["A_part"].iloc[0] == pytest.approx(0.0, abs=1e-7)
    assert table["kT_part"].iloc[0] == pytest.approx(0.2760437, rel=1e-5)
    # parts add up; for equal sizes the zero-gravity alpha_12 equals B1 - B2 (§3.7)
    assert (table["A_part"] + table["kT_part"]).to_numpy() == pytest.approx(
        table["B1_minus_B2"].to_numpy(), rel=1e-12
    )
    assert table["alpha12"].to_numpy() == pytest.approx(table["B1_minus_B2"].to_numpy(), rel=1e-9)


def _local_slope(z, y, k):
    return (y[k + 1] - y[k - 1]) / (z[k + 1] - z[k - 1])


def test_each_ablation_obeys_its_equal_size_ratio_equation():
    # docs/theory.md §3.6, equal sizes:
    # d ln(n1/n2)/dz = -[(1 - m) cos(beta) * P + (B1 - B2) dT/dz * Q] / T,
    # with P = 0 without pressure diffusion and Q = 0 without temperature diffusion
    m2, beta = 0.5, 25.0
    temp = PolynomialTemperature((0.5, 0.04, 0.001))
    n0 = densities_from_volume_fraction(0.3, 0.5, [1.0, 1.0])
    z = np.linspace(3.0, 12.0, 901)
    table = chute_ablations(z, 5.0, n0, [1.0, 1.0], [1.0, m2], temp, beta)
    cosb = math.cos(math.radians(beta))
    for variant, p, q in [
        ("full", 1, 1),
        ("no temperature diffusion", 1, 0),
        ("no pressure diffusion", 0, 1),
    ]:
        t = table[table["variant"] == variant]
        for k in (100, 400, 800):
            n = np.array([t["n1"].iloc[k], t["n2"].iloc[k]])
            T, dT = temp(z[k])
            b = transport_coefficients(n, [1.0, 1.0], [1.0, m2], T).B
            expect = -((1 - m2) * cosb * p + (b[0] - b[1]) * dT * q) / T
            # central difference on a 0.01 grid: O(h^2) ~ 1e-5 relative
            assert _local_slope(z, t["ln_ratio"].to_numpy(), k) == pytest.approx(expect, rel=1e-4)


def test_solve_chute_theory_writes_and_refuses_negative_temperature(tmp_path):
    args = dict(
        radius_ratio=0.7,
        density_ratio=1.0,
        beta_deg=25.0,
        z0=4.0,
        nu0=0.3,
        x0=0.5,
        z_min=1.0,
        z_max=15.0,
    )
    table = solve_chute_theory(
        tmp_path / "t.csv", tmp_path / "t.json", temperature_coefficients=[0.5, 0.04], **args
    )
    assert set(table["variant"]) == {"full", "no temperature diffusion", "no pressure diffusion"}
    meta = json.loads((tmp_path / "t.json").read_text())
    assert meta["masses"] == pytest.approx([1.0, 0.343])
    # at z0 every variant starts from the same state
    at0 = table[np.isclose(table["z"], 4.0)]
    assert at0["nu"].to_numpy() == pytest.approx(0.3, rel=1e-9)
    with pytest.raises(ValueError, match="T > 0"):
        solve_chute_theory(
            tmp_path / "u.csv", tmp_path / "u.json", temperature_coefficients=[0.5, -0.1], **args
        )
