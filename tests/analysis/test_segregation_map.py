"""Theory slopes of the segregation map (analysis.report.figures.variant_slopes) against known
limits."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis.report.figures import variant_slopes
from theory.equilibrium import isothermal_profile


def _mc_theory(radii, masses, temperature, z0=5.0, n0=(0.02, 0.02)):
    z = np.arange(1.0, 20.0, 0.05)
    n = isothermal_profile(z, z0, list(n0), radii, masses, temperature)
    theo = pd.DataFrame({"z": z, "ln_ratio": np.log(n[0] / n[1])})
    case = {"engine": "mc", "temperature": temperature, "radii": radii, "masses": masses}
    return case, theo, {"z0": z0, "n0": list(n0)}


def test_equal_sizes_give_eq22_and_no_pressure_diffusion_gives_no_segregation():
    """Equal sizes: ln(n1/n2) has slope -(1 - m)/T at any density (Eqs. 21-22); without the
    gravity (pressure-diffusion) term an isothermal mixture stays uniform; with dT/dz = 0
    temperature diffusion changes nothing."""
    case, theo, meta = _mc_theory([1.0, 1.0], [1.0, 0.5], 2.0)
    slopes = variant_slopes(case, theo, meta, 2.0, 12.0)
    assert slopes["full"] == pytest.approx(-0.25, rel=1e-6)
    assert slopes["no temperature diffusion"] == pytest.approx(-0.25, rel=1e-6)
    assert abs(slopes["no pressure diffusion"]) < 1e-9


def test_unequal_sizes_solved_twice_agree():
    """R = 0.7, m = R^3: the ablation solve (Eq. 27 at beta = 0, constant T) reproduces the
    Eq. 11 table's slope for the no-T-diffusion variant, and the no-p variant is flat."""
    case, theo, meta = _mc_theory([1.0, 0.7], [1.0, 0.343], 1.0, n0=(0.03, 0.04))
    slopes = variant_slopes(case, theo, meta, 2.0, 10.0)
    assert slopes["full"] < -0.3  # large spheres below: ln(n1/n2) falls with height
    assert slopes["no temperature diffusion"] == pytest.approx(slopes["full"], rel=1e-6)
    assert abs(slopes["no pressure diffusion"]) < 1e-9
