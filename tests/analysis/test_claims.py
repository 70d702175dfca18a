"""Claims table: verdicts follow from the numbers in the run's outputs."""

from __future__ import annotations

import json

import pandas as pd

from analysis.report.claims import claims_html, claims_table, convergence_summary


def _case(name, engine, r=1.0, rho=0.5, mode="measured"):
    return {
        "case": name,
        "engine": engine,
        "radius_ratio": r,
        "density_ratio": rho,
        "theory_temperature": mode,
        "label": name,
    }


def _profiles(tmp_path, name, gap, se, converged=True):
    p = tmp_path / name / "profiles.json"
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(
        json.dumps(
            {
                "converged": converged,
                "convergence": {
                    "gap": {"mean": gap, "se": se},
                    "slope": {"mean": -0.4, "se": 0.01},
                    "reasons": [] if converged else ["gap: drifts"],
                    "tau_seg": 50.0,
                },
            }
        )
    )
    return str(p)


def test_verdicts_are_computed_from_the_numbers(tmp_path):
    cases = [
        _case("mc_ok", "mc"),
        _case("mc_bad", "mc"),
        _case("dem", "dem", mode="effective_constant"),
        _case("dem_small", "dem", r=0.7, rho=1.0),
        _case("dem_nc", "dem", mode="effective_constant"),
    ]
    prof = {
        "mc_ok": _profiles(tmp_path, "mc_ok", -2.0, 0.1),
        "mc_bad": _profiles(tmp_path, "mc_bad", -2.0, 0.1),
        "dem": _profiles(tmp_path, "dem", -1.3, 0.05),
        "dem_small": _profiles(tmp_path, "dem_small", -0.5, 0.05),  # small particles high
        "dem_nc": _profiles(tmp_path, "dem_nc", -1.0, 0.05, converged=False),
    }
    slope = {"quantity": "slope of ln(n1/n2)", "fit_chi2_per_dof": 1.1, "n_bins": 12}
    fig04 = pd.DataFrame(
        [
            {
                **slope,
                "case": "mc_ok",
                "sim_slope": -0.49,
                "sim_slope_se": 0.01,
                "eq22_slope": -0.5,
                "dev_from_eq22_in_se": 1.0,
                "theory_slope": -0.5,
                "dev_from_theory_in_se": 1.0,
            },
            {
                **slope,
                "case": "mc_bad",
                "sim_slope": -0.40,
                "sim_slope_se": 0.01,
                "eq22_slope": -0.5,
                "dev_from_eq22_in_se": 10.0,
                "theory_slope": -0.5,
                "dev_from_theory_in_se": 10.0,
            },
        ]
    )
    fig10 = pd.DataFrame(
        [
            {
                **slope,
                "case": "dem",
                "sim_slope": -0.4,
                "sim_slope_se": 0.02,
                "measured-T slope / simulated slope": 25.0,
                "measured-T slope / simulated slope se": 2.0,
                "T_eff / T_measured": 24.0,
                "T_eff / T_measured se": 2.0,
                "theory_temperature_fitted": True,
            },
            {
                **slope,
                "case": "dem_nc",
                "sim_slope": -0.4,
                "sim_slope_se": 0.02,
                "measured-T slope / simulated slope": 8.0,
                "measured-T slope / simulated slope se": 0.5,
                "T_eff / T_measured": 8.0,
                "T_eff / T_measured se": 0.5,
                "theory_temperature_fitted": True,
            },
        ]
    )
    fig04.to_csv(tmp_path / "fig04.csv", index=False)
    fig10.to_csv(tmp_path / "fig10.csv", index=False)
    figs = [
        {
            "name": "fig04",
            "kind": "number_ratio",
            "paper_figure": 4,
            "csv": str(tmp_path / "fig04.csv"),
        },
        {
            "name": "fig10",
            "kind": "number_ratio",
            "paper_figure": 10,
            "csv": str(tmp_path / "fig10.csv"),
        },
    ]
    t = claims_table(cases, prof, {}, figs)
    v = {(r.claim.split(":")[0][:40], r.cases): r.verdict for r in t.itertuples()}

    def verdict(start, case):
        hits = [val for (c, k), val in v.items() if c.startswith(start) and k == case]
        assert len(hits) == 1, (start, case, v)
        return hits[0]

    assert verdict("isothermal equal sizes", "mc_ok") == "reproduced"
    assert verdict("isothermal equal sizes", "mc_bad").startswith("differs by +20.0%")
    assert verdict("frictional chute", "dem") == "reproduced"  # factor 25 ± 2 > 10
    assert verdict("denser particles sink", "mc_ok") == "reproduced"  # gap -20 SE
    # a refused run keeps its would-be verdict, marked
    nc = t[(t["cases"] == "dem_nc") & t["claim"].str.contains("10x")]["verdict"].iloc[0]
    assert nc.startswith("not converged (differs: factor 8")
    small = t[(t["cases"] == "dem_small")]["verdict"].iloc[0]
    assert small.startswith("differs: opposite sign")
    # claims no case addresses are listed as such
    assert (t["verdict"] == "not testable here").any()
    summary = convergence_summary(cases, prof)
    assert summary.set_index("case").loc["dem_nc", "converged"] == False  # noqa: E712
    html = claims_html(t, summary)
    assert "NOT CONVERGED: dem_nc" in html


