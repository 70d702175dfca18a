# granseg: segregation of binary granular mixtures, kinetic theory vs particle simulations.
# Table of contents only; rules live in workflow/rules/, physics in the packages.
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/mc.smk"
include: "workflow/rules/edmd.smk"
include: "workflow/rules/dem.smk"
include: "workflow/rules/profiles.smk"
include: "workflow/rules/theory.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/chute_theory.smk"
include: "workflow/rules/dynamics.smk"


rule all:
    input:
        all_figures(),
        dem_checks(),
        dynamics_targets(),
    default_target: True
