import math
import re
import sys

import yaml

from analysis.convergence.settings import gate_settings as resolve_gate_settings
from analysis.report.figure_kinds import figure_kind, input_files
from granseg.engine import ENGINES, engine_spec, engines_of_kind

# Shared helpers: case look-up, per-case parameters, config checks beyond the schema.

OUT = config["results_dir"]
CASES = config["cases"]
FIGURES = config["figures"]
CHUTE_THEORY = config["chute_theory"]


wildcard_constraints:
    case="|".join(map(re.escape, CASES)),
    figure="[A-Za-z0-9][A-Za-z0-9_.-]*",


def _check_config():
    """Cross-field and physical-range checks the schema cannot express; each error names the field."""
    try:
        config_checks.check_config(config, yaml.safe_load(SCHEMA.read_text()))
    except config_checks.ConfigError as err:
        sys.exit(str(err))


def engine_settings(name):
    """The engine block of one case (`mc:`, `edmd:` or `dem:`) with its `settings:` overrides.

    A `convergence:` override replaces single keys of the block's budget, not the whole budget.
    """
    return config_checks.engine_settings(config, name)


def engine_run(name):
    """Settings of one case for its engine (the registry's `open`): block, overrides, case values.

    The same settings the start-up checks validate (`config_checks.run_settings`).
    """
    return config_checks.run_settings(config, name)


def sim_runtime(wildcards, attempt):
    """Wall-time request of a simulate job in minutes (cluster executors; unused locally).

    The case's wall budget convergence.max_wall_s, summed over interrupted invocations, plus 50 %
    and 10 min for start-up, the final gate and publishing the frames; a retry (which resumes from
    the run directory) asks for that much again per attempt.
    """
    wall_s = engine_run(wildcards.case)["convergence"]["max_wall_s"]
    return (math.ceil(1.5 * wall_s / 60) + 10) * attempt


def gate_settings(name):
    """The steady-state gate's settings of one case (analysis.convergence.gate.assess_convergence), resolved
    once from `profiles:` and the case's engine budget (its `min_production_tau` override) by
    analysis.convergence.settings.gate_settings; the simulate loop and bin_profiles get the same dict."""
    return resolve_gate_settings(
        config["profiles"],
        engine_run(name)["convergence"],
        chute=engine_spec(CASES[name]["engine"]).kind == "chute",
    )


def profile_settings(wildcards):
    """Binning arguments of analysis.observables.profiles.bin_profiles for one case's engine."""
    case = case_of(wildcards)
    spec = engine_spec(case["engine"])
    chute = spec.kind == "chute"
    return {
        "bin_width": config["profiles"]["bin_width"],
        "z_max": config["profiles"]["z_max"],
        "n_blocks": config["profiles"]["n_blocks"],
        # chute runs: drop the transient by MSER-5 and refuse a drifting remainder (the gate's
        # settings, its relative tolerance included, come whole from gate_settings)
        "discard_frames": "auto" if chute else config["profiles"]["discard_frames"],
        "masses": {1: 1.0, 2: species(case)["masses"][1]},
        # the frames' units in R1 and sqrt(g R1) (e.g. LAMMPS: d = 2 R1, docs/theory.md §0)
        "length_scale": spec.length_scale,
        "velocity_scale": spec.velocity_scale,
    }


_check_config()

# Every figure of the report, drawn by the one rule `figure`: the entries of `figures:` and those
# that `chute_theory:`, `widom:`, `dynamics:` and the chute cases imply
# (config_checks.implied_figures: fig08, widom, dynamics_<engine>, convergence_<case>).
ALL_FIGURES = {
    **FIGURES,
    **{name: fig for name, (fig, _) in config_checks.implied_figures(config).items()},
}


def case_of(wildcards):
    return CASES[wildcards.case]


def species(case):
    """Radii and masses of the two species in the theory's units (R1 = m1 = 1; m2 = rho R^3)."""
    r = case["radius_ratio"]
    return {"radii": [1.0, r], "masses": [1.0, case["density_ratio"] * r**3]}


def case_label(name):
    case = CASES[name]
    if case["label"]:
        return case["label"]
    if engine_spec(case["engine"]).kind == "box":
        label = (
            f"R={case['radius_ratio']:g}, ρ={case['density_ratio']:g}, T={case['temperature']:g}"
        )
    else:
        label = f"R={case['radius_ratio']:g}, ρ={case['density_ratio']:g}, β={case['beta_deg']:g}° ({case['engine']})"
    shown = ("radius_ratio", "density_ratio", "temperature", "beta_deg")
    extra = {k: v for k, v in case.get("sweep", {}).get("point", {}).items() if k not in shown}
    return label + "".join(f", {k}={v}" for k, v in extra.items())


