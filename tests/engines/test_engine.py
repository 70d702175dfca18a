"""Tests of the engine registry (granseg.engine)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from granseg.engine import (
    ENGINE_KINDS,
    ENGINES,
    Engine,
    EngineSpec,
    case_fields,
    engine_checks,
    engine_class,
    engine_kind,
    engine_spec,
    engines_of_kind,
    is_chute,
    open_engine,
)


def test_unknown_engine_is_refused_naming_the_field(tmp_path):
    msg = r"cases\.x\.engine: unknown engine 'ideal'; known engines: dem, edmd, .*mc"
    with pytest.raises(ValueError, match=msg):
        open_engine("ideal", {}, tmp_path, field="cases.x.engine")
    with pytest.raises(ValueError, match="engine: unknown engine 3"):
        engine_class(3)


@pytest.mark.parametrize("name", ["mc", "edmd"])
def test_registered_hard_sphere_engines_meet_the_protocol(name):
    cls = engine_class(name)
    assert cls.name == name and callable(cls.open)
    for attr in ("time", "advance", "metadata", "finalize"):
        assert callable(getattr(cls, attr))
    assert {"mc", "edmd", "dem"} <= set(ENGINES)
    assert isinstance(Engine, type)


def test_granseg_imports_no_engine_analysis_or_theory_package():
    code = (
        "import sys, granseg.engine, granseg.io; "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('hardspheres', 'analysis', 'theory', 'lammps_inputs')))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "[]"


def test_every_registered_engine_has_a_complete_spec():
    for name, spec in ENGINES.items():
        assert spec.kind in ENGINE_KINDS
        assert all(callable(check) for check in engine_checks(name))
        fields = case_fields(name)
        assert fields[:2] == ("radius_ratio", "density_ratio")
        assert ("beta_deg" in fields) == (spec.kind == "chute"), name
        assert ("temperature" in fields) == (spec.kind == "box"), name
        assert spec.length_scale > 0 and spec.velocity_scale > 0


def test_the_spec_describes_the_paper_engines():
    assert "mc" in engines_of_kind("box")
    assert {"edmd", "dem"} <= set(engines_of_kind("chute"))
    assert is_chute("dem") and not is_chute("mc")
    dem = engine_spec("dem")
    assert dict(dem.outputs) == {"chunks_1": "chunks_1.txt", "chunks_2": "chunks_2.txt"}
    assert dem.length_scale / dem.velocity_scale == pytest.approx(2.0**0.5)  # sqrt(d/g) in R1
    assert dem.writes_own_log and dem.profile_keys == ("bin_width",)
    assert case_fields("mc") == (
        "radius_ratio", "density_ratio", "temperature", "box_width", "z0", "agreement_height",
    )  # fmt: skip


def test_kind_of_a_case_summary_or_of_its_engine():
    assert engine_kind({"engine": "edmd"}) == "chute"
    assert engine_kind({"engine": "unregistered", "kind": "box"}) == "box"
    with pytest.raises(ValueError, match=r"cases\.x\.engine: unknown engine 'nope'"):
        engine_kind({"engine": "nope"}, field="cases.x.engine")
    with pytest.raises(ValueError, match="EngineSpec.kind"):
        EngineSpec("m:C", kind="slab")
