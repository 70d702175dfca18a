"""The theory refuses what it cannot compute, quickly and with the argument named.

Before these checks a NaN inclination stalled ``solve_ivp`` (stopped after 120 s), β = 120° and
−25° were accepted (gravity reversed, or the same as +25°), thermo/transport returned finite
numbers at ν = 0.7–0.95, and a NaN or zero standard error got weight 1 in the n0 fit.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd
import pytest

from analysis.comparison.predict import boundary_densities
from theory import equilibrium, thermo, transport
from theory.ablations import solve_chute_theory

Z = np.linspace(1.0, 12.0, 23)
CHUTE = dict(z=Z, z0=4.0, n0=[0.03, 0.03], radii=[1.0, 1.0], masses=[1.0, 0.5], temperature=1.0)


@pytest.mark.parametrize("beta", [math.nan, math.inf, 90.0, 120.0, -25.0])
def test_chute_profile_refuses_an_impossible_inclination(beta):
    t0 = time.monotonic()
    with pytest.raises(ValueError, match=r"chute_profile: beta_deg = .* is outside \[0°, 90°\)"):
        equilibrium.chute_profile(**CHUTE, beta_deg=beta)
    assert time.monotonic() - t0 < 1.0


def test_isothermal_profile_refuses_a_nan_temperature():
    with pytest.raises(ValueError, match="isothermal_profile: T must be finite"):
        equilibrium.isothermal_profile(Z, 4.0, [0.03, 0.03], [1.0, 1.0], [1.0, 0.5], math.nan)


def test_a_non_finite_derivative_stops_the_solver(monkeypatch):
    # were a NaN to get past the input checks, the solve ends at the first NaN derivative
    # instead of shrinking its step forever
    monkeypatch.setattr(equilibrium, "require_inclination", lambda where, b: b)
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="the derivative is not finite at z = 4"):
        equilibrium.chute_profile(**CHUTE, beta_deg=math.nan)
    assert time.monotonic() - t0 < 5.0


def test_the_solver_has_a_bound_on_its_work(monkeypatch):
    monkeypatch.setattr(equilibrium, "MAX_RHS_EVALUATIONS", 5)
    with pytest.raises(ValueError, match="more than 5 right-hand-side evaluations"):
        equilibrium.chute_profile(**CHUTE, beta_deg=25.0)


@pytest.mark.parametrize("nu", [0.65, 0.7, 0.8, 0.95])
def test_thermo_and_transport_refuse_nu_beyond_close_packing(nu):
    n = np.full(2, nu / (2 * 4 * np.pi / 3))
    with pytest.raises(ValueError, match=r"> 0\.64"):
        thermo.pressure(n, [1.0, 1.0], 1.0)
    with pytest.raises(ValueError, match=r"> 0\.64"):
        transport.transport_coefficients(n, [1.0, 1.0], [1.0, 0.5], 1.0)


def test_thermo_accepts_the_edge_of_the_fluid_range():
    n = np.full(2, 0.64 / (2 * 4 * np.pi / 3))
    # BMCSL compressibility at nu = 0.64: Z = (1 + nu + nu^2 - nu^3)/(1 - nu)^3 = 43.2
    p = float(thermo.pressure(n, [1.0, 1.0], 1.0))
    nu = 0.64
    assert p / n.sum() == pytest.approx((1 + nu + nu**2 - nu**3) / (1 - nu) ** 3, rel=1e-10)


SOLVE = dict(
    radius_ratio=1.0,
    density_ratio=0.5,
    beta_deg=25.0,
    z0=4.0,
    nu0=0.3,
    x0=0.5,
    temperature_coefficients=[0.5, 0.04],
    z_min=1.0,
    z_max=12.0,
)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"z_min": 13.0}, "z_min = 13.0 must be below z_max = 12.0"),
        ({"beta_deg": math.nan}, "beta_deg = nan is outside"),
        ({"beta_deg": 120.0}, "beta_deg = 120.0 is outside"),
        ({"z0": math.inf}, "z0 must be finite"),
        ({"temperature_coefficients": [0.5, math.nan]}, "temperature_coefficients must be finite"),
        ({"nu0": 0.7}, r"nu0 = 0.7 must lie in \(0, 0.64\)"),
    ],
)
def test_solve_chute_theory_refuses_before_writing(tmp_path, change, message):
    with pytest.raises(ValueError, match=message):
        solve_chute_theory(tmp_path / "t.csv", tmp_path / "t.json", **{**SOLVE, **change})
    assert not (tmp_path / "t.csv").exists()


@pytest.mark.parametrize("bad", [math.nan, 0.0, -1e-3])
def test_boundary_fit_refuses_a_missing_standard_error(bad):
    z = np.arange(2.0, 7.0, 0.5)
    n = 0.05 * np.exp(-0.5 * z)
    table = pd.DataFrame({"z": z, "n1": n, "n2": n, "n1_se": 0.05 * n, "n2_se": 0.05 * n})
    boundary_densities(table, 4.0, 1.5)  # the intact table fits
    table.loc[4, "n2_se"] = bad
    with pytest.raises(ValueError, match=r"n2_se at z = 4 R1 is .*not a positive finite"):
        boundary_densities(table, 4.0, 1.5)
