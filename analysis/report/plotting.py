r"""Plots of height profiles with the paper's axes and symbols (freud style: ``plot_x(data, ax)``).

Simulation data are points with error bars (block standard errors), theory is lines; height
:math:`\bar z = z/R_1` is the abscissa. Each function draws on the given ``ax`` or, when it is
None, on a new :class:`matplotlib.figure.Figure` (no pyplot, so no global figure state leaks), and
returns the Axes. Theory may be one DataFrame or a dict ``label -> DataFrame`` of variants (e.g.
full / no T-diffusion / no p-diffusion, docs/theory.md §3.6), drawn with different line styles.

Artists carry a ``gid``: ``"simulation"`` for the error-bar data lines and ``"theory"`` or
``"fit"`` for lines, so callers and tests can find them. A theory table with a standard-error
column beside a drawn one (``n1_se``, ``n2_se``, ``ln_ratio_se``: the input errors propagated by
:func:`analysis.comparison.predict.theory_errors`) also gets a ±1 SE band in the line's colour
(``fill_between``, alpha 0.25, gid ``"theory_band"``, no legend entry); tables without them are
drawn as lines alone.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = [
    "plot_theory_profiles",
    "plot_number_density",
    "plot_number_ratio",
    "plot_temperature",
    "plot_volume_fraction",
]

Theory = pd.DataFrame | Mapping[str, pd.DataFrame] | None

_LINESTYLES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 3)))
_MARKERS = ("o", "s", "^", "v", "D", "<", ">", "p")
Z_LABEL = r"$\bar z$"


def _axes(ax: Axes | None) -> Axes:
    if ax is None:
        ax = Figure(figsize=(5.5, 4.2), layout="constrained").add_subplot()
    return ax


def _variants(theory: Theory) -> list[tuple[str | None, pd.DataFrame]]:
    if theory is None:
        return []
    if isinstance(theory, pd.DataFrame):
        return [(None, theory)]
    return list(theory.items())


def _points(ax: Axes, z, y, yerr, *, label, color, marker, filled=True, **kw):
    z, y = np.asarray(z, dtype=float), np.asarray(y, dtype=float)
    yerr = None if yerr is None else np.asarray(yerr, dtype=float)
    ok = np.isfinite(y) & np.isfinite(z)
    if yerr is not None:
        yerr = np.where(np.isfinite(yerr), yerr, 0.0)[ok]
    style = dict(
        fmt=marker,
        ms=3.5,
        capsize=1.5,
        elinewidth=0.7,
        lw=0,
        color=color,
        mfc=color if filled else "white",
        label=label,
    )
    style.update(kw)
    cont = ax.errorbar(z[ok], y[ok], yerr=yerr, **style)
    cont.lines[0].set_gid("simulation")
    return cont


#: Opacity of the ±1 SE band of a theory line.
BAND_ALPHA = 0.25


def _theory_line(ax: Axes, z, y, *, color, linestyle, label, lw=1.4, se=None):
    """A theory line and, when ``se`` is given, its ±1 SE band (where the SE is finite)."""
    z, y = np.asarray(z, dtype=float), np.asarray(y, dtype=float)
    ok = np.isfinite(z) & np.isfinite(y)
    (line,) = ax.plot(z[ok], y[ok], color=color, ls=linestyle, lw=lw, label=label)
    line.set_gid("theory")
    if se is not None:
        se = np.asarray(se, dtype=float)[ok]
        band = np.isfinite(se)
        if band.any():
            yy = y[ok]
            poly = ax.fill_between(
                z[ok], yy - se, yy + se, where=band, color=color, alpha=BAND_ALPHA, lw=0
            )
            poly.set_gid("theory_band")
    return line


def _ln_ratio(df: pd.DataFrame) -> np.ndarray:
    if "ln_ratio" in df:
        return df["ln_ratio"].to_numpy(dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(df["n1"].to_numpy(dtype=float) / df["n2"].to_numpy(dtype=float))


def plot_number_density(
    profiles: pd.DataFrame,
    theory: Theory = None,
    ax: Axes | None = None,
    labels: Sequence[str] = (r"$\bar n_1$", r"$\bar n_2$"),
    species: Sequence[int] = (1, 2),
    **kw,
) -> Axes:
    r"""Dimensionless number densities :math:`\bar n_i(\bar z)` (paper Figs. 3, 5, 9, 12, 15, 19).

    Parameters
    ----------
    profiles : pandas.DataFrame
        Profile table (``z``, ``n1``, ``n1_se``, ``n2``, ``n2_se``).
    theory : DataFrame or dict label -> DataFrame, optional
        Theory profiles with columns ``z``, ``n1``, ``n2`` (and optionally ``n1_se``, ``n2_se``,
        drawn as ±1 SE bands); several variants are drawn with different line styles and
        labelled ``"<species label>, <variant>"``.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (a new Figure's when None).
    labels : sequence of str
        Legend labels of the species.
    species : sequence of int
        Species plotted (column suffixes).
    **kw
        Passed to :meth:`~matplotlib.axes.Axes.errorbar` of the simulation points.

    Returns
    -------
    matplotlib.axes.Axes
        One error-bar container per species and one line per species and theory variant.
    """
    ax = _axes(ax)
    for i, (s, lab) in enumerate(zip(species, labels, strict=True)):
        _points(
            ax,
            profiles["z"],
            profiles[f"n{s}"],
            profiles.get(f"n{s}_se"),
            label=lab,
            color=f"C{i}",
            marker=_MARKERS[i],
            filled=(i == 0),
            **kw,
        )
    for j, (name, th) in enumerate(_variants(theory)):
        for i, (s, lab) in enumerate(zip(species, labels, strict=True)):
            _theory_line(
                ax,
                th["z"],
                th[f"n{s}"],
                color=f"C{i}",
                linestyle=_LINESTYLES[j % len(_LINESTYLES)],
                label=f"{lab}, {name}" if name else f"{lab}, theory",
                se=th.get(f"n{s}_se"),
            )
    ax.set_xlabel(Z_LABEL)
    ax.set_ylabel(r"$\bar n_i$")
    ax.set_ylim(bottom=0)
    _legend(ax)
    return ax


def _series_plot(ax, series, column, se_column, theory_values, **kw) -> Axes:
    for i, item in enumerate(series):
        label, prof, theory = item
        color = f"C{i % 10}"
        se = prof[se_column] if se_column in prof else None
        y = _ln_ratio(prof) if column == "ln_ratio" else prof[column]
        _points(
            ax, prof["z"], y, se, label=label, color=color, marker=_MARKERS[i % len(_MARKERS)], **kw
        )
        for j, (name, th) in enumerate(_variants(theory)):
            vals = theory_values(th)
            if vals is None:
                continue
            _theory_line(
                ax,
                th["z"],
                vals,
                color=color,
                linestyle=_LINESTYLES[j % len(_LINESTYLES)],
                label=f"{label}, {name}" if name else None,
                # a band only for a column the table holds with its SE (not for ln(n1/n2)
                # computed here from n1 and n2)
                se=th.get(f"{column}_se") if column in th else None,
            )
    ax.set_xlabel(Z_LABEL)
    _legend(ax)
    return ax


def _legend(ax) -> None:
    """A legend inside the axes, or beside them when it has too many entries to fit."""
    if len(ax.get_legend_handles_labels()[0]) > 4:
        ax.legend(fontsize=6, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    else:
        ax.legend(fontsize=7, frameon=False)


def plot_number_ratio(
    series: Sequence[tuple[str, pd.DataFrame, Theory]],
    ax: Axes | None = None,
    **kw,
) -> Axes:
    r"""Number ratio :math:`\ln(\bar n_1/\bar n_2)` vs :math:`\bar z` (Figs. 4, 7, 10, 13, 16, 20).

    Parameters
    ----------
    series : sequence of (label, profiles, theory)
        One entry per case: its legend label, its profile table (``z``, ``ln_ratio``,
        ``ln_ratio_se``) and its theory (None, a DataFrame with ``z`` and ``ln_ratio`` or
        ``n1``, ``n2``, or a dict label -> DataFrame of variants; a theory ``ln_ratio_se`` is
        drawn as a ±1 SE band); a case's points and lines share a colour.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.
    **kw
        Passed to :meth:`~matplotlib.axes.Axes.errorbar`.

    Returns
    -------
    matplotlib.axes.Axes
        One error-bar container per case, one line per case and theory variant.
    """
    ax = _axes(ax)
    _series_plot(ax, series, "ln_ratio", "ln_ratio_se", _ln_ratio, **kw)
    ax.set_ylabel(r"$\ln(\bar n_1/\bar n_2)$")
    return ax


def plot_volume_fraction(
    series: Sequence[tuple[str, pd.DataFrame, Theory]],
    ax: Axes | None = None,
    **kw,
) -> Axes:
    r"""Solids volume fraction :math:`\nu(\bar z)` (paper Figs. 14, 21).

    Parameters
    ----------
    series : sequence of (label, profiles, theory)
        As in :func:`plot_number_ratio`; theory lines are drawn from a ``nu`` column (variants
        without one are skipped).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.
    **kw
        Passed to :meth:`~matplotlib.axes.Axes.errorbar`.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    _series_plot(
        ax,
        series,
        "nu",
        "nu_se",
        lambda th: th["nu"].to_numpy(dtype=float) if "nu" in th else None,
        **kw,
    )
    ax.set_ylabel(r"$\nu$")
    ax.set_ylim(bottom=0)
    return ax


def plot_temperature(
    profiles: pd.DataFrame,
    fit: Callable[[np.ndarray], np.ndarray] | np.ndarray | pd.DataFrame | None = None,
    ax: Axes | None = None,
    per_species: bool = False,
    **kw,
) -> Axes:
    r"""Granular temperature :math:`\bar T(\bar z)` with an optional fit (Figs. 6, 11, 17).

    Parameters
    ----------
    profiles : pandas.DataFrame
        Profile table with ``z``, ``T``, ``T_se`` (and ``T1``, ``T2`` for ``per_species``).
    fit : callable, polynomial coefficients, or DataFrame, optional
        The fitted T̄(z̄) drawn as a line over the data's height range: a callable of z̄, an
        array of polynomial coefficients (highest power first, as from :func:`numpy.polyfit`),
        or a DataFrame with columns ``z`` and ``T``.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.
    per_species : bool
        Also draw T̄_1 and T̄_2 (open symbols).
    **kw
        Passed to :meth:`~matplotlib.axes.Axes.errorbar`.

    Returns
    -------
    matplotlib.axes.Axes
        One error-bar container for T (three with ``per_species``), one line for the fit.
    """
    ax = _axes(ax)
    _points(
        ax,
        profiles["z"],
        profiles["T"],
        profiles.get("T_se"),
        label=r"$\bar T$",
        color="k",
        marker="o",
        **kw,
    )
    if per_species:
        for i, s in enumerate((1, 2)):
            _points(
                ax,
                profiles["z"],
                profiles[f"T{s}"],
                profiles.get(f"T{s}_se"),
                label=rf"$\bar T_{s}$",
                color=f"C{i}",
                marker=_MARKERS[i + 1],
                filled=False,
                **kw,
            )
    if fit is not None:
        if isinstance(fit, pd.DataFrame):
            zf, tf = fit["z"].to_numpy(dtype=float), fit["T"].to_numpy(dtype=float)
        else:
            z = profiles["z"].to_numpy(dtype=float)[np.isfinite(profiles["T"].to_numpy(float))]
            zf = np.linspace(z.min(), z.max(), 200)
            tf = np.polyval(np.asarray(fit, dtype=float), zf) if not callable(fit) else fit(zf)
        (line,) = ax.plot(zf, tf, color="k", lw=1.4, label="fit")
        line.set_gid("fit")
    ax.set_xlabel(Z_LABEL)
    ax.set_ylabel(r"$\bar T$")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7, frameon=False)
    return ax


