"""Tests of analysis.comparison.predict: boundary densities from a profile table, isothermal
prediction."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from analysis.comparison.predict import boundary_densities, isothermal_prediction


def barometric_table(n10: float, n20: float, m2: float, T: float, rel_se: float = 0.05):
    z = np.arange(0.25, 40, 0.5)
    n1, n2 = n10 * np.exp(-z / T), n20 * np.exp(-m2 * z / T)
    return pd.DataFrame({"z": z, "n1": n1, "n2": n2, "n1_se": rel_se * n1, "n2_se": rel_se * n2})


def test_boundary_densities_exact_on_exponential_profile():
    # ln n is linear in z, so the windowed straight-line fit is exact at any z0 between bins
    prof = barometric_table(1e-3, 2e-3, 0.5, 1.0)
    n0, se = boundary_densities(prof, 5.1, 1.0)
    assert n0 == pytest.approx([1e-3 * np.exp(-5.1), 2e-3 * np.exp(-2.55)], rel=1e-10)
    # four bins of 5 % error each: SE of the intercept at the window centre ~ 5 %/sqrt(4)
    assert se / n0 == pytest.approx([0.025, 0.025], rel=0.15)


def test_boundary_densities_refuse_empty_window():
    prof = barometric_table(1e-3, 2e-3, 0.5, 1.0)
    prof.loc[prof["z"] > 3, "n2"] = 0.0
    with pytest.raises(ValueError, match="species 2"):
        boundary_densities(prof, 10.0, 1.0)


def test_dilute_prediction_is_barometric(tmp_path):
    # nu ~ 4e-5: the BMCSL theory reduces to the ideal gas, n_i = n_i0 exp(-m_i (z - z0)/T) (Eq. 14)
    T, m2 = 2.0, 0.5
    prof = barometric_table(1e-5, 1e-5, m2, T)
    prof.to_csv(tmp_path / "p.csv", index=False)
    table = isothermal_prediction(
        tmp_path / "p.csv",
        tmp_path / "t.csv",
        tmp_path / "t.json",
        radii=[1.0, 1.0],
        masses=[1.0, m2],
        temperature=T,
        z0=5.0,
        z0_window=1.0,
        z_max=30.0,
    )
    expect1 = 1e-5 * np.exp(-table["z"] / T)
    expect2 = 1e-5 * np.exp(-m2 * table["z"] / T)
    assert table["n1"].to_numpy() == pytest.approx(expect1.to_numpy(), rel=1e-3)
    assert table["n2"].to_numpy() == pytest.approx(expect2.to_numpy(), rel=1e-3)
    # Eq. 21: exact number-ratio line, slope -(1 - m2)/T
    slope = np.polyfit(table["z"], table["ln_ratio_eq21"], 1)[0]
    assert slope == pytest.approx(-(1 - m2) / T, rel=1e-12)
    meta = json.loads((tmp_path / "t.json").read_text())
    assert meta["truncated_below"] is None and meta["z0"] == 5.0


def test_dense_bottom_is_truncated_not_failed(tmp_path):
    # boundary densities give nu = 0.45 at z0 = 5; going down at T = 0.05 the bed reaches close
    # packing near z = 3.2, so the table must hold NaN below it and finite values above it
    n = 0.45 / (4 * np.pi / 3) / 2
    z = np.arange(0.25, 20, 0.5)
    prof = pd.DataFrame({"z": z, "n1": n * np.exp(-(z - 5)), "n2": n * np.exp(-(z - 5))})
    prof["n1_se"], prof["n2_se"] = 0.05 * prof["n1"], 0.05 * prof["n2"]
    prof.to_csv(tmp_path / "p.csv", index=False)
    table = isothermal_prediction(
        tmp_path / "p.csv",
        tmp_path / "t.csv",
        tmp_path / "t.json",
        radii=[1.0, 1.0],
        masses=[1.0, 0.5],
        temperature=0.05,
        z0=5.0,
        z0_window=1.0,
        z_max=20.0,
    )
    meta = json.loads((tmp_path / "t.json").read_text())
    assert meta["truncated_below"] is not None and 3.0 < meta["truncated_below"] < 3.5
    below = table["z"] < meta["truncated_below"]
    assert table.loc[below, "n1"].isna().all()
    assert np.isfinite(table.loc[~below, "n1"]).all()
    assert table.loc[~below, "nu"].max() <= 0.64 + 1e-9


def test_slab_volume_fraction_uniform_and_exponential():
    from analysis.comparison.predict import slab_volume_fraction

    z = np.arange(0.0, 40.0, 0.01)
    # uniform centres: the smeared volume fraction equals (4 pi/3) sum n_i R_i^3 away from the ends
    n = np.vstack([np.full_like(z, 0.02), np.full_like(z, 0.05)])
    nu = slab_volume_fraction(z, n, [1.0, 0.5])
    assert nu[1000:3000] == pytest.approx(4 * np.pi / 3 * (0.02 + 0.05 * 0.125), rel=1e-12)
    # n = e^{-kz}: smearing over the sphere gives the factor 3 (x cosh x - sinh x) / x^3, x = kR
    k, r = 0.85, 1.0
    n = np.vstack([np.exp(-k * z), np.zeros_like(z)])
    x = k * r
    factor = 3 * (x * np.cosh(x) - np.sinh(x)) / x**3  # = 1 + x^2/10 + ... = 1.0735
    ratio = slab_volume_fraction(z, n, [r, 0.5])[1000:3000] / (4 * np.pi / 3 * n[0, 1000:3000])
    # grid quadrature of the kernel: error O(dz^2 k^2) ~ 1e-5
    assert ratio == pytest.approx(factor, rel=1e-4)


def test_boundary_parabola_exact_on_gaussian_log_profile():
    # ln n quadratic in z (a curved profile): the five-bin parabola fit is exact, a line is not
    z = np.arange(0.25, 20, 0.5)
    n = 0.05 * np.exp(-0.3 * (z - 7) - 0.02 * (z - 7) ** 2)
    prof = pd.DataFrame({"z": z, "n1": n, "n2": n, "n1_se": 0.01 * n, "n2_se": 0.01 * n})
    n0, _ = boundary_densities(prof, 7.1, 1.5)
    assert n0 == pytest.approx(0.05 * np.exp(-0.03 - 0.0002), rel=1e-10)


# --------------------------------------------------------------------------- chute, effective T
def _chute_table(a: float, b: float, rel_se: float = 0.02):
    """A profile table that the chute theory itself produces for T = a + b z (R = 0.7, beta 24)."""
    from theory.equilibrium import chute_profile
    from theory.fits import LinearTemperature

    z = np.arange(0.25, 14.0, 0.5)
    radii, masses = [1.0, 0.7], [1.0, 0.343]
    n = chute_profile(z, 6.0, [0.02, 0.04], radii, masses, LinearTemperature(a, b), beta_deg=24.0)
    t = a + b * z
    return (
        pd.DataFrame(
            {
                "z": z,
                "n1": n[0],
                "n2": n[1],
                "n1_se": rel_se * n[0],
                "n2_se": rel_se * n[1],
                "ln_ratio": np.log(n[0] / n[1]),
                "ln_ratio_se": np.full(z.size, rel_se * np.sqrt(2.0)),
                "T": t,
                "T_se": 0.01 * t,
            }
        ),
        radii,
        masses,
    )


def _predict(tmp_path, prof, radii, masses, mode):
    from analysis.comparison.predict import chute_prediction

    prof.to_csv(tmp_path / "p.csv", index=False)
    main = chute_prediction(
        tmp_path / "p.csv",
        tmp_path / "t.csv",
        tmp_path / "v.csv",
        tmp_path / "t.json",
        radii=radii,
        masses=masses,
        density_ratio=1.0,
        beta_deg=24.0,
        temperature_mode=mode,
        z0=6.0,
        z_max=14.0,
        max_relative_error=0.3,
        fit_z_min=2.0,
    )
    return main, json.loads((tmp_path / "t.json").read_text()), pd.read_csv(tmp_path / "v.csv")


def test_effective_linear_temperature_recovers_the_temperature_that_made_the_profile(tmp_path):
    # the data are the theory's own profile for T = 0.8 + 0.05 z: the fit must find a and b
    # (up to the layer-mean boundary densities, which differ from n_i(z0) at second order)
    prof, radii, masses = _chute_table(0.8, 0.05)
    _, meta, variants = _predict(tmp_path, prof, radii, masses, "effective_linear")
    eff = meta["effective_temperature"]
    assert eff["a"] == pytest.approx(0.8, rel=0.03) and eff["b"] == pytest.approx(0.05, rel=0.1)
    # the elastic GHD variant (no species temperatures in this table: no measured-ratio one)
    assert set(variants["variant"]) == {"effective T", "measured T", "ghd, HCS T1/T2"}
    # T(z) is exactly linear, so the quadratic fit of the measured T is too
    c = meta["temperature_fit"]["coefficients"]
    assert c == pytest.approx([0.8, 0.05, 0.0], abs=1e-6)


def test_effective_linear_fit_failure_is_reported_not_fatal(tmp_path, monkeypatch):
    # a bed the fluid theory cannot describe with any linear T (e.g. nu ~ 0.6 with strong
    # segregation) keeps its measured-T line, and the record says why the fit is missing
    import analysis.comparison.predict as predict

    def failing(*args, **kwargs):
        raise ValueError("fit_linear_effective_temperature: a trial profile failed")

    monkeypatch.setattr(predict, "fit_linear_effective_temperature", failing)
    prof, radii, masses = _chute_table(0.8, 0.05)
    main, meta, variants = _predict(tmp_path, prof, radii, masses, "effective_linear")
    assert "trial profile failed" in meta["effective_temperature"]["fit_failed"]
    assert set(variants["variant"]) == {"measured T", "ghd, HCS T1/T2"}
    assert np.isfinite(main["ln_ratio"]).sum() > 10


def test_elastic_ghd_variant_is_the_none_closure(tmp_path):
    """At e = 1 the GHD variant with the measured T is the paper's theory with k_T = 0: its
    slope equals the "none" closure's with the same T fit (a theory identity, not a fit)."""
    prof, radii, masses = _chute_table(0.8, 0.05)
    _, meta, variants = _predict(tmp_path, prof, radii, masses, "measured")
    from analysis.comparison.predict import chute_prediction

    chute_prediction(
        tmp_path / "p.csv", tmp_path / "t2.csv", tmp_path / "v2.csv", tmp_path / "t2.json",
        radii=radii, masses=masses, density_ratio=1.0, beta_deg=24.0,
        temperature_mode="measured", z0=6.0, z_max=14.0, max_relative_error=0.3,
        fit_z_min=2.0, closure="none",
    )  # fmt: skip
    none = json.loads((tmp_path / "t2.json").read_text())
    assert meta["variant_slopes"]["ghd, HCS T1/T2"] == pytest.approx(
        none["variant_slopes"]["full"], rel=1e-6
    )
    assert meta["ghd_failed"] == {} and meta["restitution"] == [[1.0, 1.0], [1.0, 1.0]]


