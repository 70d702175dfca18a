"""The table of report figure kinds that the one generic figure rule dispatches on.

Every entry of ``figures:`` in the configuration names a ``kind``; the workflow's rule
``figure`` runs ``workflow/scripts/figure.py``, which looks the kind up here and calls its
plotting function with the figure's profile and theory tables. Adding a figure kind is

1. a plotting function (``analysis.figures`` or another module) with the signature of
   :data:`FIGURE_ARGUMENTS`, writing the PNG and its CSV table;
2. its entry in :data:`FIGURE_KINDS` (function, caption, how many cases it draws, which kinds of
   engine, :data:`granseg.engine.ENGINE_KINDS`);
3. its caption: a ``{% elif kind == "<kind>" %}`` section of ``workflow/report/figure.rst`` (and of
   ``workflow/report/comparison_table.rst`` for its table);
4. the value in the ``kind`` enum of ``$defs.figure`` in ``workflow/schemas/config.schema.yaml``.

``tests/analysis/test_figure_kinds.py`` fails when any of the four disagree. The functions are
named by ``"module:attribute"`` strings and imported only when a figure is drawn, so the
start-up configuration checks read this table without importing matplotlib or the theory.

Examples
--------
>>> sorted(FIGURE_KINDS)  # doctest: +NORMALIZE_WHITESPACE
['inelastic_theory', 'number_density', 'number_ratio', 'regime_map', 'segregation_map',
 'temperature', 'volume_fraction']
>>> figure_kind("histogram", field="figures.f1.kind")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: figures.f1.kind: unknown figure kind 'histogram'; known kinds: inelastic_theory, ...
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["FigureKind", "FIGURE_KINDS", "FIGURE_ARGUMENTS", "figure_kind", "plotting_function"]

#: Keyword arguments every plotting function takes after ``(profiles, theory, png, csv)``:
#: the figure's identity and the case summaries the workflow passes (``figure_params``).
FIGURE_ARGUMENTS: tuple[str, ...] = ("name", "paper_figure", "title", "cases", "comparison")


@dataclass(frozen=True)
class FigureKind:
    """One figure kind.

    Attributes
    ----------
    function : str
        ``"module:attribute"`` of the plotting function, called as
        ``function(profiles, theory, png, csv, name=, paper_figure=, title=, cases=,
        comparison=)`` and returning the figure's table (a DataFrame).
    caption : str
        What the figure shows (one line; the report caption is the kind's section of
        ``workflow/report/figure.rst``).
    single_case : bool
        The figure draws exactly one case.
    engine_kinds : tuple of str or None
        Kinds of engine (:data:`granseg.engine.ENGINE_KINDS`) whose cases the figure can draw
        (None: any).
    min_cases : int
        Fewest cases the figure needs.
    source : str
        Which configuration block the figure's ``cases`` names: ``"cases"`` (simulated cases;
        the plotting function gets their ``profiles.csv`` and ``theory.csv``) or
        ``"regime_maps"`` (regime maps; it gets the ``regime.json`` record of every point of
        the named maps as ``profiles`` and no theory).
    """

    function: str
    caption: str
    single_case: bool = False
    engine_kinds: tuple[str, ...] | None = None
    min_cases: int = 1
    source: str = "cases"


#: kind -> :class:`FigureKind`. The ``kind`` enum of the schema holds exactly these names.
FIGURE_KINDS: dict[str, FigureKind] = {
    "number_density": FigureKind(
        "analysis.figures:figure_number_density",
        "number densities n1(z), n2(z) of one case with the theory",
        single_case=True,
    ),
    "number_ratio": FigureKind(
        "analysis.figures:figure_number_ratio",
        "ln(n1/n2) against height of several cases with the theory and the slope table",
    ),
    "volume_fraction": FigureKind(
        "analysis.figures:figure_volume_fraction",
        "volume fraction against height of several cases with the theory's smeared nu",
    ),
    "temperature": FigureKind(
        "analysis.figures:figure_temperature",
        "granular temperature of one chute case with the quadratic fit the theory uses",
        single_case=True,
        engine_kinds=("chute",),
    ),
    "segregation_map": FigureKind(
        "analysis.figures:figure_segregation_map",
        "steady ln(n1/n2) slope against the swept parameter: simulation and three theories",
        min_cases=2,
    ),
    "regime_map": FigureKind(
        "analysis.regime:figure_regime_map",
        "regime map of the frictionless chute: rest / steady / runaway against angle, base and lid",
        source="regime_maps",
    ),
    "inelastic_theory": FigureKind(
        "analysis.inelastic:figure_inelastic_theory",
        "chute slopes against the paper's elastic theory and the inelastic GHD theory; T1/T2",
        engine_kinds=("chute",),
    ),
}


def figure_kind(kind: str, *, field: str = "kind") -> FigureKind:
    """The table entry of ``kind``.

    Raises
    ------
    ValueError
        For a kind not in :data:`FIGURE_KINDS`, naming ``field`` and the known kinds.
    """
    if not isinstance(kind, str) or kind not in FIGURE_KINDS:
        raise ValueError(
            f"{field}: unknown figure kind {kind!r}; known kinds: {', '.join(sorted(FIGURE_KINDS))}"
        )
    return FIGURE_KINDS[kind]


def plotting_function(kind: str) -> Callable:
    """Import and return the plotting function of ``kind``."""
    module, _, attr = figure_kind(kind).function.partition(":")
    return getattr(importlib.import_module(module), attr)
