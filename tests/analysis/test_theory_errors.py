"""Input errors of the theory propagated into its profiles and slopes (analysis.comparison.predict).

The delta method (granseg.stats.delta_method, analysis.comparison.predict.theory_errors) is checked
against an analytic answer (equal sizes, where ln(n1/n2) is linear in z and in ln n_i0) and
against draws of the inputs from their Gaussian pushed through the solver
(theory.ablations.chute_variants).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_rgb

from analysis.comparison.agreement import line_slope
from analysis.comparison.predict import SE_COLUMNS, chute_prediction, isothermal_prediction
from analysis.report.plotting import plot_number_density, plot_number_ratio, plot_theory_profiles
from granseg.stats import delta_method
from theory.ablations import chute_variants
from theory.equilibrium import chute_profile
from theory.fits import PolynomialTemperature

N_DRAWS = 400
#: 3.5 standard errors of a sample standard deviation of N_DRAWS Gaussian draws
#: (relative SE of a std: 1/sqrt(2(N-1))).
SAMPLING_TOL = 3.5 / math.sqrt(2 * (N_DRAWS - 1))
#: Second-order terms the linearisation drops: relative size ~ c (sigma/x)^2 with c = O(1)
#: (c = 4 for the std of 1/T, which ln(n1/n2) goes like); the inputs below have relative errors
#: of at most 6 % (asserted), so 4 * 0.06^2 = 0.014 < 0.02.
NONLINEAR_TOL = 0.02
MAX_INPUT_REL_ERROR = 0.06
BETA = 24.0
Z0 = 6.0


# --------------------------------------------------------------------------- delta_method
def test_delta_method_is_exact_for_a_linear_map():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(5, 3))
    b = rng.normal(size=5)
    L = rng.normal(size=(3, 3))
    cov = L @ L.T
    x = np.array([1.0, -2.0, 0.0])  # x_3 = 0: the step is relative to its SE
    y, jac, cov_y = delta_method(lambda v: a @ v + b, x, cov)
    assert y == pytest.approx(a @ x + b, rel=1e-12)
    assert jac == pytest.approx(a, rel=1e-8, abs=1e-10)
    assert cov_y == pytest.approx(a @ cov @ a.T, rel=1e-8, abs=1e-10)
    _, _, var = delta_method(lambda v: a @ v + b, x, cov, full=False)
    assert var == pytest.approx(np.diag(a @ cov @ a.T), rel=1e-8)


def test_delta_method_fixed_input_and_nonfinite_outputs():
    # an input that is 0 with no error is not shifted; an output NaN at x gives NaN variance
    def f(v):
        return np.array([v[0] ** 2, np.nan, v[1] * v[0]])

    y, jac, var = delta_method(f, [3.0, 0.0], np.diag([0.1**2, 0.0]), full=False)
    assert jac[:, 1][[0, 2]].tolist() == [0.0, 0.0]
    assert var[0] == pytest.approx((2 * 3.0 * 0.1) ** 2, rel=1e-8)
    assert np.isnan(var[1]) and var[2] == 0.0
    with pytest.raises(ValueError, match="shape"):
        delta_method(f, [3.0, 0.0], np.eye(3))


# --------------------------------------------------------------------------- isothermal, exact
def _iso_table(n10, n20, m2, T, rel_se=0.04):
    z = np.arange(0.25, 30, 0.5)
    n1, n2 = n10 * np.exp(-(z - 5) / T), n20 * np.exp(-m2 * (z - 5) / T)
    return pd.DataFrame({"z": z, "n1": n1, "n2": n2, "n1_se": rel_se * n1, "n2_se": rel_se * n2})


def _isothermal(tmp_path, prof, T, m2):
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
        z_max=25.0,
    )
    return table, json.loads((tmp_path / "t.json").read_text())


def test_isothermal_equal_sizes_ln_ratio_se_is_analytic(tmp_path):
    # equal sizes, isothermal: ln(n1/n2) = ln(n10/n20) - (m1 - m2)(z - z0)/T exactly (Eq. 21),
    # also in a dense bed (nu(z0) = 0.25, 0.35 at the bottom), so its SE is
    # sqrt((se1/n10)^2 + (se2/n20)^2) at every height
    T, m2 = 1.0, 0.5
    n = 0.25 / (4 * np.pi / 3)
    table, meta = _isothermal(tmp_path, _iso_table(0.4 * n, 0.6 * n, m2, T), T, m2)
    (n10, n20), (se1, se2) = meta["n0"], meta["n0_se"]
    ok = np.isfinite(table["ln_ratio"]).to_numpy()
    assert ok.sum() > 300 and table["nu"].max() > 0.33
    assert table["ln_ratio"][ok].to_numpy() == pytest.approx(
        table["ln_ratio_eq21"][ok].to_numpy(), rel=1e-6, abs=1e-8
    )
    expected = math.hypot(se1 / n10, se2 / n20)
    assert table["ln_ratio_se"][ok].to_numpy() == pytest.approx(expected, rel=1e-4)
    # at z0 the profile is its boundary value: n_i(z0) = n_i0 whatever the other density
    i0 = int(np.argmin(np.abs(table["z"] - 5.0)))
    assert table.loc[i0, "n1_se"] == pytest.approx(se1, rel=1e-4)
    assert table.loc[i0, "n2_se"] == pytest.approx(se2, rel=1e-4)
    # away from z0 the dense bed couples the species (n1 depends on n20 as well, and the bed
    # below is compressed less than in proportion): the relative error is not the ideal gas's
    # se1/n10 (0.02 here; 0.008 at the bottom)
    assert abs(table.loc[0, "n1_se"] / table.loc[0, "n1"] / (se1 / n10) - 1) > 0.2
    assert meta["error_propagation"]["relative_step"] == 1e-4
    assert list(table.columns[-3:]) == list(SE_COLUMNS)


def test_isothermal_se_is_nan_where_the_theory_is_truncated(tmp_path):
    # the downward branch reaches close packing near z = 3.2 (as in test_predict): no value, no SE
    n = 0.45 / (4 * np.pi / 3) / 2
    z = np.arange(0.25, 20, 0.5)
    prof = pd.DataFrame({"z": z, "n1": n * np.exp(-(z - 5)), "n2": n * np.exp(-(z - 5))})
    prof["n1_se"], prof["n2_se"] = 0.05 * prof["n1"], 0.05 * prof["n2"]
    table, meta = _isothermal(tmp_path, prof, 0.05, 0.5)
    for value, se in (("n1", "n1_se"), ("n2", "n2_se"), ("ln_ratio", "ln_ratio_se")):
        assert (np.isnan(table[value]) <= np.isnan(table[se])).all()
        assert np.isfinite(table.loc[table["z"] > meta["truncated_below"] + 0.2, se]).all()


# --------------------------------------------------------------------------- chute cases
def _chute_profiles(radii, masses, temperature, n0, rel_se, t_rel_se, ln_ratio_se=None):
    """Profiles the chute theory itself produces for ``temperature`` (beta = 24, z0 = 6)."""
    z = np.arange(0.25, 14.0, 0.5)
    n = chute_profile(z, Z0, n0, radii, masses, temperature, beta_deg=BETA)
    t = temperature(z)[0]
    lr_se = rel_se * np.sqrt(2.0) if ln_ratio_se is None else ln_ratio_se
    return pd.DataFrame(
        {
            "z": z,
            "n1": n[0],
            "n2": n[1],
            "n1_se": rel_se * n[0],
            "n2_se": rel_se * n[1],
            "ln_ratio": np.log(n[0] / n[1]),
            "ln_ratio_se": np.full(z.size, lr_se),
            "T": t,
            "T_se": t_rel_se * t,
        }
    )


def _chute(tmp_path, prof, radii, masses, mode, density_ratio):
    prof.to_csv(tmp_path / "p.csv", index=False)
    main = chute_prediction(
        tmp_path / "p.csv",
        tmp_path / "t.csv",
        tmp_path / "v.csv",
        tmp_path / "t.json",
        radii=radii,
        masses=masses,
        density_ratio=density_ratio,
        beta_deg=BETA,
        temperature_mode=mode,
        z0=Z0,
        z_max=14.0,
        max_relative_error=0.3,
        fit_z_min=2.0,
    )
    variants = pd.read_csv(tmp_path / "v.csv")
    return main, variants, json.loads((tmp_path / "t.json").read_text())


def _draws(meta, variants, radii, masses, t_inputs, seed):
    """Per variant: the (N_DRAWS, 3, m) draws of (n1, n2, ln_ratio) and the N_DRAWS slopes.

    ``t_inputs``: variant -> (flags (temperature_diffusion, pressure_diffusion), coefficient
    mean, coefficient covariance). The inputs are drawn from the Gaussian of the propagation:
    n_i0 independent, the temperature coefficients from their fit covariance.
    """
    rng = np.random.default_rng(seed)
    n0, n0_se = np.asarray(meta["n0"]), np.asarray(meta["n0_se"])
    z_lo, z_hi = meta["variant_slopes_z_range"]
    n0_draws = n0 + n0_se * rng.standard_normal((N_DRAWS, 2))
    out = {}
    for label, ((tdiff, pdiff), mean, cov) in t_inputs.items():
        z = variants.loc[variants["variant"] == label, "z"].to_numpy()
        coef = rng.multivariate_normal(mean, cov, size=N_DRAWS)
        prof, slopes = [], []
        for nd, c in zip(n0_draws, coef, strict=True):
            spec = {label: (PolynomialTemperature(tuple(c)), tdiff, pdiff)}
            t = chute_variants(z, Z0, nd, radii, masses, BETA, spec, "enskog")
            prof.append(t[["n1", "n2", "ln_ratio"]].to_numpy().T)
            # the sidecar's estimator: the simulation's bins and weights
            # (analysis.comparison.agreement)
            slopes.append(line_slope(t, z_lo, z_hi, meta["variant_slopes_bins"]))
        out[label] = (np.array(prof), np.array(slopes))
    return out


def _compare(variants, draws):
    """Largest |sampled std / linearised SE - 1| over the heights, per column and variant."""
    worst = {}
    for label, (prof, _) in draws.items():
        g = variants[variants["variant"] == label]
        sd = prof.std(axis=0, ddof=1)  # (3, m); NaN where a draw has no solution
        for j, col in enumerate(SE_COLUMNS):
            se = g[col].to_numpy()
            ok = np.isfinite(sd[j]) & np.isfinite(se)
            assert ok.sum() > 100
            worst[(label, col)] = float(np.max(np.abs(sd[j][ok] / se[ok] - 1.0)))
    return worst


def _input_rel_errors(meta, z):
    """Relative errors of n_i0 and of the measured T on the grid (the linearisation scale)."""
    fit = meta["temperature_fit"]
    V = np.vander(np.asarray(z), len(fit["coefficients"]), increasing=True)
    t = V @ np.asarray(fit["coefficients"])
    t_se = np.sqrt(np.einsum("ij,jk,ik->i", V, np.asarray(fit["covariance"]), V))
    return max(*(np.asarray(meta["n0_se"]) / np.asarray(meta["n0"])), float(np.max(t_se / t)))


@pytest.fixture(scope="module")
def measured_case(tmp_path_factory):
    # size segregation, R = 0.7 (m2 = 0.343), quadratic T; T errors of 8 % per bin so that the
    # temperature fit matters beside n_i0 (about 2.5 %)
    radii, masses = [1.0, 0.7], [1.0, 0.343]
    temperature = PolynomialTemperature((0.8, 0.05, -0.002))
    prof = _chute_profiles(radii, masses, temperature, [0.02, 0.04], 0.05, 0.08)
    tmp = tmp_path_factory.mktemp("measured")
    main, variants, meta = _chute(tmp, prof, radii, masses, "measured", 1.0)
    fit = meta["temperature_fit"]
    t_inputs = {
        "full": ((True, True), fit["coefficients"], fit["covariance"]),
        "no pressure diffusion": ((True, False), fit["coefficients"], fit["covariance"]),
    }
    return main, variants, meta, _draws(meta, variants, radii, masses, t_inputs, seed=7)


@pytest.fixture(scope="module")
def effective_case(tmp_path_factory):
    # density segregation, equal sizes, rho = 0.5, constant T = 1: the effective T comes from the
    # simulated slope; ln_ratio_se = 0.3 per bin gives it an error of a few per cent
    radii, masses = [1.0, 1.0], [1.0, 0.5]
    temperature = PolynomialTemperature((1.0, 0.01))
    prof = _chute_profiles(radii, masses, temperature, [0.02, 0.02], 0.05, 0.05, ln_ratio_se=0.3)
    tmp = tmp_path_factory.mktemp("effective")
    main, variants, meta = _chute(tmp, prof, radii, masses, "effective_constant", 0.5)
    eff, fit = meta["effective_temperature"], meta["temperature_fit"]
    t_inputs = {
        "effective T": ((True, True), [eff["value"]], [[eff["standard_error"] ** 2]]),
        "measured T": ((True, True), fit["coefficients"], fit["covariance"]),
    }
    return main, variants, meta, _draws(meta, variants, radii, masses, t_inputs, seed=11)


@pytest.mark.parametrize("case", ["measured_case", "effective_case"])
def test_linearised_se_matches_draws_of_the_inputs(case, request):
    main, variants, meta, draws = request.getfixturevalue(case)
    assert _input_rel_errors(meta, main["z"]) < MAX_INPUT_REL_ERROR
    if case == "effective_case":
        eff = meta["effective_temperature"]
        assert 0.02 < eff["standard_error"] / eff["value"] < MAX_INPUT_REL_ERROR
    worst = _compare(variants, draws)
    assert max(worst.values()) < SAMPLING_TOL + NONLINEAR_TOL, worst


@pytest.mark.parametrize("case", ["measured_case", "effective_case"])
def test_slope_se_matches_the_spread_of_the_draws_slopes(case, request):
    _, _, meta, draws = request.getfixturevalue(case)
    assert set(meta["variant_slopes_se"]) == set(meta["variant_slopes"])
    for label, (_, slopes) in draws.items():
        se = meta["variant_slopes_se"][label]
        assert np.std(slopes, ddof=1) / se == pytest.approx(1.0, abs=SAMPLING_TOL + NONLINEAR_TOL)
        # the draws scatter about the central slope (bias of second order)
        assert np.mean(slopes) == pytest.approx(meta["variant_slopes"][label], abs=4 * se / 20)


def test_effective_constant_T_slope_se_is_the_simulated_slope_se(effective_case):
    # equal sizes at constant T: ln(n1/n2) = ln(n10/n20) + M (z - z0) with M = -(1-rho)cos(beta)/T
    # exactly and T = -(1-rho)cos(beta)/M_sim, so the theory slope is M_sim, its SE that of
    # M_sim, independent of n_i0, and ln_ratio_se(z)^2 = (se1/n10)^2 + (se2/n20)^2 + (z-z0)^2 se_M^2
    main, variants, meta, _ = effective_case
    sim = meta["ln_ratio_slope"]
    assert meta["variant_slopes"]["effective T"] == pytest.approx(sim["slope"], rel=1e-6)
    assert meta["variant_slopes_se"]["effective T"] == pytest.approx(sim["slope_se"], rel=1e-4)
    (n10, n20), (se1, se2) = meta["n0"], meta["n0_se"]
    g = variants[variants["variant"] == "effective T"]
    expected = np.sqrt((se1 / n10) ** 2 + (se2 / n20) ** 2 + ((g["z"] - Z0) * sim["slope_se"]) ** 2)
    assert g["ln_ratio_se"].to_numpy() == pytest.approx(expected.to_numpy(), rel=1e-4)
    # the main table is the first variant's, with its SE columns at the end
    assert list(main.columns[-3:]) == list(SE_COLUMNS)
    assert main["ln_ratio_se"].to_numpy() == pytest.approx(g["ln_ratio_se"].to_numpy(), rel=1e-12)


def test_sidecar_records_the_linear_effective_temperature_covariance(tmp_path):
    radii, masses = [1.0, 0.7], [1.0, 0.343]
    prof = _chute_profiles(
        radii, masses, PolynomialTemperature((0.8, 0.05)), [0.02, 0.04], 0.02, 0.01
    )
    _, variants, meta = _chute(tmp_path, prof, radii, masses, "effective_linear", 1.0)
    eff = meta["effective_temperature"]
    cov = np.asarray(eff["covariance"])
    assert np.sqrt(np.diag(cov)) == pytest.approx([eff["a_se"], eff["b_se"]], rel=1e-12)
    # the paper's two lines and the (elastic, no T1/T2 in the table) GHD variant
    assert set(meta["variant_slopes_se"]) == {"effective T", "measured T", "ghd, HCS T1/T2"}
    assert all(np.isfinite(v) and v > 0 for v in meta["variant_slopes_se"].values())
    assert np.isfinite(variants["ln_ratio_se"]).all()


# --------------------------------------------------------------------------- figures: bands
def _bands(ax):
    return [c for c in ax.collections if c.get_gid() == "theory_band"]


def _theory(with_se: bool):
    z = np.linspace(1, 10, 50)
    th = pd.DataFrame({"z": z, "n1": np.exp(-z), "n2": np.exp(-z / 2)})
    th["ln_ratio"] = np.log(th["n1"] / th["n2"])
    if with_se:
        th["n1_se"], th["n2_se"] = 0.05 * th["n1"], 0.05 * th["n2"]
        th["ln_ratio_se"] = np.where(z < 2, np.nan, 0.07)
    return th


def test_theory_lines_get_bands_only_with_se_columns():
    prof = _theory(False).assign(n1_se=0.01, n2_se=0.01, ln_ratio_se=0.02)
    assert len(_bands(plot_number_density(prof, _theory(True)))) == 2
    assert not _bands(plot_number_density(prof, _theory(False)))
    ax = plot_number_ratio([("a", prof, {"x": _theory(True), "y": _theory(False)})])
    (band,) = _bands(ax)
    # the band is ln_ratio ± SE where the SE is finite, in the line's colour
    verts = band.get_paths()[0].vertices
    assert verts[:, 0].min() >= 2.0 - 1e-9
    line = next(ln for ln in ax.get_lines() if ln.get_gid() == "theory")
    assert np.allclose(band.get_facecolor()[0][:3], to_rgb(line.get_color()))
    assert band.get_alpha() == pytest.approx(0.25)
    ax = plot_theory_profiles({"full": _theory(True)}, ("n1", "n2"), ("1", "2"))
    assert len(_bands(ax)) == 2
    assert not _bands(plot_theory_profiles({"full": _theory(False)}, ("ln_ratio",), ("r",)))


def test_a_perturbed_input_without_a_solution_leaves_the_errors_undetermined():
    """A temperature parameter whose SE exceeds its value: one finite-difference step makes the
    solve impossible (as for a degenerate effective-T fit); the SE is NaN, not an exception."""
    import numpy as np

    from analysis.comparison.predict import theory_errors

    z = np.linspace(0.0, 5.0, 11)

    def solve(n0, theta):
        if theta[0] <= 0:  # T <= 0 somewhere: no fluid solution
            raise ValueError("chute_profile: the temperature profile gives T <= 0")
        return np.vstack([n0[0] * np.exp(-z / theta[0]), n0[1] * np.exp(-0.5 * z / theta[0])])

    errors, slope_se = theory_errors(
        solve, z, np.array([0.1, 0.1]), np.array([0.001, 0.001]),
        t_params=np.array([1e-6]), t_cov=np.array([[1.0]]), slope_range=(0.0, 5.0),
    )  # fmt: skip
    assert np.isnan(errors["n1_se"]).all() and np.isnan(slope_se)
    # and with a small error the same solve propagates: ln ratio slope -1/(2 T)
    errors, slope_se = theory_errors(
        solve, z, np.array([0.1, 0.1]), np.array([0.001, 0.001]),
        t_params=np.array([1.0]), t_cov=np.array([[1e-4]]), slope_range=(0.0, 5.0),
    )  # fmt: skip
    assert np.isclose(slope_se, 0.5 * 1e-2, rtol=1e-3)  # |dM/dT| sigma_T = 0.5 * 0.01


def test_sidecar_slopes_are_the_figures_estimator(measured_case):
    """theory.json's variant_slopes are analysis.comparison.agreement.line_slope at the
    simulation's bins with
    its weights: the figures' and claims' estimator, not a second unweighted one."""
    _, variants, meta, _ = measured_case
    bins = meta["variant_slopes_bins"]
    assert bins and len(bins["z_used"]) == len(bins["weights"]) >= 3
    z_lo, z_hi = meta["variant_slopes_z_range"]
    assert (z_lo, z_hi) == (min(bins["z_used"]), max(bins["z_used"]))
    for label, slope in meta["variant_slopes"].items():
        g = variants[variants["variant"] == label]
        assert slope == line_slope(g, z_lo, z_hi, bins)
