# Theory-only chute figures (paper Figs. 8, 18): Eq. 27 with each diffusion mechanism switched off.


rule solve_chute_theory:
    output:
        csv=f"{OUT}/chute_theory/{{name}}.csv",
        meta=f"{OUT}/chute_theory/{{name}}.json",
    log:
        "logs/solve_chute_theory/{name}.log",
    wildcard_constraints:
        name="|".join(map(re.escape, CHUTE_THEORY)) or "(?!)",
    params:
        settings=lambda wc: {
            k: v
            for k, v in CHUTE_THEORY[wc.name].items()
            if k not in ("paper_figure", "temperature_source")
        },
    script:
        "../scripts/solve_chute_theory.py"


rule figure_chute_theory:
    input:
        theory=rules.solve_chute_theory.output.csv,
    output:
        png=report(
            f"{OUT}/figures/{{name}}.png",
            caption="../report/chute_theory.rst",
            category="Figures",
            subcategory="Chute theory (no simulation)",
        ),
        csv=report(
            f"{OUT}/figures/{{name}}.csv",
            caption="../report/chute_theory_table.rst",
            category="Comparison tables",
        ),
    log:
        "logs/figure_chute_theory/{name}.log",
    wildcard_constraints:
        name="|".join(map(re.escape, CHUTE_THEORY)) or "(?!)",
    params:
        figure=lambda wc: {"name": wc.name, **CHUTE_THEORY[wc.name]},
    script:
        "../scripts/figure_chute_theory.py"
