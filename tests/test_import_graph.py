"""tools/import_graph.py: the package import graph, its cycles and the forbidden edges."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SCRIPT = REPO / "tools" / "import_graph.py"


def _load():
    spec = importlib.util.spec_from_file_location("import_graph", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["import_graph"] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


ig = _load()


def _write(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def _run(root: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), "--root", str(root), *args],
        capture_output=True,
        text=True,
        check=False,
    )


CYCLIC = {
    "hardspheres/__init__.py": "",
    "hardspheres/mc.py": "import math\nfrom analysis.dump import write_frame\n",
    "analysis/__init__.py": "",
    "analysis/dump.py": "def write_frame():\n    from hardspheres import checkpoint\n",
    "analysis/profiles.py": "from . import dump\nimport numpy\n",
    "theory/__init__.py": "",
    "theory/thermo.py": "import numpy as np\n",
    "granseg/__init__.py": "",
    "granseg/eos.py": "",
    "workflow/scripts/bin_profiles.py": "from analysis.profiles import main\n",
}

CLEAN = {
    "granseg/__init__.py": "",
    "granseg/io.py": "import os\n",
    "hardspheres/__init__.py": "",
    "hardspheres/mc.py": "from granseg.io import atomic_write\n",
    "lammps_inputs/__init__.py": "",
    "lammps_inputs/chunks.py": "from granseg import io\nfrom hardspheres import mc\n",
    "analysis/__init__.py": "",
    "analysis/observables/profiles.py": (
        "from granseg.io import atomic_write\nfrom theory import thermo\n"
    ),
    "analysis/report/figures.py": "from analysis.observables.profiles import read\n",
    "theory/__init__.py": "",
    "theory/thermo.py": "from granseg.eos import z\n",
    "workflow/scripts/simulate_mc.py": "from hardspheres.mc import run_mc\n",
}


def test_synthetic_cycle_is_found_with_its_evidence(tmp_path):
    root = _write(tmp_path, CYCLIC)
    graph = ig.package_graph(ig.collect_imports(root))
    # the two cross-package imports, one of them inside a function; the relative import and
    # the third-party imports are not edges
    assert set(graph) == {
        ("hardspheres", "analysis"),
        ("analysis", "hardspheres"),
        ("workflow", "analysis"),
    }
    (lazy,) = graph[("analysis", "hardspheres")]
    assert (lazy.path, lazy.line, lazy.lazy) == ("analysis/dump.py", 2, True)
    (eager,) = graph[("hardspheres", "analysis")]
    assert (eager.path, eager.line, eager.lazy) == ("hardspheres/mc.py", 2, False)
    assert ig.find_cycles(graph) == [["analysis", "hardspheres"]]
    assert ig.forbidden_edges(graph) == [("analysis", "hardspheres"), ("hardspheres", "analysis")]


def test_check_mode_fails_on_the_cycle_and_passes_a_clean_tree(tmp_path):
    bad = _run(_write(tmp_path / "bad", CYCLIC), "--check")
    assert bad.returncode == 1, bad.stdout + bad.stderr
    assert "analysis -> hardspheres -> analysis" in bad.stdout
    # without --check the same tree only reports
    assert _run(tmp_path / "bad").returncode == 0

    good = _run(_write(tmp_path / "good", CLEAN), "--check")
    assert good.returncode == 0, good.stdout + good.stderr
    assert "cycles: none" in good.stdout and "forbidden edges: none" in good.stdout


@pytest.mark.parametrize(
    "edge",
    [
        ("theory", "hardspheres"),
        ("theory", "lammps_inputs"),
        ("theory", "analysis"),
        ("lammps_inputs", "analysis"),
        ("analysis", "lammps_inputs"),
        ("granseg", "theory"),
    ],
)
def test_each_forbidden_direction_fails_check_without_a_cycle(tmp_path, edge):
    src, dst = edge
    files = dict(CLEAN)
    files[f"{dst}/__init__.py"] = ""
    files[f"{src}/extra.py"] = f"def f():\n    import {dst}.thermo\n"
    graph = ig.package_graph(ig.collect_imports(_write(tmp_path, files)))
    assert edge in graph
    assert ig.forbidden_edges(graph) == [edge]
    assert _run(tmp_path, "--check").returncode == 1


def test_longer_cycles_are_listed_once():
    edges = [("a", "b"), ("b", "c"), ("c", "a"), ("c", "b"), ("a", "c")]
    assert ig.find_cycles(edges) == [["a", "c"], ["b", "c"], ["a", "b", "c"]]


def test_repository_graph_points_at_real_import_lines(capsys):
    # the graph is printed and every edge is checked against the source it cites
    imports = ig.collect_imports(REPO)
    assert imports, "the packages import each other somewhere"
    for imp in imports:
        line = (REPO / imp.path).read_text(encoding="utf-8").splitlines()[imp.line - 1]
        assert "import" in line and imp.target in line, (imp, line)
        assert imp.source != imp.target
    assert ig.main(["--root", str(REPO)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("package import graph of ")
    for a, b in ig.package_graph(imports):
        assert f"  {a} -> {b}   [" in out


def test_repository_has_no_cycle_and_no_forbidden_edge(capsys):
    assert ig.main(["--root", str(REPO), "--check"]) == 0, capsys.readouterr().out
    out = capsys.readouterr().out
    assert "cycles: none" in out and "forbidden edges: none" in out
    # theory is pure theory: it imports only theory and the neutral layer
    graph = ig.package_graph(ig.collect_imports(REPO))
    assert {b for a, b in graph if a == "theory"} <= {"granseg"}
    assert not [b for a, b in graph if a == "granseg"]


@pytest.mark.parametrize(
    ("path", "text", "finding"),
    [
        # a room imports a room above it (observables < report)
        (
            "analysis/observables/extra.py",
            "def f():\n    from analysis.report import figures\n",
            "analysis.observables -> analysis.report",
        ),
        # a module outside every room
        ("analysis/loose.py", "import numpy\n", "analysis/loose.py"),
        # an import of analysis that names no room
        (
            "analysis/reading/extra.py",
            "from analysis import loose\n",
            "analysis.reading -> analysis",
        ),
    ],
)
def test_rooms_of_analysis_import_only_downwards_and_hold_every_module(
    tmp_path, path, text, finding
):
    files = {**CLEAN, path: text}
    out = _run(_write(tmp_path, files), "--check")
    assert out.returncode == 1, out.stdout
    assert finding in out.stdout
    good = _run(_write(tmp_path / "good", CLEAN), "--check")
    assert "analysis.report -> analysis.observables" in good.stdout
    assert "forbidden room edges (upwards): none" in good.stdout


def test_repository_rooms_are_the_documented_ones():
    """Every folder of analysis is a room of ANALYSIS_ROOMS, lowest first as documented."""
    rooms = sorted(p.name for p in (REPO / "analysis").iterdir() if (p / "__init__.py").is_file())
    assert rooms == sorted(ig.ANALYSIS_ROOMS)
    imports, loose = ig.room_imports(REPO)
    assert loose == []
    assert ig.forbidden_room_edges(ig.package_graph(imports)) == []