def test_a_degenerate_fit_is_not_testable():
    """A fitted value with an SE orders of magnitude above it gives no verdict on the theory."""
    from analysis.report.claims import _degenerate, _degenerate_verdict

    assert _degenerate(-168.0, 7.6e6)
    assert _degenerate(2.15e4, 1.9e9)
    assert not _degenerate(10.7, 0.63)
    assert not _degenerate(0.5, 6.0)  # merely inconclusive
    assert _degenerate_verdict("dT_eff/dz", -168.0, 7.6e6).startswith("not testable here")


def test_theory_slope_error_enters_the_verdict_and_short_windows_are_named(tmp_path):
    """Frictionless chute: (M - M_theory)/sqrt(se_sim^2 + se_theory^2); short windows marked."""
    cases = [_case("edmd_a", "edmd"), _case("edmd_b", "edmd")]
    prof = {n: _profiles(tmp_path, n, -1.0, 0.05) for n in ("edmd_a", "edmd_b")}
    p = json.loads(open(prof["edmd_b"]).read())
    p.update(short_window=True, window_over_tau_int=6.0)
    open(prof["edmd_b"], "w").write(json.dumps(p))
    base = {"quantity": "slope of ln(n1/n2)", "fit_chi2_per_dof": 30.0, "n_bins": 12}
    rows = [
        # 0.10 apart: 5 SE of the simulation alone, 0.10/sqrt(0.02^2 + 0.04^2) = 2.2 combined
        {**base, "case": "edmd_a", "sim_slope": -0.50, "sim_slope_se": 0.02,
         "theory_slope": -0.60, "theory_se": 0.04, "dev_from_theory_in_se": 5.0},
        # without theory_se (older table): taken as 0, 5 SE
        {**base, "case": "edmd_b", "sim_slope": -0.50, "sim_slope_se": 0.02,
         "theory_slope": -0.60, "dev_from_theory_in_se": 5.0},
    ]  # fmt: skip
    pd.DataFrame(rows).to_csv(tmp_path / "fig07.csv", index=False)
    fig = {"name": "fig07", "kind": "number_ratio", "paper_figure": 7}
    figs = [{**fig, "csv": str(tmp_path / "fig07.csv")}]
    t = claims_table(cases, prof, {}, figs)
    chute = t[t["claim"].str.startswith("frictionless chute")].set_index("cases")
    assert chute.loc["edmd_a", "verdict"] == "reproduced"
    assert (
        chute.loc["edmd_b", "verdict"].startswith("differs")
        and "+5.0 SE" in chute.loc["edmd_b", "verdict"]
    )
    assert (
        chute.loc["edmd_a", "short_window"] == ""
        and chute.loc["edmd_b", "short_window"] == "edmd_b"
    )
    assert set(t[t["cases"] == "edmd_b"]["short_window"]) == {"edmd_b"}
    summary = convergence_summary(cases, prof).set_index("case")
    assert summary.loc["edmd_b", "short_window"] == True  # noqa: E712
    assert "Short window" in claims_html(t, summary.reset_index())


