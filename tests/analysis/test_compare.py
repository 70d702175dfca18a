"""Tests of the simulation-vs-theory comparison metrics (analysis.comparison.agreement)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis.comparison.agreement import (
    deviation_in_se,
    interpolate_theory,
    ln_ratio_slope,
    region_agreement,
    well_measured,
)


def synthetic_profile(slope: float, se: float, seed: int, n: int = 60) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    z = np.arange(n) * 0.5 + 0.25
    ln_ratio = 0.3 + slope * z + rng.normal(0.0, se, n)
    n1 = np.full(n, 0.05)
    return pd.DataFrame(
        {
            "z": z,
            "n1": n1,
            "n2": n1 / np.exp(ln_ratio),
            "n1_se": 0.1 * n1,
            "n2_se": 0.1 * n1 / np.exp(ln_ratio),
            "ln_ratio": ln_ratio,
            "ln_ratio_se": se,
        }
    )


def test_slope_recovered_within_its_error():
    # Over 200 synthetic profiles the fitted slope falls within 2 SE of the truth ~95 % of the time
    # (binomial: 95 % +- 1.5 %), which checks both the estimate and its standard error.
    hits = 0
    for seed in range(200):
        fit = ln_ratio_slope(synthetic_profile(-0.5, 0.05, seed), max_relative_error=0.3)
        hits += abs(fit["slope"] + 0.5) <= 2 * fit["slope_se"]
    assert 0.90 <= hits / 200 <= 0.99


def test_slope_error_is_not_scaled_by_the_misfit():
    # error bars claimed 5x smaller than the real scatter: chi2/dof ~ 25 is reported as the
    # line's misfit but no longer inflates the SE (no Birge factor): slope_se is the plain WLS SE
    prof = synthetic_profile(-0.5, 0.05, 1)
    honest = ln_ratio_slope(prof, 0.3)
    prof["ln_ratio_se"] = 0.01
    over = ln_ratio_slope(prof, 0.3)
    assert over["chi2_per_dof"] == pytest.approx(25 * honest["chi2_per_dof"], rel=1e-9)
    assert over["slope_se"] == pytest.approx(honest["slope_se"] / 5, rel=1e-9)
    assert over["slope_se"] == over["slope_se_fit"] and over["slope_se_method"] == "wls"


def _blocks_from_slopes(z, block_slopes, intercept=0.3, curvature=0.0):
    """Per-block n1, n2 whose ln(n1/n2) is intercept + M_b z + curvature z^2 exactly."""
    ln = intercept + np.outer(block_slopes, z) + curvature * z**2
    n1 = np.full_like(ln, 0.05)
    return {"z": z, "n1": n1, "n2": n1 / np.exp(ln)}


def _profile_of_blocks(blocks, se):
    """Profile table with the block-mean densities and a given ln_ratio_se."""
    n1, n2 = blocks["n1"].mean(axis=0), blocks["n2"].mean(axis=0)
    return pd.DataFrame(
        {
            "z": blocks["z"],
            "n1": n1,
            "n2": n2,
            "n1_se": 0.01 * n1,
            "n2_se": 0.01 * n2,
            "ln_ratio": np.log(n1 / n2),
            "ln_ratio_se": se,
        }
    )


def test_block_slope_se_matches_the_known_per_block_slope_spread():
    # 10 blocks whose ln(n1/n2) are straight lines with slopes drawn with sd 0.02: the block SE
    # estimates 0.02/sqrt(10) = 0.00632 (times c4 = 0.973, the bias of a sample sd of 10
    # values); its own relative sampling error is 1/sqrt(2 * 9) = 24 %, so the mean of 400
    # repetitions lies within 1.2 % (1 sigma; tolerance 4 %, 3.4 sigma); seed 7 gives 0.963
    # (-1.0 % from c4), spread 23 %, and the scatter of the slopes 1.03 x 0.00632
    nb, sd = 10, 0.02
    z = np.arange(30) * 0.5 + 0.25
    rng = np.random.default_rng(7)
    ses, slopes = [], []
    for _ in range(400):
        blocks = _blocks_from_slopes(z, -0.5 + rng.normal(0.0, sd, nb))
        fit = ln_ratio_slope(_profile_of_blocks(blocks, 0.05), 0.3, blocks=blocks)
        assert fit["slope_se_method"] == "blocks" and fit["n_blocks_used"] == nb
        ses.append(fit["slope_se"])
        slopes.append(fit["slope"])
    ses = np.asarray(ses)
    c4 = 0.9727  # E[s]/sigma for 10 samples
    assert ses.mean() == pytest.approx(c4 * sd / np.sqrt(nb), rel=0.04)
    assert ses.std() / ses.mean() == pytest.approx(1 / np.sqrt(2 * (nb - 1)), rel=0.2)
    # and the SE describes the scatter of the full-window slope about the truth
    assert np.std(slopes) == pytest.approx(sd / np.sqrt(nb), rel=0.1)


def test_curved_profile_with_identical_blocks_has_no_slope_noise():
    # a noiseless curved ln(n1/n2): a straight line misfits badly (chi2/dof >> 1, which the
    # Birge factor would have turned into a large SE), but every block gives the same slope,
    # so the slope's sampling error is 0
    z = np.arange(30) * 0.5 + 0.25
    blocks = _blocks_from_slopes(z, np.full(8, -0.5), curvature=0.02)
    prof = _profile_of_blocks(blocks, 0.01)
    fit = ln_ratio_slope(prof, 0.3, blocks=blocks)
    assert fit["chi2_per_dof"] > 100
    assert fit["slope_se"] < 1e-12
    assert fit["slope_se_fit"] == pytest.approx(ln_ratio_slope(prof, 0.3)["slope_se"])
    assert fit["slope_se_fit"] > 1e-4


def test_blocks_must_match_the_bins():
    z = np.arange(30) * 0.5 + 0.25
    blocks = _blocks_from_slopes(z, np.full(4, -0.5))
    prof = _profile_of_blocks(blocks, 0.05)
    with pytest.raises(ValueError, match="do not match"):
        ln_ratio_slope(prof, 0.3, blocks={**blocks, "z": z + 0.1})


def test_deviation_in_combined_error():
    assert deviation_in_se(1.0, 0.3, 0.0, 0.4) == pytest.approx(2.0)
    assert deviation_in_se(1.0, 0.3, 0.0) == pytest.approx(1.0 / 0.3)
    assert np.isnan(deviation_in_se(1.0, 0.0, 0.0, 0.0))


def test_slope_refuses_too_few_bins():
    with pytest.raises(ValueError, match="usable bins"):
        ln_ratio_slope(synthetic_profile(-0.5, 0.05, 0, n=2), 0.3)


def test_well_measured_drops_noisy_and_empty_bins():
    prof = synthetic_profile(-0.5, 0.05, 0, n=5)
    prof.loc[1, "n1_se"] = prof.loc[1, "n1"]  # 100 % error
    prof.loc[3, "n2"] = 0.0
    assert well_measured(prof, 0.3).tolist() == [True, False, True, False, True]


def test_region_agreement_statistics():
    rng = np.random.default_rng(3)
    z = np.linspace(0.25, 30, 4000)
    truth = 0.1 * np.exp(-z / 5)
    se = 0.05 * truth
    prof = pd.DataFrame({"z": z, "n1": truth + rng.normal(0, se), "n1_se": se})
    theory = pd.DataFrame(
        {"z": np.linspace(0, 31, 3101), "n1": 0.1 * np.exp(-np.linspace(0, 31, 3101) / 5)}
    )
    ok = region_agreement(prof, theory, "n1", np.ones(len(z), bool))
    # Gaussian deviations: chi2 per bin 1 +- sqrt(2/4000) = 0.022; 95.4 % within 2 sigma
    assert ok["chi2_per_bin"] == pytest.approx(1.0, abs=0.1)
    assert ok["frac_within_2se"] == pytest.approx(0.954, abs=0.02)
    theory_biased = theory.assign(n1=theory["n1"] * 1.2)  # a 20 % error is 4 sigma per bin
    bad = region_agreement(prof, theory_biased, "n1", np.ones(len(z), bool))
    assert bad["chi2_per_bin"] > 10
    assert bad["mean_dev"] < -3
    # an honest theory error budget absorbs the bias: 20 % theory error >> 5 % data error
    tolerant = region_agreement(prof, theory_biased, "n1", np.ones(len(z), bool), 0.2)
    assert tolerant["chi2_per_bin"] < 1.5


def test_interpolation_is_nan_outside_the_solved_range():
    theory = pd.DataFrame({"z": [1.0, 2.0, 3.0], "n1": [np.nan, 2.0, 3.0]})
    out = interpolate_theory(theory, np.array([1.5, 2.5, 3.5]), "n1")
    assert np.isnan(out[0]) and out[1] == pytest.approx(2.5) and np.isnan(out[2])


def test_theory_bin_average_of_an_exponential():
    from analysis.comparison.agreement import theory_on_bins

    zt = np.arange(0.0, 20.0, 0.001)
    theory = pd.DataFrame({"z": zt, "n1": np.exp(-0.85 * zt)})
    prof = pd.DataFrame({"z": [5.25, 19.9], "z_lo": [5.0, 19.75], "z_hi": [5.5, 20.05]})
    avg = theory_on_bins(theory, prof, "n1")
    exact = (np.exp(-0.85 * 5.0) - np.exp(-0.85 * 5.5)) / (0.85 * 0.5)
    assert avg[0] == pytest.approx(exact, rel=1e-6)  # trapezoid error (k dz)^2/12 ~ 6e-8
    assert avg[0] / np.exp(-0.85 * 5.25) == pytest.approx(1 + (0.85 * 0.5) ** 2 / 24, rel=1e-3)
    assert np.isnan(avg[1])  # bin sticks out of the solved range


def test_region_agreement_uses_the_propagated_theory_error_when_present():
    """Simulation 1 SE above the theory, theory SE equal to the simulation's: d = 1/sqrt(2)."""
    import numpy as np
    import pandas as pd

    from analysis.comparison.agreement import region_agreement

    z = np.arange(0.25, 5.0, 0.5)
    prof = pd.DataFrame({"z": z, "n1": 2.0 + 0.1 * np.ones_like(z), "n1_se": 0.1})
    theo = pd.DataFrame({"z": np.linspace(0.0, 5.0, 501), "n1": 2.0})
    mask = np.ones(len(z), bool)
    alone = region_agreement(prof, theo, "n1", mask)
    assert np.isclose(alone["chi2_per_bin"], 1.0)
    theo["n1_se"] = 0.1
    both = region_agreement(prof, theo, "n1", mask)
    assert np.isclose(both["chi2_per_bin"], 0.5) and np.isclose(both["mean_dev"], 1 / np.sqrt(2))


