"""Tests of the configuration packing checks (hardspheres.packing)."""

import math

import numpy as np
import pytest

from hardspheres.packing import (
    MC_PACKING_LIMIT,
    check_mc_packing,
    chute_lattice_top,
    mc_lattice_top,
    mean_volume_fraction,
)


def test_mean_volume_fraction_exact():
    # one unit sphere and one of radius 0.5 in a 2 x 2 x 2 box: (4 pi / 3)(1 + 1/8) / 8
    assert mean_volume_fraction(1, 1, 0.5, 2.0, 2.0) == pytest.approx(4 * math.pi / 3 * 1.125 / 8)


def test_impossible_packing_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match=r"cases\.x.*impossible packing"):
        check_mc_packing(300, 300, 1.0, 10.0, 10.0, where="cases.x")  # nu = 2.5


def test_just_below_the_mc_limit_is_accepted_and_above_refused():
    # choose the lid so that nu = 0.99 and 1.01 times the limit run_mc uses
    # (box 20.1 R1: 10 x 10 spheres per lattice layer, six layers, top 12 R1 below either lid)
    h = 4 * math.pi / 3 * 600 / (20.1**2 * 0.99 * MC_PACKING_LIMIT)
    assert check_mc_packing(300, 300, 1.0, 20.1, h) == pytest.approx(0.99 * MC_PACKING_LIMIT)
    with pytest.raises(ValueError, match="impossible packing"):
        check_mc_packing(300, 300, 1.0, 20.1, h * 0.99 / 1.01)


def test_config_and_run_mc_share_one_packing_limit():
    from hardspheres import mc

    assert mc._PACKING_LIMIT is MC_PACKING_LIMIT


def test_mc_lattice_top_is_the_initial_lattice_top():
    # 120 spheres, 4 per row in a box 8.1 wide: 8 layers of 16, top = 2 + 7 * 2 = 16
    from hardspheres.mc import initial_lattice

    assert mc_lattice_top(60, 60, 1.0, 8.1) == pytest.approx(16.0)
    pos, _ = initial_lattice(60, 60, 1.0, 8.1, 16.001, np.random.default_rng(0), nu_start=1.0)
    assert pos[:, 2].max() + 1.0 == pytest.approx(16.0)
    with pytest.raises(ValueError, match="initial lattice"):
        initial_lattice(60, 60, 1.0, 8.1, 15.9, np.random.default_rng(0))


@pytest.mark.parametrize(("rr", "layout", "jitter"), [(0.7, "square", 0.0), (1.0, "hex", 0.5)])
def test_chute_lattice_top_bounds_the_chute_start(rr, layout, jitter):
    from hardspheres.edmd import chute_system

    kw = dict(
        n1=300,
        n2=300,
        radius_ratio=rr,
        density_ratio=1.0,
        restitution=0.9,
        restitution_base=0.9,
        beta_deg=14.0,
        box_width=30.0,
        base_bead_radius=0.5,
        base_layout=layout,
        base_spacing=1.25,
        base_jitter=jitter,
    )
    top = chute_lattice_top(300, 300, rr, 30.0, 0.5, jitter)
    sys_ = chute_system(**kw, lid_height=None, seed=3)
    highest = float((sys_.pos[:, 2] + sys_.radius).max())
    assert highest <= top + 1e-12
    assert highest == pytest.approx(top, abs=0.5 * jitter + 1e-9)
    with pytest.raises(ValueError, match="lid_height"):
        chute_system(**kw, lid_height=top - 0.01, seed=3)


def test_narrow_box_refused():
    with pytest.raises(ValueError, match="box_width"):
        check_mc_packing(1, 1, 1.0, 3.0, 100.0)
