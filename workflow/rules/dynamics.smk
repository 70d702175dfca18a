# Beyond the paper: Widom insertion in the MC frames (flux reversal, Eq. 61) and the segregation
# dynamics of the chutes against the transient theory (theory.transient).

WIDOM = config["widom"]
DYNAMICS = config["dynamics"]


def _check_dynamics_config():
    # Widom insertion needs an isothermal box (its temperature, width and lid); the dynamics a
    # chute flow from its mixed start
    for block, kind in ((WIDOM, "box"), (DYNAMICS, "chute")):
        for name in block["cases"]:
            if name not in CASES or engine_spec(CASES[name]["engine"]).kind != kind:
                engines = " or ".join(engines_of_kind(kind))
                where = "widom" if block is WIDOM else "dynamics"
                raise ValueError(
                    f"config: {where}.cases names '{name}', which is not a {kind} case (engine "
                    f"{engines}) under `cases:`"
                )


_check_dynamics_config()


def dynamics_targets():
    """Figures and tables of this stage (targets for rule all)."""
    out = []
    if WIDOM["cases"]:
        out += [f"{OUT}/figures/widom.png", f"{OUT}/figures/widom.csv"]
    for engine in sorted({CASES[n]["engine"] for n in DYNAMICS["cases"]}):
        out += [f"{OUT}/figures/dynamics_{engine}.png", f"{OUT}/figures/dynamics_{engine}.csv"]
    return out


rule widom:
    input:
        frames=frames_of,
    output:
        csv=f"{OUT}/{{case}}/widom.csv",
        meta=f"{OUT}/{{case}}/widom.json",
    log:
        "logs/widom/{case}.log",
    benchmark:
        f"{OUT}/benchmarks/widom/{{case}}.tsv"
    wildcard_constraints:
        case=cases_of_kind("box"),
    params:
        settings=lambda wc: {
            "case": wc.case,
            **species(case_of(wc)),
            "temperature": case_of(wc)["temperature"],
            "box_width": engine_run(wc.case)["box_width"],
            "lid_height": engine_run(wc.case)["lid_height"],
            **{k: WIDOM[k] for k in WIDOM if k != "cases"},
        },
    threads: 1
    script:
        "../scripts/widom.py"


rule figure_widom:
    input:
        csv=[f"{OUT}/{c}/widom.csv" for c in WIDOM["cases"]],
        meta=[f"{OUT}/{c}/widom.json" for c in WIDOM["cases"]],
    output:
        png=report(
            f"{OUT}/figures/widom.png",
            caption="../report/widom.rst",
            category="Beyond the paper",
        ),
        csv=f"{OUT}/figures/widom.csv",
    log:
        "logs/figure_widom/widom.log",
    params:
        labels=[case_label(c) + (f", box {CASES[c]['box_width']:g}" if CASES[c]["box_width"] else "")
                for c in WIDOM["cases"]],
        settings={k: WIDOM[k] for k in WIDOM},
    script:
        "../scripts/figure_widom.py"


rule dynamics:
    input:
        frames=frames_of,
        meta=simulation_meta_of,
        profiles=f"{OUT}/{{case}}/profiles.csv",
    output:
        f"{OUT}/{{case}}/dynamics.json",
    log:
        "logs/dynamics/{case}.log",
    benchmark:
        f"{OUT}/benchmarks/dynamics/{{case}}.tsv"
    wildcard_constraints:
        case=cases_of_kind("chute"),
    params:
        settings=lambda wc: {
            "case": wc.case,
            "engine": case_of(wc)["engine"],
            **species(case_of(wc)),
            "beta_deg": case_of(wc)["beta_deg"],
            "length_scale": engine_spec(case_of(wc)["engine"]).length_scale,
            # tau_seg also with GHD's mutual diffusion at the particles' restitution
            "restitution": config_checks.particle_restitution(config, wc.case),
            **{k: DYNAMICS[k] for k in DYNAMICS if k != "cases"},
        },
    threads: 1
    script:
        "../scripts/dynamics.py"


rule figure_dynamics:
    input:
        lambda wc: [
            f"{OUT}/{c}/dynamics.json" for c in DYNAMICS["cases"] if CASES[c]["engine"] == wc.engine
        ],
    output:
        png=report(
            f"{OUT}/figures/dynamics_{{engine}}.png",
            caption="../report/dynamics.rst",
            category="Beyond the paper",
            subcategory="{engine}",
        ),
        csv=f"{OUT}/figures/dynamics_{{engine}}.csv",
    wildcard_constraints:
        engine="|".join(map(re.escape, engines_of_kind("chute"))),
    log:
        "logs/figure_dynamics/{engine}.log",
    params:
        labels=lambda wc: [case_label(c) for c in DYNAMICS["cases"] if CASES[c]["engine"] == wc.engine],
        title=lambda wc: f"Segregation dynamics, {wc.engine.upper()} chutes: gap from the mixed start",
        settings={k: DYNAMICS[k] for k in DYNAMICS},
    script:
        "../scripts/figure_dynamics.py"
