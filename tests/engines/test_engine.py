"""Tests of the engine registry (granseg.engine)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from granseg.engine import ENGINES, Engine, engine_class, open_engine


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
