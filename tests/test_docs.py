"""The names and paths the documentation sends a reader to exist.

README.md and docs/*.md quote code in backticks. Two kinds of quotation are checked:

- a dotted Python name that starts with one of the project's packages
  (``analysis.convergence.gate``, ``granseg.engine.ENGINES``, ``hardspheres.mc:MCEngine``) resolves:
  the longest importable module prefix is imported and the rest looked up with ``getattr``;
- a relative path that looks like a repository file or folder (it ends in ``.py``, ``.yaml``,
  ``.smk``, ``.md``, ``.rst`` or ``.j2``, or contains a ``/`` after a top-level entry of the
  repository, so that ``n1/n2`` or LAMMPS's ``gran/hooke/history`` are no paths) exists:
  relative to the repository root or to the document's folder, or, for a bare file name, as a
  tracked file of that name anywhere in the repository. Paths under ``results/`` or ``logs/``
  (outputs of a run), globs and placeholders (``workflow/rules/*.smk``, ``results/<case>/``,
  ``{case}``) are not checked.

A dotted name whose second part is a key of the config block of the same name (``theory.z0``,
a key of the ``theory:`` block, quoted in error messages) is a config key, not a Python name.

Inline code spans are checked when the whole span is one name or one path (a span with spaces
is a command or an expression, except that a package-prefixed dotted name inside it is still
checked). Fenced code blocks are checked token by token, except shell blocks (info string
``bash``/``sh``/``shell``/``console``, or every line a command such as ``make ...``,
``snakemake ...``, ``python ...``), whose arguments are command lines, not references.
"""

from __future__ import annotations

import functools
import importlib
import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PACKAGES = ("analysis", "theory", "hardspheres", "granseg", "lammps_inputs")
PATH_SUFFIXES = (".py", ".yaml", ".smk", ".md", ".rst", ".j2")
#: file types that end a dotted word which is a file name, not a Python name (``theory.csv``)
FILE_SUFFIXES = PATH_SUFFIXES + tuple(
    ".csv .json .npz .png .parquet .txt .dump .html .tsv .in .log .toml .cfg .pdf .svg".split()
)
SHELL_INFO = {"bash", "sh", "shell", "console", "shell-session", "zsh"}
SHELL_WORDS = tuple(
    "make snakemake python python3 .venv/ pip git sbatch squeue sinfo apt-get export cd pytest "
    "ruff dot lmp mpirun $ #".split()
)
_IDENT = r"[A-Za-z_]\w*"
#: ``package.module.attr`` or ``package.module:attr.attr``, not followed by a glob, placeholder or /
DOTTED = re.compile(
    rf"(?<![\w./-])((?:{'|'.join(PACKAGES)})(?:\.{_IDENT})+(?::{_IDENT}(?:\.{_IDENT})*)?)"
    r"(?![\w*<{/-])"
)
SPAN = re.compile(r"(?<!`)(`+)(?!`)(.+?)(?<!`)\1(?!`)", re.S)
FENCE = re.compile(r"^(\s*)(```+|~~~+)\s*([\w+-]*)")
NOT_IN_PATHS = "*?[]{}<>()=,;:$§|\\'\""  # globs, placeholders, expressions
OUTPUT_DIRS = ("results", "results_test", "results_bracket", "logs")


def _is_shell_block(info: str, lines: list[str]) -> bool:
    if info.lower() in SHELL_INFO:
        return True
    body = [ln.strip() for ln in lines if ln.strip()]
    return bool(body) and all(ln.startswith(SHELL_WORDS) for ln in body)


def split_markdown(text: str) -> tuple[list[tuple[int, str]], list[tuple[int, str]]]:
    """(inline code spans, tokens of non-shell fenced blocks), each with its line number."""
    spans: list[tuple[int, str]] = []
    tokens: list[tuple[int, str]] = []
    prose: list[tuple[int, str]] = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            prose.append((i + 1, lines[i]))
            i += 1
            continue
        fence, info, start = m.group(2), m.group(3), i + 1
        j = i + 1
        while j < len(lines) and not lines[j].strip().startswith(fence[0] * len(fence)):
            j += 1
        block = lines[i + 1 : j]
        if not _is_shell_block(info, block):
            for k, ln in enumerate(block):
                code = ln.split("#", 1)[0] if info.lower() in ("yaml", "python", "py") else ln
                for tok in code.split():
                    tokens.append((start + 1 + k, tok))
                if info.lower() in ("python", "py"):
                    m_imp = re.match(r"\s*from\s+([\w.]+)\s+import\s+(.+)", code)
                    if m_imp:
                        for name in m_imp.group(2).replace("(", "").replace(")", "").split(","):
                            name = name.split(" as ")[0].strip()
                            if name:
                                tokens.append((start + 1 + k, f"{m_imp.group(1)}.{name}"))
        i = j + 1
    # join the prose so that a code span broken across two lines is seen whole
    joined = "\n".join(ln for _, ln in prose)
    line_of = []
    for n, ln in prose:
        line_of.extend([n] * (len(ln) + 1))
    for m in SPAN.finditer(joined):
        spans.append((line_of[m.start()], " ".join(m.group(2).split())))
    return spans, tokens


@functools.cache
def resolve(name: str) -> str | None:
    """None when ``name`` resolves, else why not."""
    module_part, _, colon_attr = name.partition(":")
    parts = module_part.split(".")
    module, k = None, len(parts)
    while k > 0:
        try:
            module = importlib.import_module(".".join(parts[:k]))
            break
        except ModuleNotFoundError as exc:
            if exc.name is None or not ".".join(parts[:k]).startswith(exc.name):
                raise
            k -= 1
    if module is None:
        return f"no module {parts[0]!r}"
    obj = module
    rest = parts[k:] + (colon_attr.split(".") if colon_attr else [])
    done = ".".join(parts[:k])
    for attr in rest:
        if not hasattr(obj, attr):
            return f"{done} has no attribute {attr!r}"
        obj = getattr(obj, attr)
        done += "." + attr
    return None


