"""Print the longest functions and methods of the repository's packages and workflow scripts.

The length of a function is the number of source lines from its ``def`` line (decorators
excluded) to its last line, docstring and comments included, as Python's ``ast`` reports
them (``end_lineno - lineno + 1``); the ``code`` column leaves the docstring out. Nested
functions are listed on their own and also count towards the function that contains them.

Usage::

    python tools/longest_functions.py            # the 5 longest
    python tools/longest_functions.py -n 20      # the 20 longest
    python tools/longest_functions.py --code     # ranked by lines without the docstring
    python tools/longest_functions.py --max 60   # also exit 1 if one is longer than 60 lines
    python tools/longest_functions.py --root DIR # another tree with the same layout

Only the standard library is used, so the script runs before any install.
"""

from __future__ import annotations

import argparse
import ast
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

__all__ = ["SOURCES", "Function", "functions", "longest", "main"]

#: Folders searched (the packages and the workflow scripts), relative to the root.
SOURCES = ("granseg", "hardspheres", "lammps_inputs", "analysis", "theory", "workflow")


@dataclass(frozen=True)
class Function:
    """One function or method definition.

    Attributes
    ----------
    path : str
        File, relative to the root.
    name : str
        Qualified name inside the file (``Class.method``, ``outer.inner``).
    line : int
        Line of the ``def``.
    lines : int
        Number of lines from the ``def`` to the last line of the body.
    code : int
        ``lines`` without the docstring's lines.
    """

    path: str
    name: str
    line: int
    lines: int
    code: int


def _docstring_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    first = node.body[0]
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        return first.end_lineno - first.lineno + 1
    return 0


def _walk(node: ast.AST, prefix: str, path: str) -> Iterator[Function]:
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
            name = f"{prefix}{child.name}"
            lines = child.end_lineno - child.lineno + 1
            yield Function(path, name, child.lineno, lines, lines - _docstring_lines(child))
            yield from _walk(child, f"{name}.", path)
        elif isinstance(child, ast.ClassDef):
            yield from _walk(child, f"{prefix}{child.name}.", path)
        else:
            yield from _walk(child, prefix, path)


def functions(root: Path) -> list[Function]:
    """Every function and method in the ``*.py`` files under :data:`SOURCES` of ``root``."""
    out: list[Function] = []
    for folder in SOURCES:
        for file in sorted((root / folder).rglob("*.py")):
            rel = file.relative_to(root).as_posix()
            tree = ast.parse(file.read_text(), filename=rel)
            out.extend(_walk(tree, "", rel))
    return out


def longest(root: Path, n: int, code: bool = False) -> list[Function]:
    """The ``n`` longest functions of :func:`functions`, longest first (ties by path, line).

    ``code`` ranks by the lines without the docstring.
    """

    def size(f: Function) -> int:
        return f.code if code else f.lines

    return sorted(functions(root), key=lambda f: (-size(f), f.path, f.line))[:n]


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point (see the module docstring); returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=5, help="how many to print (default 5)")
    parser.add_argument("--code", action="store_true", help="rank by lines without docstring")
    parser.add_argument("--max", type=int, default=None, help="exit 1 above this many lines")
    parser.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1])
    args = parser.parse_args(argv)
    if args.n < 1:
        parser.error("-n must be at least 1")
    top = longest(args.root, args.n, args.code)
    width = max(len(f"{f.path}:{f.line}") for f in top)
    print(f"{'lines':>5}  {'code':>5}  {'where':<{width}}  function")
    for f in top:
        print(f"{f.lines:5d}  {f.code:5d}  {f'{f.path}:{f.line}':<{width}}  {f.name}")
    if args.max is not None:
        size = (lambda f: f.code) if args.code else (lambda f: f.lines)
        over = [f for f in functions(args.root) if size(f) > args.max]
        if over:
            print(f"{len(over)} functions longer than {args.max} lines", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
