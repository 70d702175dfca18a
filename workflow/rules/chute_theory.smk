# Theory-only chute figures (paper Figs. 8, 18): Eq. 27 with each diffusion mechanism switched off.
# Each `chute_theory:` entry implies a figure of kind chute_theory of the same name (rule figure).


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
