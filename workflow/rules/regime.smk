# Regime maps of the frictionless chute (analysis.observables.regime, `regime_maps:`): one EDMD run of fixed
# length per point (angle x base x boundary x mixture), classified and measured; the figure of kind
# regime_map draws every point of the maps it names. The frames are temporary: a point's record
# (regime.json) keeps what the map needs.

REGIME_POINTS = config_checks.regime_points(config)


def regime_point(wildcards):
    return REGIME_POINTS[wildcards.point]


rule simulate_regime_point:
    output:
        frames=temp(f"{OUT}/regime/{{point}}/frames.dump"),
        meta=f"{OUT}/regime/{{point}}/simulation.json",
    log:
        "logs/simulate_regime_point/{point}.log",
    benchmark:
        f"{OUT}/benchmarks/simulate_regime_point/{{point}}.tsv"
    wildcard_constraints:
        point="|".join(map(re.escape, REGIME_POINTS)) or "(?!)",
    params:
        settings=lambda wc: regime_point(wc)["settings"],
        duration=lambda wc: regime_point(wc)["duration"],
    script:
        "../scripts/simulate_regime_point.py"


rule measure_regime_point:
    input:
        frames=rules.simulate_regime_point.output.frames,
        meta=rules.simulate_regime_point.output.meta,
    output:
        json=f"{OUT}/regime/{{point}}/regime.json",
    log:
        "logs/measure_regime_point/{point}.log",
    wildcard_constraints:
        point="|".join(map(re.escape, REGIME_POINTS)) or "(?!)",
    params:
        point=lambda wc: {k: v for k, v in regime_point(wc).items() if k != "settings"},
        rule=lambda wc: regime_point(wc)["rule"],
        dense_nu=lambda wc: config["regime_maps"][regime_point(wc)["map"]]["dense_nu"],
        bin_width=config["profiles"]["bin_width"],
        z_max=config["profiles"]["z_max"],
        n_blocks=config["profiles"]["n_blocks"],
    script:
        "../scripts/measure_regime_point.py"
