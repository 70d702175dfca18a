"""Tests of theory.closures: the one table of thermal-diffusion closures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from theory import _kernels as K
from theory import closures


def test_every_kernel_code_is_one_closure():
    # the CLOSURE_* constants of the kernels and the codes of the table are the same set,
    # each code named once
    kernel = {v for k, v in vars(K).items() if k.startswith("CLOSURE_")}
    codes = [c.code for c in closures.CLOSURES.values() if c.code is not None]
    assert len(codes) == len(set(codes)) and set(codes) == kernel
    assert closures.kernel_closures() == tuple(
        k for k, c in closures.CLOSURES.items() if c.code is not None
    )
    assert next(iter(closures.CLOSURES)) == "enskog"  # the default of every closure=
    for name, c in closures.CLOSURES.items():
        assert c.name == name and c.label and c.reference.startswith("docs/theory.md §")
        # the one chute solver of a closure without kernel code is GHD's, with restitution
        assert (c.code is None) == c.restitution


@pytest.mark.parametrize("name", closures.kernel_closures())
def test_every_kernel_code_has_its_branch(name):
    # a code without a branch gives NaN; every closure of the table has a finite k_T, and
    # B_i = (n/n_i)(A_i + s_i k_T) with that k_T
    n1, n2, r1, r2, m1, m2 = 0.05, 0.12, 1.0, 0.7, 1.0, 0.343
    b = K.bracket_constants(m1, m2)
    code = closures.get(name).code
    kT = K.closure_thermal_diffusion_ratio(n1, n2, r1, r2, m1, m2, b, code)
    assert math.isfinite(kT)
    B1, B2 = K.temperature_coefficients(n1, n2, r1, r2, m1, m2, b, code)
    A1, A2 = K.force_coefficients(n1, n2, r1, r2, m1, m2)
    np.testing.assert_allclose([B1, B2], [A1 + (n1 + n2) * kT / n1, A2 - (n1 + n2) * kT / n2])
    unknown = max(c.code for c in closures.CLOSURES.values() if c.code is not None) + 1
    assert math.isnan(K.closure_thermal_diffusion_ratio(n1, n2, r1, r2, m1, m2, b, unknown))


def test_unknown_names_are_refused_with_the_accepted_ones():
    with pytest.raises(ValueError, match=r"where: closure must be one of \('enskog'"):
        closures.get("jenkins", "where")
    with pytest.raises(ValueError, match="kernel code"):
        closures.get("ghd", kernel=True)
    with pytest.raises(ValueError, match="closure must be one of"):
        closures.get(["enskog"])  # type: ignore[arg-type]
    assert closures.get("ghd").restitution
