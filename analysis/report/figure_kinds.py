"""The table of report figure kinds: the one figure rule reads everything from here.

Every figure of the report is an entry ``{kind, cases, paper_figure, title}`` that the workflow's
one rule ``figure`` draws with ``workflow/scripts/figure.py``: the user's entries under
``figures:``, and the entries the workflow implies from other blocks
(``workflow/config_checks.py`` ``implied_figures``: one ``chute_theory`` figure per
``chute_theory:`` entry, one ``widom`` figure of the ``widom:`` cases, one ``dynamics`` figure
per engine of the ``dynamics:`` cases, one ``convergence`` panel per chute case). The kind's
entry in :data:`FIGURE_KINDS` says which files the rule gives the plotting function
(:attr:`FigureKind.inputs`, resolved by :func:`input_files`), which configuration block its
``cases`` name, how many and which engines it draws, and where the report files it; the
caption is the kind's section of the one template ``workflow/report/figure.rst`` (the figure and
its table). Every plotting function is called alike::

    function(profiles, theory, png, csv, name=, paper_figure=, title=, cases=, comparison=)

Adding a figure kind (e.g. of a new observable of the profiles) and drawing it is four files:

1. a plotting function with that signature (``analysis.report.figures``,
   ``analysis.report.figures_beyond`` or another report-side module), writing the PNG and its CSV
   table through :mod:`granseg.io` and returning the table;
2. its entry in :data:`FIGURE_KINDS` (function, one-line caption, its inputs, how many cases it
   draws, which kinds of engine, :data:`granseg.engine.ENGINE_KINDS`);
3. its caption: a ``{% elif kind == "<kind>" %}`` section of ``workflow/report/figure.rst``
   (what the figure shows, then what its table holds);
4. an entry under ``figures:`` of a configuration naming the kind, which draws it.

The schema lists no kinds: the start-up check (``workflow/config_checks.py``) refuses a kind
that is not in this table, naming ``figures.<name>.kind``.
``tests/analysis/test_figure_kinds.py`` fails when 1–3 disagree (and renders every caption
section). The functions are named by ``"module:attribute"`` strings and imported only when a
figure is drawn, so the start-up configuration checks read this table without importing
matplotlib or the theory.

Examples
--------
>>> sorted(FIGURE_KINDS)  # doctest: +NORMALIZE_WHITESPACE
['chute_theory', 'convergence', 'dynamics', 'inelastic_theory', 'number_density',
 'number_ratio', 'regime_map', 'segregation_map', 'temperature', 'volume_fraction', 'widom']
>>> input_files("widom", ["R0.7_T1"], "results")
{'profiles': ['results/R0.7_T1/widom.csv'], 'theory': ['results/R0.7_T1/widom.json']}
>>> figure_kind("histogram", field="figures.f1.kind")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: figures.f1.kind: unknown figure kind 'histogram'; known kinds: chute_theory, ...
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass

__all__ = [
    "FigureKind",
    "FIGURE_KINDS",
    "FIGURE_ARGUMENTS",
    "SOURCES",
    "figure_kind",
    "input_files",
    "plotting_function",
]

#: Keyword arguments every plotting function takes after ``(profiles, theory, png, csv)``:
#: the figure's identity and the summaries the workflow passes (``figure_params``).
FIGURE_ARGUMENTS: tuple[str, ...] = ("name", "paper_figure", "title", "cases", "comparison")

#: What a figure's ``cases`` may name: source -> (configuration block, what its entries are).
SOURCES: dict[str, tuple[str, str]] = {
    "cases": ("cases", "simulated cases"),
    "regime_maps": ("regime_maps", "regime maps"),
    "chute_theory": ("chute_theory", "theory-only chute settings"),
}

#: The inputs of the figures of the simulated cases: their profiles and theory tables.
PROFILES_AND_THEORY = ("{case}/profiles.csv", "{case}/theory.csv")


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
    inputs : tuple of (str or None, str or None)
        The two lists of files the plotting function gets as ``profiles`` and ``theory``: a path
        below the results folder with ``{case}`` standing for each name of the figure's
        ``cases`` (for ``source="regime_maps"``: each point of the named maps), or None for an
        empty list (:func:`input_files`). ``profiles`` holds what was measured, ``theory`` what
        it is compared with or the record beside it.
    single_case : bool
        The figure draws exactly one case.
    engine_kinds : tuple of str or None
        Kinds of engine (:data:`granseg.engine.ENGINE_KINDS`) whose cases the figure can draw
        (None: any).
    min_cases : int
        Fewest cases the figure needs.
    source : str
        Which configuration block the figure's ``cases`` names (:data:`SOURCES`): ``"cases"``
        (simulated cases; the plotting function gets their summaries), ``"regime_maps"`` (regime
        maps; their settings, with ``map``) or ``"chute_theory"`` (theory-only chute settings,
        with ``name``).
    settings : str or None
        A configuration block whose settings (without its ``cases``) the figure gets under
        ``comparison[settings]`` (e.g. the insertion settings of ``widom:``).
    category, subcategory : str or None
        Where the report files the figure and its table (``{figure}``: the figure's name).
    """

    function: str
    caption: str
    inputs: tuple[str | None, str | None] = PROFILES_AND_THEORY
    single_case: bool = False
    engine_kinds: tuple[str, ...] | None = None
    min_cases: int = 1
    source: str = "cases"
    settings: str | None = None
    category: str = "Figures"
    subcategory: str | None = "{figure}"


