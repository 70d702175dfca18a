"""The figure-kind table, the schema's kind enum, the captions and the plotting functions agree.

A figure kind is a plotting function, its caption section and a schema enum value
(analysis.figure_kinds); each test fails when one of them is added without the others.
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

from analysis.figure_kinds import FIGURE_ARGUMENTS, FIGURE_KINDS, figure_kind, plotting_function

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
REPORT = ROOT / "workflow" / "report"

_spec = importlib.util.spec_from_file_location(
    "granseg_config_checks", ROOT / "workflow" / "config_checks.py"
)
checks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(checks)


def _sections(path: Path) -> list[str]:
    return sorted(set(re.findall(r'kind == "(\w+)"', path.read_text())))


def test_table_holds_exactly_the_schema_enum():
    enum = SCHEMA["$defs"]["figure"]["properties"]["kind"]["enum"]
    assert sorted(enum) == sorted(FIGURE_KINDS)
    assert len(enum) == len(set(enum))


def test_every_kind_has_one_caption_section():
    for caption in ("figure.rst", "comparison_table.rst"):
        sections = _sections(REPORT / caption)
        assert sorted(sections) == sorted(FIGURE_KINDS), caption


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
        },
    }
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

    def figure_of(k):  # a regime-map figure names maps, the others cases
        if FIGURE_KINDS[k].source == "regime_maps":
            return {**figure, "cases": [regime]}
        return figure

    sm = SimpleNamespace(
        params=SimpleNamespace(kind=kind, figure=figure_of(kind)),
        wildcards=SimpleNamespace(figure="f"),
    )
    texts = [
        env.from_string((REPORT / c).read_text()).render(snakemake=sm).strip()
        for c in ("figure.rst", "comparison_table.rst")
    ]
    assert all(len(t) > 100 for t in texts), texts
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
    # by the schema's enum at start-up ...
    cfg = yaml.safe_load((ROOT / "config" / "test.yaml").read_text())
    cfg["figures"]["fig03"]["kind"] = "histogram"
    with pytest.raises(checks.ConfigError, match=r"^config: figures\.fig03\.kind: 'histogram'"):
        checks.check_schema(cfg, SCHEMA)
    # ... and by the table itself, should the schema ever let one through
    cfg = _validated_test_config()
    cfg["figures"]["fig03"]["kind"] = "histogram"
    with pytest.raises(
        checks.ConfigError, match=r"^config: figures\.fig03\.kind: unknown figure kind 'histogram'"
    ):
        checks.check_config(copy.deepcopy(cfg), SCHEMA)
    with pytest.raises(ValueError, match="known kinds: inelastic_theory, number_density"):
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