def test_every_row_names_the_regime_of_its_cases(tmp_path):
    """The claims table's regime column: the cases' labels, each once; MC is an isothermal box."""
    a = {**_case("edmd_dense", "edmd"), "kind": "chute", "regime": "dense free surface, 13 deg"}
    b = {**_case("edmd_25", "edmd"), "kind": "chute", "regime": "stated angle, lid: gas"}
    m = {**_case("mc_a", "mc"), "kind": "box"}
    prof = {n: _profiles(tmp_path, n, -1.0, 0.05) for n in ("edmd_dense", "edmd_25", "mc_a")}
    t = claims_table([a, b, m], prof, {}, [])
    by_case = t[t["cases"].isin(["edmd_dense", "edmd_25", "mc_a"])].set_index("cases")["regime"]
    assert set(by_case.loc[["edmd_dense"]]) == {"dense free surface, 13 deg"}
    assert set(by_case.loc[["edmd_25"]]) == {"stated angle, lid: gas"}
    assert set(by_case.loc[["mc_a"]]) == {"isothermal box"}


def test_front_page_opens_with_the_verdict_counts_and_keeps_the_claims_text_verbatim():
    """The generated front page counts verdicts per category and regime, lists the cases the
    gate refused, and survives Snakemake's two renderings (Jinja, then docutils) with a claim
    whose text looks like Jinja."""
    import docutils.core
    import jinja2

    from analysis.report.claims import front_page, verdict_category

    table = pd.DataFrame(
        {
            "claim": ["sink {{ x }}", "sink {{ x }}", "sink {{ x }}", "linear"],
            "paper": ["Fig. 3", "Fig. 3", "Fig. 3", 'Sec. "VI"'],
            "regime": ["isothermal box", "isothermal box", "sheared gas", ""],
            "verdict": [
                "reproduced",
                "differs: opposite sign at 6.7 SE",
                "not converged (reproduced)",
                "inconclusive: 0.3 ± 0.4",
            ],
        }
    )
    convergence = pd.DataFrame(
        {"case": ["a", "b"], "converged": [True, False], "short_window": [False, True]}
    )
    page = front_page(table, convergence, "Title\n=====\n\nconfig says {{ snakemake.config.x }}\n")
    assert page.startswith("Title\n=====\n")
    assert (
        "**1** reproduced, **1** differs, **1** inconclusive, **0** not testable here, "
        "**1** not converged" in page
    )
    assert "- isothermal box: 1 reproduced, 1 differs" in page
    assert "**Not converged**: b." in page and "**Short window**: b." in page

    class Snakemake:
        config = {"x": 42}

    links = "\n\n.. _claims.html: javascript:a()\n.. _claims.csv: javascript:b()\n"  # as Snakemake
    rendered = jinja2.Environment().from_string(page + links).render(snakemake=Snakemake)
    assert "sink {{ x }}" in rendered and "config says 42" in rendered
    html = docutils.core.publish_parts(
        rendered, writer="html", settings_overrides={"report_level": 2, "halt_level": 2}
    )["html_body"]
    assert html.count("<tr") == 1 + 3  # header + (sink, box), (sink, gas), (linear, no case)
    assert "2 reproduced" not in html
    assert verdict_category("not testable here: no DEM case") == "not testable here"
