# Beyond the paper: Widom insertion in the MC frames (flux reversal, Eq. 61) and the segregation
# dynamics of the chutes against the transient theory (theory.transient). `widom:` implies the
# figure `widom` and `dynamics:` one figure `dynamics_<engine>` per engine (rule figure).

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
