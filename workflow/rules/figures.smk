# Figures of the report: simulation points with error bars under kinetic-theory lines, plus a table
# of the numbers behind each figure. One rule for every figure (ALL_FIGURES: `figures:` and the
# figures that `chute_theory:`, `widom:`, `dynamics:` and the chute cases imply); the kind's entry
# in analysis.report.figure_kinds.FIGURE_KINDS names its inputs, plotting function and report category,
# and its section of workflow/report/figure.rst is the caption of the figure and of its table.


rule figure:
    input:
        unpack(figure_inputs),
    output:
        png=report(
            f"{OUT}/figures/{{figure}}.png",
            caption="../report/figure.rst",
            category=figure_report("category"),
            subcategory=figure_report("subcategory"),
        ),
        csv=report(
            f"{OUT}/figures/{{figure}}.csv",
            caption="../report/figure.rst",
            category="Comparison tables",
        ),
    wildcard_constraints:
        figure="|".join(map(re.escape, ALL_FIGURES)) or "(?!)",
    log:
        "logs/figure/{figure}.log",
    params:
        # the plotting function and the caption section of the figure's kind
        # (analysis.report.figure_kinds.FIGURE_KINDS; workflow/report/figure.rst)
        kind=lambda wc: ALL_FIGURES[wc.figure]["kind"],
        figure=figure_params,
    script:
        "../scripts/figure.py"


# The claims table of the whole run (report front page).


def claims_targets():
    """The claims table (targets for rule all)."""
    return [f"{OUT}/claims.csv", f"{OUT}/claims.html"]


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
