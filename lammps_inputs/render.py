"""Render the package's jinja2 LAMMPS templates (``lammps_inputs/*.in.j2``).

Templates are rendered with :class:`jinja2.StrictUndefined`, so a parameter the template
uses but the caller did not pass is an error, never an empty string (house style §9). Every
rendered input starts with a comment header that lists all parameters (sorted) and the seed;
:func:`render_input` builds that header and passes it to the template as ``header``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jinja2

from granseg.io import atomic_write_text

__all__ = ["TEMPLATE_DIR", "make_header", "render_input", "render_string"]

#: Directory holding the ``*.in.j2`` templates (shipped as package data).
TEMPLATE_DIR = Path(__file__).resolve().parent

_ENV = jinja2.Environment(
    loader=jinja2.FileSystemLoader(TEMPLATE_DIR),
    undefined=jinja2.StrictUndefined,
    keep_trailing_newline=True,
    trim_blocks=True,
    lstrip_blocks=True,
    autoescape=False,
)

_RESERVED = ("header", "template_name")


def _fail(message: str) -> None:
    """Template helper: ``{{ fail("...") }}`` aborts rendering with ``message``."""
    raise jinja2.TemplateRuntimeError(message)


_ENV.globals["fail"] = _fail


def make_header(template_name: str, params: Mapping[str, Any]) -> str:
    """Comment header of a rendered input: template, seed and every parameter, one per line.

    Parameters
    ----------
    template_name : str
        Name of the template (e.g. ``"chute.in.j2"``).
    params : Mapping
        The render parameters; must contain ``seed``.

    Returns
    -------
    str
        Lines starting with ``#``, ending with a newline.
    """
    if "seed" not in params:
        raise KeyError("render parameters must contain 'seed' (it is recorded in the header)")
    lines = [
        f"# granseg LAMMPS input rendered from lammps_inputs/{template_name}",
        f"# seed = {params['seed']}",
        "# parameters:",
    ]
    width = max(len(k) for k in params)
    for key in sorted(params):
        value = str(params[key]).replace("\n", " ")
        lines.append(f"#   {key:<{width}} = {value}")
    return "\n".join(lines) + "\n"


def render_string(template_name: str, params: Mapping[str, Any]) -> str:
    """Render a template to text (see :func:`render_input`; nothing is written)."""
    clash = [k for k in _RESERVED if k in params]
    if clash:
        raise KeyError(f"parameter names reserved by the renderer: {clash}")
    header = make_header(template_name, params)
    template = _ENV.get_template(template_name)
    text = template.render(dict(params), header=header, template_name=template_name)
    if not text.startswith(header):
        raise RuntimeError(f"template {template_name} must start with '{{{{ header }}}}'")
    return text


def render_input(template_name: str, params: Mapping[str, Any], out_path: str | os.PathLike) -> str:
    """Render ``template_name`` with ``params`` and write it atomically to ``out_path``.

    Parameters
    ----------
    template_name : str
        A template in :data:`TEMPLATE_DIR`, e.g. ``"chute.in.j2"`` or ``"collision.in.j2"``.
    params : Mapping
        Values for every variable the template uses, including ``seed`` and all file
        names LAMMPS writes (log, dump, chunk averages, restart files), so parallel jobs
        never collide. Missing values raise :class:`jinja2.exceptions.UndefinedError`.
    out_path : str or os.PathLike
        Where to write the input; written to a temporary file in the same directory and
        moved into place, so a reader never sees half an input.

    Returns
    -------
    str
        The rendered text.
    """
    text = render_string(template_name, params)
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, text)
    return text