def case_summary(name):
    """Plain description of a case for scripts and captions (no config access in scripts)."""
    case = CASES[name]
    return {
        "case": name,
        "engine": case["engine"],
        # box (isothermal at `temperature`) or chute (at `beta_deg`): what the figures branch on
        "kind": engine_spec(case["engine"]).kind,
        "label": case_label(name),
        "radius_ratio": case["radius_ratio"],
        "density_ratio": case["density_ratio"],
        "temperature": case["temperature"],
        "box_width": case.get("box_width"),
        "seed": case["seed"],
        "z0": case["z0"] if case["z0"] is not None else config["theory"]["z0"],
        "agreement_height": (
            case["agreement_height"]
            if case["agreement_height"] is not None
            else config["theory"]["agreement_height"]
        ),
        "beta_deg": case["beta_deg"],
        "theory_temperature": case["theory_temperature"],
        "regime": case.get("regime"),
        **species(case),
        # generated by `sweeps:`: the sweep's name, the point and the sweep's seed
        **({"sweep": case["sweep"]} if "sweep" in case else {}),
    }


def frames_of(wildcards):
    engine = CASES[wildcards.case]["engine"]
    return f"{OUT}/{wildcards.case}/{engine}/frames.dump"


def simulation_meta_of(wildcards):
    engine = CASES[wildcards.case]["engine"]
    return f"{OUT}/{wildcards.case}/{engine}/simulation.json"


def cases_of_engine(*engines):
    """Wildcard constraint matching the cases simulated by the given engines."""
    names = [n for n, c in CASES.items() if c["engine"] in engines]
    return "|".join(map(re.escape, names)) if names else "(?!)"


def cases_of_kind(*kinds):
    """Wildcard constraint matching the cases of engines of the given kinds (box, chute)."""
    return cases_of_engine(*engines_of_kind(*kinds))


def cases_with_output(output):
    """Names of the cases whose engine publishes the further output ``output`` (EngineSpec.outputs)."""
    return [n for n, c in CASES.items() if output in engine_spec(c["engine"]).outputs]


def all_figures():
    return [f"{OUT}/figures/{name}.{ext}" for name in ALL_FIGURES for ext in ("png", "csv")]


def figure_inputs(wildcards):
    """The inputs of one figure, as its kind's table entry names them (FigureKind.inputs)."""
    fig = ALL_FIGURES[wildcards.figure]
    names = fig["cases"]
    if figure_kind(fig["kind"]).source == "regime_maps":
        # REGIME_POINTS: expanded once, in regime.smk (included after this file, read at DAG time)
        names = [n for n, p in REGIME_POINTS.items() if p["map"] in fig["cases"]]
    return input_files(fig["kind"], names, OUT)


def figure_summaries(fig):
    """What a figure's `cases` name, as its plotting function gets them: case summaries, or the
    entries of the block its kind draws from (`regime_maps:` with `map`, `chute_theory:` with
    `name`)."""
    source = figure_kind(fig["kind"]).source
    if source == "cases":
        return [case_summary(c) for c in fig["cases"]]
    key = {"regime_maps": "map", "chute_theory": "name"}[source]
    return [{key: n, **config[source][n]} for n in fig["cases"]]


def figure_params(wildcards):
    fig = ALL_FIGURES[wildcards.figure]
    spec = figure_kind(fig["kind"])
    paper = fig["paper_figure"]
    return {
        "name": wildcards.figure,
        "paper_figure": paper,
        "title": fig["title"]
        or (f"Fig. {paper} (Khakhar, McCarthy & Ottino 1999)" if paper else spec.caption),
        "cases": figure_summaries(fig),
        "comparison": {
            **{
                k: config["theory"][k]
                for k in (
                    "max_relative_error",
                    "agreement_height",
                    "dilute_volume_fraction",
                    "z0_window",
                )
            },
            # the settings of the block the kind measures with (e.g. `widom:`), without its cases
            **(
                {spec.settings: {k: v for k, v in config[spec.settings].items() if k != "cases"}}
                if spec.settings
                else {}
            ),
        },
    }


def figure_report(what):
    """The report category or subcategory of a figure, from its kind (FigureKind.category)."""

    def of(wildcards):
        value = getattr(figure_kind(ALL_FIGURES[wildcards.figure]["kind"]), what)
        return value.format(figure=wildcards.figure) if value else value

    return of


def dem_checks():
    """Chunk-check tables of every case with in-run chunk files (targets for rule all)."""
    return [f"{OUT}/{n}/chunk_check.csv" for n in cases_with_output("chunks_1")]
