# granseg: segregation of binary granular mixtures, kinetic theory vs particle simulations.
# Table of contents only; rules live in workflow/rules/, physics in the packages.
import importlib.util
import sys
from pathlib import Path

import yaml
from snakemake.utils import min_version, update_config

min_version("9.0")


# `--configfile FILE` replaces the default config/config.yaml (a test or paper config stands
# alone); a file that means to extend another names it under `extends:`.
if not workflow.config_settings.configfiles:

    configfile: "config/config.yaml"


_spec = importlib.util.spec_from_file_location(
    "granseg_config_checks", Path(workflow.basedir) / "workflow" / "config_checks.py"
)
config_checks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(config_checks)
SCHEMA = Path(workflow.basedir) / "workflow" / "schemas" / "config.schema.yaml"

if "extends" in config:
    _base = yaml.safe_load((Path(workflow.basedir) / config["extends"]).read_text())
    if "extends" in _base:
        sys.exit(f"config: extends: {config['extends']} has `extends:` itself; extend one level only")
    update_config(_base, {k: v for k, v in config.items() if k != "extends"})
    config.clear()
    config.update(_base)

try:
    config_checks.check_schema(config, yaml.safe_load(SCHEMA.read_text()))
    # `sweeps:` become cases here, so every later check applies to them
    config_checks.expand_sweeps(config, yaml.safe_load(SCHEMA.read_text()))
except config_checks.ConfigError as err:
    sys.exit(str(err))
config_checks.fill_defaults(config, yaml.safe_load(SCHEMA.read_text()))


# The report's front page: the one rule claims_table generates from the run (verdict counts,
# regimes, the claims table, then workflow/report/workflow.rst); the static page until then.
FRONT_PAGE = f"{config['results_dir']}/front_page.rst"
_front = Path(FRONT_PAGE).resolve()


report: str(_front) if _front.exists() else "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/dem.smk"
include: "workflow/rules/profiles.smk"
include: "workflow/rules/theory.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/chute_theory.smk"
include: "workflow/rules/dynamics.smk"
include: "workflow/rules/dataset.smk"
include: "workflow/rules/regime.smk"


rule all:
    input:
        all_figures(),
        dem_checks(),
        claims_targets(),
        dataset_targets(),
    default_target: True