def test_weighted_line_reproduces_a_known_slope_and_its_se():
    """The one slope estimator (analysis.comparison.agreement.weighted_line, weights 1/sigma^2): on
    lines with known heteroscedastic Gaussian noise the slopes scatter about the true one with the
    SE it
    reports, and that SE is below the unweighted fit's scatter (Gauss-Markov)."""
    from analysis.comparison.agreement import line_slope, weighted_line

    rng = np.random.default_rng(12)
    z = np.linspace(1.0, 20.0, 25)
    sigma = 0.02 * np.exp(z / 8.0)  # noisier high in the bed, as a thinning profile
    w = 1.0 / sigma**2
    draws = [
        weighted_line(z, 0.3 - 0.25 * z + sigma * rng.standard_normal(z.size), w)
        for _ in range(4000)
    ]
    slopes = np.array([d["slope"] for d in draws])
    se = draws[0]["slope_se"]
    assert {d["slope_se"] for d in draws} == {se}  # the SE depends on the errors only
    assert np.mean(slopes) == pytest.approx(-0.25, abs=4 * se / np.sqrt(slopes.size))
    assert np.std(slopes, ddof=1) / se == pytest.approx(1.0, abs=0.05)
    assert np.median([d["chi2_per_dof"] for d in draws]) == pytest.approx(1.0, abs=0.1)
    ols_scatter = np.std(
        [
            weighted_line(z, -0.25 * z + sigma * rng.standard_normal(z.size), np.ones(z.size))[
                "slope"
            ]
            for _ in range(2000)
        ],
        ddof=1,
    )
    assert se < 0.8 * ols_scatter
    # a theory line at the simulation's bins with the simulation's weights: the same estimator
    theory = pd.DataFrame({"z": np.linspace(0.0, 22.0, 100)})
    theory["ln_ratio"] = 0.1 - 0.2 * theory["z"] + 0.004 * theory["z"] ** 2  # curved
    fit = {"z_used": z.tolist(), "weights": w.tolist()}
    want = weighted_line(z, np.interp(z, theory["z"], theory["ln_ratio"]), w)["slope"]
    assert line_slope(theory, 0.0, 22.0, fit) == want
    assert line_slope(theory, 0.0, 22.0) != pytest.approx(want, rel=1e-3)  # equal weights differ