#: kind -> :class:`FigureKind`: the one list of kinds (the schema lists none).
FIGURE_KINDS: dict[str, FigureKind] = {
    "number_density": FigureKind(
        "analysis.report.figures:figure_number_density",
        "number densities n1(z), n2(z) of one case with the theory",
        single_case=True,
    ),
    "number_ratio": FigureKind(
        "analysis.report.figures:figure_number_ratio",
        "ln(n1/n2) against height of several cases with the theory and the slope table",
    ),
    "volume_fraction": FigureKind(
        "analysis.report.figures:figure_volume_fraction",
        "volume fraction against height of several cases with the theory's smeared nu",
    ),
    "temperature": FigureKind(
        "analysis.report.figures:figure_temperature",
        "granular temperature of one chute case with the quadratic fit the theory uses",
        single_case=True,
        engine_kinds=("chute",),
    ),
    "segregation_map": FigureKind(
        "analysis.report.figures:figure_segregation_map",
        "steady ln(n1/n2) slope against the swept parameter: simulation and three theories",
        min_cases=2,
    ),
    "regime_map": FigureKind(
        "analysis.report.figures_beyond:figure_regime_map",
        "regime map of the frictionless chute: rest / steady / runaway against angle, base and lid",
        inputs=("regime/{case}/regime.json", None),
        source="regime_maps",
    ),
    "inelastic_theory": FigureKind(
        "analysis.report.inelastic:figure_inelastic_theory",
        "chute slopes against the paper's elastic theory and the inelastic GHD theory; T1/T2",
        engine_kinds=("chute",),
    ),
    "chute_theory": FigureKind(
        "analysis.report.figures:figure_chute_theory",
        "theory-only chute profiles: full, no temperature diffusion, no pressure diffusion",
        inputs=(None, "chute_theory/{case}.csv"),
        single_case=True,
        source="chute_theory",
        subcategory="Chute theory (no simulation)",
    ),
    "widom": FigureKind(
        "analysis.report.figures_beyond:figure_widom",
        "Widom insertion: measured mu_i^E(z) against BMCSL and the Eq. 61 flux-reversal test",
        inputs=("{case}/widom.csv", "{case}/widom.json"),
        engine_kinds=("box",),
        settings="widom",
        category="Beyond the paper",
        subcategory=None,
    ),
    "dynamics": FigureKind(
        "analysis.report.figures_beyond:figure_dynamics",
        "segregation dynamics: measured and predicted gap z1 - z2 from the mixed start, tau_seg",
        inputs=("{case}/dynamics.json", None),
        engine_kinds=("chute",),
        settings="dynamics",
        category="Beyond the paper",
    ),
    "convergence": FigureKind(
        "analysis.report.figures:figure_convergence",
        "convergence panel of one chute case: gap(t), ln(n1/n2) slope(t), block-SE plateau",
        inputs=("{case}/convergence.csv", "{case}/profiles.json"),
        single_case=True,
        engine_kinds=("chute",),
        category="0 Claims and convergence",
        subcategory="Convergence panels",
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


def input_files(kind: str, names: Iterable[str], results_dir: str) -> dict[str, list[str]]:
    """The files the rule ``figure`` gives the plotting function of ``kind``.

    Parameters
    ----------
    kind : str
        The figure's kind.
    names : iterable of str
        What ``{case}`` of :attr:`FigureKind.inputs` stands for: the figure's ``cases`` (for a
        regime map: the points of its maps).
    results_dir : str
        The results folder the paths are below.

    Returns
    -------
    dict
        ``{"profiles": [...], "theory": [...]}``, one path per name each (empty for None).
    """
    names = list(names)
    return {
        key: []
        if template is None
        else [f"{results_dir}/" + template.format(case=n) for n in names]
        for key, template in zip(("profiles", "theory"), figure_kind(kind).inputs, strict=True)
    }


def plotting_function(kind: str) -> Callable:
    """Import and return the plotting function of ``kind``."""
    module, _, attr = figure_kind(kind).function.partition(":")
    return getattr(importlib.import_module(module), attr)
