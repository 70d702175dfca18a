import re
import sys

import yaml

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
        # LAMMPS writes lengths in large diameters d and velocities in sqrt(g d) (docs/theory.md §0)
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
