"""The figure-kind table, the captions and the plotting functions agree.

A figure kind is a plotting function, its table entry and its caption sections
(analysis.report.figure_kinds); each test fails when one of them is added without the others. The
schema lists no kinds: the start-up check refuses a kind the table does not hold. The
figures other blocks imply (config_checks.implied_figures) are entries of the same table.
"""

from __future__ import annotations

import copy
import importlib.util
import inspect
import re
from pathlib import Path
from types import SimpleNamespace

import jinja2
import pytest
import yaml

from analysis.report.figure_kinds import (
    FIGURE_ARGUMENTS,
    FIGURE_KINDS,
    SOURCES,
    figure_kind,
    input_files,
    plotting_function,
)

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
REPORT = ROOT / "workflow" / "report"

_spec = importlib.util.spec_from_file_location(
    "granseg_config_checks", ROOT / "workflow" / "config_checks.py"
)
checks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(checks)


def _sections(path: Path) -> list[str]:
    return re.findall(r'kind == "(\w+)"', path.read_text())


def test_the_schema_lists_no_kinds_so_the_table_is_the_one_list():
    kind = SCHEMA["$defs"]["figure"]["properties"]["kind"]
    assert "enum" not in kind and kind["type"] == "string"
    assert "analysis.report.figure_kinds.FIGURE_KINDS" in " ".join(kind["description"].split())


def test_every_kind_has_its_two_caption_sections_in_the_one_template():
    """workflow/report/figure.rst: one section per kind for the figure, one for its table."""
    sections = _sections(REPORT / "figure.rst")
    assert sorted(set(sections)) == sorted(FIGURE_KINDS)
    assert all(sections.count(k) == 2 for k in FIGURE_KINDS), sections
    # no caption of its own for any figure: every figure is drawn by the one rule
    rules = "".join(p.read_text() for p in (ROOT / "workflow" / "rules").glob("*.smk"))
    assert set(re.findall(r'caption="\.\./report/(\w+)\.rst"', rules)) >= {"figure"}
    assert re.findall(r"(?m)^rule (figure\w*):", rules) == ["figure"]


def test_table_entries_are_consistent():
    for kind, spec in FIGURE_KINDS.items():
        assert spec.source in SOURCES, kind
        assert len(spec.inputs) == 2 and any(spec.inputs), kind
        assert all(t is None or "{case}" in t for t in spec.inputs), kind
        assert spec.settings is None or spec.settings in SCHEMA["properties"], kind
        assert spec.category, kind


def test_input_files_follow_the_table():
    assert input_files("number_ratio", ["a", "b"], "out") == {
        "profiles": ["out/a/profiles.csv", "out/b/profiles.csv"],
        "theory": ["out/a/theory.csv", "out/b/theory.csv"],
    }
    assert input_files("dynamics", ["c"], "out") == {
        "profiles": ["out/c/dynamics.json"],
        "theory": [],
    }
    assert input_files("convergence", ["c"], "r") == {
        "profiles": ["r/c/convergence.csv"],
        "theory": ["r/c/profiles.json"],
    }
    assert input_files("chute_theory", ["fig08"], "r") == {
        "profiles": [],
        "theory": ["r/chute_theory/fig08.csv"],
    }
    assert input_files("regime_map", ["p1"], "r")["profiles"] == ["r/regime/p1/regime.json"]


@pytest.mark.parametrize("kind", sorted(FIGURE_KINDS))
def test_plotting_function_takes_exactly_the_figure_arguments(kind):
    """No **kwargs that swallow a misspelt key: the keyword-only parameters are those the rule
    passes, and the four positional ones are the tables and the outputs."""
    params = inspect.signature(plotting_function(kind)).parameters.values()
    assert not [p for p in params if p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL)]
    positional = [p.name for p in params if p.kind == p.POSITIONAL_OR_KEYWORD]
    keyword = [p.name for p in params if p.kind == p.KEYWORD_ONLY]
    assert positional == ["profiles", "theory", "png", "csv"]
    assert sorted(keyword) == sorted(FIGURE_ARGUMENTS)


