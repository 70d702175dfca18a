"""Print the package-level import graph of the repository and its cycles.

Nodes are the top-level packages (``granseg``, ``hardspheres``, ``lammps_inputs``,
``analysis``, ``theory``) and the workflow scripts (``workflow/scripts/*.py``, one node named
``workflow``). An edge ``a -> b`` means that some module of ``a`` imports a module of ``b``
(at module level or inside a function: a lazy import is still a dependency). Imports of
anything else (the standard library, numpy, snakemake, ...) are ignored.

Usage::

    python tools/import_graph.py            # print the graph, its cycles, forbidden edges
    python tools/import_graph.py --check    # the same; exit 1 on a cycle or a forbidden edge
    python tools/import_graph.py --root DIR # another tree with the same layout

The import direction the project keeps (docs/architecture.md):

* the engines (``hardspheres``, ``lammps_inputs``) never import ``analysis``;
* ``analysis`` never imports an engine;
* ``theory`` imports neither an engine nor ``analysis``;
* ``granseg`` (the neutral layer) imports none of the other packages.

Inside ``analysis`` the same is checked one level down: its sub-packages (the rooms of
:data:`ANALYSIS_ROOMS`, lowest first: reading frames, convergence statistics and the gate,
observables, comparison with theory, the report) form a second graph, in which a room may import
only the rooms below it, and ``analysis`` holds no module outside a room.

Only the standard library is used (``ast``), so the script runs before any install.
"""

from __future__ import annotations

import argparse
import ast
import os
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "PACKAGES",
    "ENGINES",
    "FORBIDDEN",
    "Import",
    "collect_imports",
    "package_graph",
    "find_cycles",
    "forbidden_edges",
    "ANALYSIS_ROOMS",
    "room_imports",
    "forbidden_room_edges",
    "main",
]

#: Top-level packages of the repository (directories with an ``__init__.py``).
PACKAGES = ("granseg", "hardspheres", "lammps_inputs", "analysis", "theory")
#: Name of the node that stands for ``workflow/scripts/*.py``.
WORKFLOW = "workflow"
#: The simulation engines.
ENGINES = ("hardspheres", "lammps_inputs")
#: Forbidden edges (importer, imported): the import direction of the module docstring.
FORBIDDEN = frozenset(
    [(e, "analysis") for e in ENGINES]
    + [("analysis", e) for e in ENGINES]
    + [("theory", e) for e in ENGINES]
    + [("theory", "analysis")]
    + [("granseg", p) for p in PACKAGES if p != "granseg"]
)


#: The sub-packages of ``analysis``, lowest first: a room imports only rooms before it.
ANALYSIS_ROOMS = ("reading", "convergence", "observables", "comparison", "report")


@dataclass(frozen=True)
class Import:
    """One import statement that crosses from one node of the graph to another.

    Attributes
    ----------
    source, target : str
        Importing and imported node (a package name or ``"workflow"``).
    path : str
        File of the statement, relative to the root.
    line : int
        Line number of the statement.
    module : str
        The imported module as written (``"analysis.dump"``).
    lazy : bool
        True if the statement sits inside a function or method.
    """

    source: str
    target: str
    path: str
    line: int
    module: str
    lazy: bool


def _source_files(root: Path) -> Iterator[tuple[str, Path]]:
    """(node, file) for every Python file of the graph's nodes under ``root``."""
    for pkg in PACKAGES:
        base = root / pkg
        if (base / "__init__.py").is_file():
            for path in sorted(base.rglob("*.py")):
                yield pkg, path
    scripts = root / "workflow" / "scripts"
    if scripts.is_dir():
        for path in sorted(scripts.glob("*.py")):
            yield WORKFLOW, path


def _imported_modules(tree: ast.AST, own_package: str) -> Iterator[tuple[str, int, bool]]:
    """(module, line, lazy) for every import in a parsed file; relative imports resolve to
    ``own_package``."""

    def visit(node: ast.AST, lazy: bool) -> Iterator[tuple[str, int, bool]]:
        for child in ast.iter_child_nodes(node):
            inner = lazy or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)
            if isinstance(child, ast.Import):
                for alias in child.names:
                    yield alias.name, child.lineno, lazy
            elif isinstance(child, ast.ImportFrom):
                if child.level:  # from . import x, from .mod import y
                    yield own_package, child.lineno, lazy
                elif child.module:
                    yield child.module, child.lineno, lazy
            yield from visit(child, inner)

    yield from visit(tree, False)


def collect_imports(root: Path) -> list[Import]:
    """Every import under ``root`` from one node of the graph to another node.

    Parameters
    ----------
    root : pathlib.Path
        Repository root (the folder that holds the packages and ``workflow/``).

    Returns
    -------
    list of Import
        In file order; imports within one node are left out.

    Raises
    ------
    SyntaxError
        If a file does not parse (the message names it).
    """
    nodes = set(PACKAGES)
    found = []
    for node, path in _source_files(root):
        rel = path.relative_to(root).as_posix()
        try:
            tree = ast.parse(path.read_text(encoding="utf-8"), filename=rel)
        except SyntaxError as err:
            raise SyntaxError(f"{rel}: cannot parse: {err}") from err
        own = node if node != WORKFLOW else ""
        for module, line, lazy in _imported_modules(tree, own):
            top = module.split(".")[0]
            if top in nodes and top != node:
                found.append(Import(node, top, rel, line, module, lazy))
    return found