def plot_theory_profiles(
    variants: Mapping[str, pd.DataFrame],
    columns: Sequence[str],
    labels: Sequence[str],
    ax: Axes | None = None,
    ylabel: str | None = None,
) -> Axes:
    r"""Theory-only profiles of several variants (paper Figs. 8, 18): lines, no points.

    Parameters
    ----------
    variants : mapping label -> DataFrame
        One profile table (``z`` and the ``columns``, each optionally with its ``<column>_se``,
        drawn as a ±1 SE band) per variant, e.g. full / no temperature diffusion / no pressure
        diffusion; each variant gets its own line style.
    columns : sequence of str
        Columns drawn, each in its own colour (e.g. ``("n1", "n2")`` or ``("ln_ratio",)``).
    labels : sequence of str
        Legend label of each column.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.
    ylabel : str, optional
        Ordinate label.

    Returns
    -------
    matplotlib.axes.Axes
        One line per column and variant.
    """
    ax = _axes(ax)
    for j, (name, th) in enumerate(variants.items()):
        for i, (col, lab) in enumerate(zip(columns, labels, strict=True)):
            _theory_line(
                ax,
                th["z"],
                th[col],
                color=f"C{i}",
                linestyle=_LINESTYLES[j % len(_LINESTYLES)],
                label=f"{lab}, {name}",
                se=th.get(f"{col}_se"),
            )
    ax.set_xlabel(Z_LABEL)
    if ylabel:
        ax.set_ylabel(ylabel)
    ax.legend(fontsize=7, frameon=False)
    return ax
