import re
from pathlib import Path

import jsonschema
import yaml

# Shared helpers: case look-up, per-case parameters, config checks beyond the schema.
from hardspheres.packing import check_mc_packing

OUT = config["results_dir"]
CASES = config["cases"]
FIGURES = config["figures"]
CHUTE_THEORY = config["chute_theory"]


wildcard_constraints:
    case="|".join(map(re.escape, CASES)),
    figure="[A-Za-z0-9][A-Za-z0-9_.-]*",


def _check_config():
    """Cross-field checks the schema cannot express; each error names the field."""
    clash = set(FIGURES) & set(config["chute_theory"])
    if clash:
        raise ValueError(
            f"config: {', '.join(sorted(clash))} named under both `figures:` and `chute_theory:`; "
            "figure names must be unique"
        )
    for name, fig in FIGURES.items():
        for case in fig["cases"]:
            if case not in CASES:
                raise ValueError(
                    f"config: figures.{name}.cases names '{case}', which is not under `cases:`; "
                    f"known cases: {', '.join(CASES)}"
                )
    schema = yaml.safe_load(
        (Path(workflow.basedir) / "workflow" / "schemas" / "config.schema.yaml").read_text()
    )
    for name, case in CASES.items():
        engine = case["engine"]
        block = schema["properties"][engine]
        unknown = sorted(set(case["settings"]) - set(block["properties"]))
        if unknown:
            raise ValueError(
                f"config: cases.{name}.settings has {', '.join(unknown)}, which the `{engine}:` "
                f"block does not know; its keys are {', '.join(block['properties'])}"
            )
        try:
            jsonschema.validate(engine_settings(name), block)
        except jsonschema.ValidationError as err:
            field = ".".join(str(p) for p in err.absolute_path)
            raise ValueError(
                f"config: cases.{name}.settings.{field}: {err.message} "
                f"(schema of the `{engine}:` block)"
            ) from None
        if case["engine"] in ("edmd", "dem") and case["beta_deg"] is None:
            raise ValueError(
                f"config: cases.{name} uses the chute engine {case['engine']} but sets no beta_deg "
                "(the chute inclination in degrees)"
            )
        if case["engine"] == "mc" and case["theory_temperature"] != "measured":
            raise ValueError(
                f"config: cases.{name}.theory_temperature applies to chute engines only; the MC is "
                "isothermal at `temperature`"
            )
        if case["engine"] == "mc":
            run = engine_run(name)
            check_mc_packing(
                n1=run["n1"],
                n2=run["n2"],
                radius_ratio=run["radius_ratio"],
                box_width=run["box_width"],
                lid_height=run["lid_height"],
                where=f"cases.{name} with mc.n1/mc.n2/box_width/mc.lid_height",
            )


def engine_settings(name):
    """The engine block of one case (`mc:`, `edmd:` or `dem:`) with its `settings:` overrides.

    A `convergence:` override replaces single keys of the block's budget, not the whole budget.
    """
    case = CASES[name]
    block = config[case["engine"]]
    over = case["settings"]
    merged = {**block, **over}
    if "convergence" in over:
        merged["convergence"] = {**block.get("convergence", {}), **over["convergence"]}
    return merged


# Case fields each engine takes from the case (null keeps the engine block's value), beyond the
# composition, the ratios and the seed that every engine takes.
CASE_FIELDS = {"mc": ("temperature", "box_width"), "edmd": ("beta_deg",), "dem": ("beta_deg",)}


def engine_run(name):
    """Settings of one case for its engine (the registry's `open`): block, overrides, case values."""
    case = CASES[name]
    block = engine_settings(name)
    run = {
        **block,
        "n1": case["n1"] or block["n1"],
        "n2": case["n2"] if case["n2"] is not None else block["n2"],
        "radius_ratio": case["radius_ratio"],
        "density_ratio": case["density_ratio"],
        "seed": case["seed"],
    }
    for field in CASE_FIELDS[case["engine"]]:
        if case[field] is not None:
            run[field] = case[field]
    return run


def gate_settings():
    """Criteria of the steady-state gate (analysis.steady.assess_convergence) from `profiles:`."""
    return {
        **config["profiles"].get("convergence", {}),
        "rel_tol": config["profiles"]["stationarity_rel_tol"],
    }


def profile_settings(wildcards):
    """Binning arguments of analysis.profiles.bin_profiles for one case's engine."""
    case = case_of(wildcards)
    chute = case["engine"] in ("edmd", "dem")
    return {
        "bin_width": config["profiles"]["bin_width"],
        "z_max": config["profiles"]["z_max"],
        "n_blocks": config["profiles"]["n_blocks"],
        # chute runs: drop the transient by MSER-5 and refuse a drifting remainder
        "discard_frames": "auto" if chute else config["profiles"]["discard_frames"],
        **(
            {"stationarity_rel_tol": config["profiles"]["stationarity_rel_tol"]} if chute else {}
        ),
        "masses": {1: 1.0, 2: species(case)["masses"][1]},
        # LAMMPS writes lengths in large diameters d and velocities in sqrt(g d) (theory.md §0)
        "length_scale": 2.0 if case["engine"] == "dem" else 1.0,
        "velocity_scale": 2.0**0.5 if case["engine"] == "dem" else 1.0,
    }


_check_config()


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
    if case["engine"] == "mc":
        return (
            f"R={case['radius_ratio']:g}, ρ={case['density_ratio']:g}, T={case['temperature']:g}"
        )
    return f"R={case['radius_ratio']:g}, ρ={case['density_ratio']:g}, β={case['beta_deg']:g}° ({case['engine']})"


def case_summary(name):
    """Plain description of a case for scripts and captions (no config access in scripts)."""
    case = CASES[name]
    return {
        "case": name,
        "engine": case["engine"],
        "label": case_label(name),
        "radius_ratio": case["radius_ratio"],
        "density_ratio": case["density_ratio"],
        "temperature": case["temperature"],
        "seed": case["seed"],
        "z0": case["z0"] if case["z0"] is not None else config["theory"]["z0"],
        "agreement_height": (
            case["agreement_height"]
            if case["agreement_height"] is not None
            else config["theory"]["agreement_height"]
        ),
        "beta_deg": case["beta_deg"],
        "theory_temperature": case["theory_temperature"],
        **species(case),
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


def figures_of_kind(kind):
    names = [n for n, f in FIGURES.items() if f["kind"] == kind]
    return "|".join(map(re.escape, names)) if names else "(?!)"


def all_figures():
    names = [*FIGURES, *config["chute_theory"]]
    return [f"{OUT}/figures/{name}.{ext}" for name in names for ext in ("png", "csv")]


def figure_inputs(wildcards):
    cases = FIGURES[wildcards.figure]["cases"]
    return {
        "profiles": [f"{OUT}/{c}/profiles.csv" for c in cases],
        "theory": [f"{OUT}/{c}/theory.csv" for c in cases],
    }


def figure_params(wildcards):
    fig = FIGURES[wildcards.figure]
    return {
        "name": wildcards.figure,
        "paper_figure": fig["paper_figure"],
        "title": fig["title"] or f"Fig. {fig['paper_figure']} (Khakhar, McCarthy & Ottino 1999)",
        "cases": [case_summary(c) for c in fig["cases"]],
        "comparison": {
            k: config["theory"][k]
            for k in (
                "max_relative_error",
                "agreement_height",
                "dilute_volume_fraction",
                "z0_window",
            )
        },
    }


def dem_checks():
    """Chunk-check tables of every dem case (targets for rule all)."""
    return [f"{OUT}/{n}/chunk_check.csv" for n, c in CASES.items() if c["engine"] == "dem"]
