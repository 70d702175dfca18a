# Figures of the report: simulation points with error bars under kinetic-theory lines, plus a table
# of the quantitative comparison behind each figure. One rule for every kind of `figures:`; the
# script calls the kind's plotting function from analysis.figure_kinds.FIGURE_KINDS.


rule figure:
    input:
        unpack(figure_inputs),
    output:
        png=report(
            f"{OUT}/figures/{{figure}}.png",
            caption="../report/figure.rst",
            category="Figures",
            subcategory="{figure}",
        ),
        csv=report(
            f"{OUT}/figures/{{figure}}.csv",
            caption="../report/comparison_table.rst",
            category="Comparison tables",
        ),
    wildcard_constraints:
        figure="|".join(map(re.escape, FIGURES)) or "(?!)",
    log:
        "logs/figure/{figure}.log",
    params:
        # the plotting function and the caption section of the figure's kind
        # (analysis.figure_kinds.FIGURE_KINDS; workflow/report/figure.rst)
        kind=lambda wc: FIGURES[wc.figure]["kind"],
        figure=figure_params,
    script:
        "../scripts/figure.py"


# Convergence panel of every chute case and the claims table of the whole run (report front page).


def chute_case_names():
    return [n for n, c in CASES.items() if engine_spec(c["engine"]).kind == "chute"]


def gate_targets():
    """Convergence panels of the chute cases and the claims table (targets for rule all)."""
    return [
        *(f"{OUT}/figures/convergence_{n}.{ext}" for n in chute_case_names() for ext in ("png", "csv")),
        f"{OUT}/claims.csv",
        f"{OUT}/claims.html",
    ]


rule figure_convergence:
    input:
        series=f"{OUT}/{{case}}/convergence.csv",
        meta=f"{OUT}/{{case}}/profiles.json",
    output:
        png=report(
            f"{OUT}/figures/convergence_{{case}}.png",
            caption="../report/convergence.rst",
            category="0 Claims and convergence",
            subcategory="Convergence panels",
        ),
        csv=f"{OUT}/figures/convergence_{{case}}.csv",
    wildcard_constraints:
        case=cases_of_kind("chute"),
    log:
        "logs/figure_convergence/{case}.log",
    params:
        case=lambda wc: case_summary(wc.case),
    script:
        "../scripts/figure_convergence.py"


rule claims_table:
    input:
        profiles=[f"{OUT}/{n}/profiles.json" for n in CASES],
        theory=[f"{OUT}/{n}/theory.json" for n in CASES],
        figures=[f"{OUT}/figures/{n}.csv" for n in FIGURES],
        chute_theory=[f"{OUT}/figures/{n}.csv" for n in CHUTE_THEORY],
        # tau_seg with Enskog's and GHD's D12 (the inelastic-theory rows)
        dynamics=lambda wc: [f"{OUT}/{c}/dynamics.json" for c in DYNAMICS["cases"]],
        # the static front page, which the generated one (FRONT_PAGE) follows with
        front_page_template=str(Path(workflow.basedir) / "workflow" / "report" / "workflow.rst"),
    output:
        csv=report(
            f"{OUT}/claims.csv",
            caption="../report/claims.rst",
            category="0 Claims and convergence",
            subcategory="Claims",
        ),
        html=report(
            f"{OUT}/claims.html",
            caption="../report/claims.rst",
            category="0 Claims and convergence",
            subcategory="Claims",
        ),
        convergence=f"{OUT}/convergence_summary.csv",
        front_page=FRONT_PAGE,
    log:
        "logs/claims_table.log",
    params:
        cases=[case_summary(n) for n in CASES],
        figures=[
            {"name": n, "kind": f["kind"], "paper_figure": f["paper_figure"], "cases": f["cases"]}
            for n, f in FIGURES.items()
        ],
        chute_theory=[
            {
                "name": n,
                "paper_figure": f["paper_figure"],
                "radius_ratio": f["radius_ratio"],
                "density_ratio": f["density_ratio"],
            }
            for n, f in CHUTE_THEORY.items()
        ],
    script:
        "../scripts/claims_table.py"