def test_temperature_ratio_comparison():
    """Bulk T1/T2: the pair-weighted mean of the bins' ratios with its propagated SE, and the
    HCS prediction at the (smoothed) densities with the same weights."""
    from analysis.comparison.predict import temperature_ratio_comparison
    from theory import ghd

    prof = pd.DataFrame(
        {
            "z": [1.0, 4.0],
            "n1": [0.02, 0.01],
            "n2": [0.02, 0.03],
            "T1": [1.2, 1.1],
            "T1_se": [0.02, 0.02],
            "T2": [1.0, 0.9],
            "T2_se": [0.01, 0.01],
        }
    )
    out = temperature_ratio_comparison(prof, [1.0, 1.0], [2.0, 1.0], 0.8)
    w = np.array([0.02 * 0.02 / 0.04, 0.01 * 0.03 / 0.04])
    r = np.array([1.2 / 1.0, 1.1 / 0.9])
    r_se = r * np.hypot([0.02 / 1.2, 0.02 / 1.1], [0.01 / 1.0, 0.01 / 0.9])
    assert out["measured"] == pytest.approx(np.sum(w * r) / w.sum(), rel=1e-12)
    assert out["measured_se"] == pytest.approx(np.sqrt(np.sum((w * r_se) ** 2)) / w.sum())
    # bins 3 R1 apart: the 2 R1 running mean leaves each bin's own densities
    want = ghd.homogeneous_cooling_state(
        [[0.02, 0.02], [0.01, 0.03]], [1.0, 1.0], [2.0, 1.0], 0.8
    ).ratio
    assert out["predicted"] == pytest.approx(np.sum(w * want) / w.sum(), rel=1e-12)
    assert out["predicted"] > 1.0  # the heavier species is hotter
    # no species temperatures: NaN, and the measured-ratio variant is then left out
    nan = temperature_ratio_comparison(prof.drop(columns=["T1", "T2"]), [1.0, 1.0], [2.0, 1.0], 0.8)
    assert np.isnan(nan["measured"])