def room_imports(root: Path) -> tuple[list[Import], list[str]]:
    """Imports between the rooms of ``analysis`` and the modules that sit in no room.

    Parameters
    ----------
    root : pathlib.Path
        Repository root.

    Returns
    -------
    imports : list of Import
        Nodes are ``"analysis.<room>"``; imports within one room are left out.
    loose : list of str
        Files of ``analysis`` outside every room (``__init__.py`` excepted) and folders that are not
        rooms.
    """
    base = root / "analysis"
    found, loose = [], []
    if not (base / "__init__.py").is_file():
        return found, loose
    for path in sorted(base.rglob("*.py")):
        parts = path.relative_to(base).parts
        rel = path.relative_to(root).as_posix()
        if len(parts) == 1:
            if parts[0] != "__init__.py":
                loose.append(rel)
            continue
        if parts[0] not in ANALYSIS_ROOMS:
            loose.append(rel)
            continue
        source = f"analysis.{parts[0]}"
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=rel)
        for module, line, lazy in _imported_modules(tree, source):
            names = module.split(".")
            if names[0] != "analysis":
                continue
            if len(names) < 2 or names[1] not in ANALYSIS_ROOMS:
                found.append(Import(source, module, rel, line, module, lazy))
            elif f"analysis.{names[1]}" != source:
                found.append(Import(source, f"analysis.{names[1]}", rel, line, module, lazy))
    return found, loose


def forbidden_room_edges(edges: Iterable[tuple[str, str]]) -> list[tuple[str, str]]:
    """Room edges that import upwards (a room after the importer in :data:`ANALYSIS_ROOMS`) or
    import a module of ``analysis`` outside every room.

    Examples
    --------
    >>> forbidden_room_edges([("analysis.report", "analysis.reading"),
    ...                       ("analysis.reading", "analysis.report")])
    [('analysis.reading', 'analysis.report')]
    """
    rank = {f"analysis.{r}": i for i, r in enumerate(ANALYSIS_ROOMS)}
    return sorted({(a, b) for a, b in edges if b not in rank or rank.get(a, -1) < rank[b]})


def package_graph(imports: Iterable[Import]) -> dict[tuple[str, str], list[Import]]:
    """Group imports by edge ``(source, target)``, edges sorted by name."""
    graph: dict[tuple[str, str], list[Import]] = {}
    for imp in imports:
        graph.setdefault((imp.source, imp.target), []).append(imp)
    return dict(sorted(graph.items()))


def find_cycles(edges: Iterable[tuple[str, str]]) -> list[list[str]]:
    """All elementary cycles of a small directed graph, each as a list of nodes.

    Each cycle is listed once, starting at its alphabetically smallest node
    (``["a", "b"]`` is ``a -> b -> a``). The graph has a handful of nodes, so a depth-first
    enumeration is enough.

    Examples
    --------
    >>> find_cycles([("a", "b"), ("b", "a"), ("b", "c")])
    [['a', 'b']]
    >>> find_cycles([("a", "b"), ("b", "c")])
    []
    """
    succ: dict[str, set[str]] = {}
    for a, b in edges:
        succ.setdefault(a, set()).add(b)
    cycles = []
    for start in sorted(succ):
        # cycles whose smallest node is `start`: search only through larger nodes
        stack = [(start, [start])]
        while stack:
            node, path = stack.pop()
            for nxt in sorted(succ.get(node, ()), reverse=True):
                if nxt == start:
                    cycles.append(path)
                elif nxt > start and nxt not in path:
                    stack.append((nxt, path + [nxt]))
    return sorted(cycles, key=lambda c: (len(c), c))


def forbidden_edges(edges: Iterable[tuple[str, str]]) -> list[tuple[str, str]]:
    """The edges that break the import direction (:data:`FORBIDDEN`)."""
    return sorted(set(edges) & FORBIDDEN)


def _graph_lines(graph, bad: list[tuple[str, str]], cycles_label: str, bad_label: str) -> list[str]:
    """The edges of a graph with their evidence, its cycles and its forbidden edges, as lines."""
    lines = []
    for (a, b), imps in graph.items():
        where = ", ".join(f"{i.path}:{i.line}{' (lazy)' if i.lazy else ''}" for i in imps)
        lines.append(f"  {a} -> {b}   [{len(imps)}] {where}")
    cycles = find_cycles(graph)
    lines.append(f"{cycles_label}:" + ("" if cycles else " none"))
    lines += ["  " + " -> ".join(c + [c[0]]) for c in cycles]
    lines.append(f"{bad_label}:" + ("" if bad else " none"))
    lines += [f"  {a} -> {b}" for a, b in bad]
    return lines


def _report(root: Path) -> tuple[str, bool]:
    graph = package_graph(collect_imports(root))
    lines = [f"package import graph of {os.path.relpath(root)}:"]
    if not graph:
        lines.append("  (no imports between packages)")
    bad = forbidden_edges(graph)
    lines += _graph_lines(graph, bad, "cycles", "forbidden edges")
    rimports, loose = room_imports(root)
    rgraph = package_graph(rimports)
    rbad = forbidden_room_edges(rgraph)
    lines.append("rooms of analysis (lowest first: " + ", ".join(ANALYSIS_ROOMS) + "):")
    lines += _graph_lines(rgraph, rbad, "room cycles", "forbidden room edges (upwards)")
    lines.append("modules of analysis outside a room:" + ("" if loose else " none"))
    lines += [f"  {p}" for p in loose]
    cycles = find_cycles(graph) or find_cycles(rgraph)
    return "\n".join(lines), bool(cycles or bad or rbad or loose)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--root",
        type=Path,
        default=Path(__file__).resolve().parent.parent,
        help="repository root (default: the folder above tools/)",
    )
    parser.add_argument(
        "--check", action="store_true", help="exit 1 on a cycle or a forbidden edge"
    )
    args = parser.parse_args(argv)
    if not args.root.is_dir():
        parser.error(f"--root {args.root}: not a directory")
    text, failed = _report(args.root)
    print(text)
    return 1 if (args.check and failed) else 0


if __name__ == "__main__":
    sys.exit(main())
