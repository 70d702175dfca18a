"""Tests of the configuration packing checks (hardspheres.packing)."""

import math

import pytest

from hardspheres.packing import RANDOM_CLOSE_PACKING, check_mc_packing, mean_volume_fraction


def test_mean_volume_fraction_exact():
    # one unit sphere and one of radius 0.5 in a 2 x 2 x 2 box: (4 pi / 3)(1 + 1/8) / 8
    assert mean_volume_fraction(1, 1, 0.5, 2.0, 2.0) == pytest.approx(4 * math.pi / 3 * 1.125 / 8)


def test_impossible_packing_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match=r"cases\.x.*impossible packing"):
        check_mc_packing(300, 300, 1.0, 10.0, 10.0, where="cases.x")  # nu = 2.5


def test_just_below_close_packing_is_accepted():
    # choose the lid so that nu = 0.99 * RCP
    h = 4 * math.pi / 3 * 600 / (20.0**2 * 0.99 * RANDOM_CLOSE_PACKING)
    assert check_mc_packing(300, 300, 1.0, 20.0, h) == pytest.approx(0.99 * RANDOM_CLOSE_PACKING)


def test_narrow_box_refused():
    with pytest.raises(ValueError, match="box_width"):
        check_mc_packing(1, 1, 1.0, 3.0, 100.0)