def _tracked() -> tuple[set[str], set[str]]:
    try:
        out = subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        out = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.is_file()]
    return set(out), {os.path.basename(p) for p in out}


TRACKED, BASENAMES = _tracked()
#: the repository's top-level files and folders: a path with a ``/`` whose first segment is none
#: of these (``select/cons_tres``, ``gran/hooke/history``) names no file of this repository
TOP_LEVEL = {p.split("/")[0] for p in TRACKED} | set(OUTPUT_DIRS)


@functools.lru_cache(maxsize=1)
def config_keys() -> dict[str, set[str]]:
    """Keys of the config blocks that share a package's name (``theory.z0`` is a config key)."""
    import yaml

    schema = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())
    blocks = schema.get("properties", {})
    return {p: set(blocks.get(p, {}).get("properties", {})) for p in PACKAGES if p in blocks}


def is_config_key(name: str) -> bool:
    parts = name.split(".")
    return len(parts) >= 2 and parts[1] in config_keys().get(parts[0], set())


def looks_like_path(tok: str) -> bool:
    if not tok or tok.startswith(("/", "~", "-")) or any(c in tok for c in NOT_IN_PATHS):
        return False
    if "://" in tok or tok.startswith("www."):
        return False
    if not re.fullmatch(r"[A-Za-z0-9_.][A-Za-z0-9_./-]*", tok):
        return False
    if "/" in tok:
        # a repository path starts at a top-level entry (or is a file the suffix names); n1/n2,
        # d/g and the slashed style names of LAMMPS and SLURM are no paths
        return tok.split("/")[0] in TOP_LEVEL or tok.endswith(PATH_SUFFIXES)
    return tok.endswith(PATH_SUFFIXES) and not tok.startswith(".")


def path_problem(tok: str, doc: Path) -> str | None:
    p = tok.rstrip("/")
    if p.split("/")[0] in OUTPUT_DIRS:
        return None
    if (ROOT / p).exists() or (doc.parent / p).exists():
        return None
    if "/" not in p and p in BASENAMES:
        return None
    if any(t == p or t.startswith(p + "/") for t in TRACKED):
        return None
    return f"no file or folder {tok!r} in the repository"


def _strip(tok: str) -> str:
    tok = tok.strip("`'\",;()[]")
    tok = re.sub(r":\d+$", "", tok)  # path:line
    return tok.rstrip(".:")


def references(doc: Path) -> list[tuple[int, str, str]]:
    """(line, kind, text) of every name and path of ``doc`` that is checked."""
    spans, tokens = split_markdown(doc.read_text(encoding="utf-8"))
    refs: list[tuple[int, str, str]] = []
    for line, span in spans:
        for m in DOTTED.finditer(span):
            if not m.group(1).endswith(FILE_SUFFIXES):
                refs.append((line, "name", m.group(1).rstrip(".")))
        whole = span.strip()
        if " " not in whole and looks_like_path(whole):
            refs.append((line, "path", whole))
    for line, raw in tokens:
        tok = _strip(raw)
        for m in DOTTED.finditer(tok):
            if not m.group(1).endswith(FILE_SUFFIXES):
                refs.append((line, "name", m.group(1).rstrip(".")))
        if looks_like_path(tok) and not DOTTED.fullmatch(tok):
            refs.append((line, "path", tok))
    return refs


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_names_and_paths_exist(doc: Path) -> None:
    problems = []
    for line, kind, text in references(doc):
        why = resolve(text) if kind == "name" else path_problem(text, doc)
        if why and kind == "name" and is_config_key(text):
            continue  # a key of the config's `theory:` block, not a Python name
        if why:
            problems.append(f"{doc.relative_to(ROOT)}:{line}: `{text}`: {why}")
    assert not problems, "the documentation names what does not exist:\n" + "\n".join(problems)


def test_the_checker_finds_what_it_should(tmp_path: Path) -> None:
    doc = tmp_path / "x.md"
    doc.write_text(
        "Read `analysis.convergence.gate.assess_convergence` and `hardspheres.mc:MCEngine`, not\n"
        "`theory.nothing_here` in `config/config.yaml` or `config/missing.yaml`; never\n"
        "`results/<case>/profiles.csv`, `workflow/rules/*.smk`, `n1/n2`, `select/cons_tres`,\n"
        "`theory.csv`, `theory.z0` or `theory.closure`.\n"
        "```\nmake report CONFIG=config/nope.yaml\n```\n"
        "```python\nfrom granseg.dataset import load, nope_either\n```\n"
    )
    refs = {(k, t) for _, k, t in references(doc)}
    assert refs == {
        ("name", "analysis.convergence.gate.assess_convergence"),
        ("name", "hardspheres.mc:MCEngine"),
        ("name", "theory.nothing_here"),
        ("path", "config/config.yaml"),
        ("path", "config/missing.yaml"),
        ("name", "granseg.dataset"),
        ("name", "granseg.dataset.load"),
        ("name", "granseg.dataset.nope_either"),
        ("name", "theory.z0"),
        ("name", "theory.closure"),
    }
    bad = {
        t
        for _, k, t in references(doc)
        if (resolve(t) and not is_config_key(t) if k == "name" else path_problem(t, doc))
    }
    assert bad == {
        "theory.nothing_here",
        "theory.closure",  # no key of the `theory:` block
        "config/missing.yaml",
        "granseg.dataset.nope_either",
    }