@pytest.mark.parametrize("kind", sorted(FIGURE_KINDS))
def test_caption_section_renders_for_its_kind(kind):
    env = jinja2.Environment(trim_blocks=True, lstrip_blocks=True)  # as Snakemake's report
    case = {
        "case": "c",
        "engine": "edmd",
        "label": "c",
        "radius_ratio": 0.7,
        "density_ratio": 1.0,
        "temperature": 1.0,
        "seed": 1,
        "z0": 4.0,
        "agreement_height": 6.0,
        "beta_deg": 25.0,
        "theory_temperature": "measured",
        "regime": "dense, lid 9 R1",
        "radii": [1.0, 0.7],
        "masses": [1.0, 0.343],
    }
    defaults = _validated_test_config()
    figure = {
        "name": "f",
        "paper_figure": 3,
        "title": "t",
        "cases": [case, case],
        "comparison": {
            "max_relative_error": 0.3,
            "agreement_height": 6.0,
            "dilute_volume_fraction": 0.2,
            "z0_window": 1.5,
            "widom": defaults["widom"],
            "dynamics": defaults["dynamics"],
        },
    }
    chute = {"name": "fig08", **defaults["chute_theory"]["fig08"]}
    regime = {
        "map": "m",
        "mixtures": [{"radius_ratio": 1.0, "density_ratio": 0.5}],
        "beta_deg": [12.0, 25.0],
        "bases": [{"base_layout": "square", "base_spacing": 1.4}],
        "boundaries": [None, 10.0],
        "duration": 600.0,
        "seed": 7,
        "rule": {"window_fraction": 0.5, "drift_tol": 0.1, "rest_velocity": 0.05},
    }

    def figure_of(k):  # a regime-map figure names maps, a chute-theory one its entry
        if FIGURE_KINDS[k].source == "regime_maps":
            return {**figure, "cases": [regime]}
        if FIGURE_KINDS[k].source == "chute_theory":
            return {**figure, "cases": [chute]}
        return figure

    sm = SimpleNamespace(
        params=SimpleNamespace(kind=kind, figure=figure_of(kind)),
        wildcards=SimpleNamespace(figure="f"),
    )
    texts = [env.from_string((REPORT / "figure.rst").read_text()).render(snakemake=sm).strip()]
    assert len(texts[0]) > 300, texts
    assert "**Table:**" in texts[0]  # the figure's section and its table's
    assert "{{" not in texts[0] and "None" not in texts[0], texts[0]
    if FIGURE_KINDS[kind].source == "cases":  # the caption names the regime of its cases
        assert "Flow regime of the cases: dense, lid 9 R1." in texts[0]
    others = [k for k in FIGURE_KINDS if k != kind]
    rendered = {
        k: env.from_string((REPORT / "figure.rst").read_text())
        .render(
            snakemake=SimpleNamespace(
                params=SimpleNamespace(kind=k, figure=figure_of(k)), wildcards=sm.wildcards
            )
        )
        .strip()
        for k in others
    }
    assert all(texts[0] != t for t in rendered.values())  # its own section, not another's


def _validated_test_config() -> dict:
    cfg = yaml.safe_load((ROOT / "config" / "test.yaml").read_text())
    checks.check_schema(cfg, SCHEMA)
    checks.fill_defaults(cfg, SCHEMA)
    return cfg


def test_unknown_kind_is_refused_at_config_check_naming_the_field():
    # the schema lets any string through; the table refuses it at start-up
    cfg = _validated_test_config()
    cfg["figures"]["fig03"]["kind"] = "histogram"
    with pytest.raises(
        checks.ConfigError, match=r"^config: figures\.fig03\.kind: unknown figure kind 'histogram'"
    ):
        checks.check_config(copy.deepcopy(cfg), SCHEMA)
    with pytest.raises(ValueError, match="known kinds: chute_theory, convergence, dynamics"):
        figure_kind("histogram")


def test_the_table_decides_case_counts_and_engines():
    cfg = _validated_test_config()
    cfg["figures"]["fig03"]["cases"] = ["rho0.5_T1", "R0.7_T1"]  # number_density: one case
    with pytest.raises(checks.ConfigError, match="a number_density figure draws exactly one"):
        checks.check_config(copy.deepcopy(cfg), SCHEMA)
    cfg = _validated_test_config()
    cfg["figures"]["fig06"]["cases"] = ["rho0.5_T1"]  # temperature: chute engines only
    with pytest.raises(checks.ConfigError, match="needs a case of engine edmd or dem"):
        checks.check_config(copy.deepcopy(cfg), SCHEMA)


def test_implied_figures_are_entries_of_the_table():
    """chute_theory:, widom:, dynamics: and the chute cases imply figures of the same shape as
    those of figures:, which the start-up checks accept; a name used twice is refused."""
    cfg = _validated_test_config()
    implied = checks.implied_figures(cfg)
    assert {n: f["kind"] for n, (f, _) in implied.items()} == {
        "fig08": "chute_theory",
        "widom": "widom",
        "dynamics_edmd": "dynamics",
        "convergence_edmd_rho0.5": "convergence",
        "convergence_edmd_R0.7": "convergence",
    }
    assert implied["widom"][0]["cases"] == cfg["widom"]["cases"]
    assert implied["dynamics_edmd"][0]["cases"] == cfg["dynamics"]["cases"]
    cfg["figures"] = {**cfg["figures"], **{n: f for n, (f, _) in implied.items()}}
    for name in implied:
        checks._check_figure(cfg, name)
    cfg = _validated_test_config()
    cfg["figures"]["widom"] = {**cfg["figures"]["fig03"]}
    with pytest.raises(checks.ConfigError, match="widom named under both `figures:` and `widom:`"):
        checks.check_config(copy.deepcopy(cfg), SCHEMA)


def test_a_figures_entry_of_an_implied_kind_is_checked_like_any():
    cfg = _validated_test_config()
    cfg["figures"]["w2"] = {"kind": "widom", "cases": ["edmd_rho0.5"]}
    checks.check_schema(cfg, SCHEMA)  # paper_figure may be left out
    checks.fill_defaults(cfg, SCHEMA)
    with pytest.raises(checks.ConfigError, match="a widom figure needs a case of engine mc"):
        checks._check_figure(cfg, "w2")
    cfg["figures"]["w2"] = {"kind": "chute_theory", "cases": ["nope"], "paper_figure": 8}
    with pytest.raises(checks.ConfigError, match="not under `chute_theory:`"):
        checks._check_figure(cfg, "w2")
    cfg["figures"]["w2"] = {"kind": "chute_theory", "cases": ["fig08", "fig08"]}
    with pytest.raises(checks.ConfigError, match="draws exactly one"):
        checks._check_figure(cfg, "w2")
