"""Plot functions: return Axes with the expected points and lines, and leave pyplot alone."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.container import ErrorbarContainer  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from analysis.report.plotting import (  # noqa: E402
    plot_number_density,
    plot_number_ratio,
    plot_temperature,
    plot_volume_fraction,
)


def _profiles(slope=-0.5, n=20):
    z = np.arange(n) * 0.5 + 1.25
    n1, n2 = 0.05 * np.exp(-z), 0.05 * np.exp(-0.5 * z)
    df = pd.DataFrame(
        {
            "z": z,
            "n1": n1,
            "n2": n2,
            "n1_se": 0.05 * n1,
            "n2_se": 0.05 * n2,
            "nu": (n1 + n2) * 4 * np.pi / 3,
            "nu_se": 0.01 + 0 * z,
            "ln_ratio": np.log(n1 / n2),
            "ln_ratio_se": 0.07 + 0 * z,
            "T": 1 + 0.1 * z,
            "T_se": 0.02 + 0 * z,
            "T1": 1 + 0.1 * z,
            "T1_se": 0.02 + 0 * z,
            "T2": 0.9 + 0.1 * z,
            "T2_se": 0.02 + 0 * z,
        }
    )
    df.loc[n - 1, ["n1", "ln_ratio"]] = np.nan  # an empty bin is skipped, not plotted
    return df


def _theory(z):
    return pd.DataFrame(
        {
            "z": z,
            "n1": 0.05 * np.exp(-z),
            "n2": 0.05 * np.exp(-0.5 * z),
            "nu": 0.2 * np.exp(-0.5 * z),
            "ln_ratio": -0.5 * z,
        }
    )


def _gid(ax, gid):
    return [ln for ln in ax.get_lines() if ln.get_gid() == gid]


def _errorbars(ax):
    return [c for c in ax.containers if isinstance(c, ErrorbarContainer)]


@pytest.fixture(autouse=True)
def no_pyplot_figures():
    before = plt.get_fignums()
    yield
    assert plt.get_fignums() == before  # no pyplot state leaks


def test_number_density_points_and_theory_variants():
    prof, th = _profiles(), _theory(np.linspace(1, 11, 50))
    ax = plot_number_density(prof, theory={"full": th, "no T-diffusion": th, "no p": th})
    assert isinstance(ax, Axes)
    assert len(_errorbars(ax)) == 2  # one per species
    assert len(_gid(ax, "theory")) == 3 * 2  # variants x species
    assert len({ln.get_linestyle() for ln in _gid(ax, "theory")}) == 3
    sim = _gid(ax, "simulation")
    assert len(sim[0].get_xdata()) == len(prof) - 1  # the NaN bin of n1 is dropped
    assert len(sim[1].get_xdata()) == len(prof)
    assert ax.get_xlabel() == r"$\bar z$" and ax.get_ylabel() == r"$\bar n_i$"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert r"$\bar n_1$, no T-diffusion" in labels


def test_number_density_on_a_given_axes_without_theory():
    fig = Figure()
    ax = fig.add_subplot()
    out = plot_number_density(_profiles(), ax=ax, labels=("heavy", "light"))
    assert out is ax and len(_errorbars(ax)) == 2 and not _gid(ax, "theory")


def test_number_ratio_series():
    prof = _profiles()
    th = _theory(np.linspace(1, 11, 50))
    series = [("a", prof, th), ("b", prof, None), ("c", prof, {"full": th, "no T": th})]
    ax = plot_number_ratio(series)
    assert len(_errorbars(ax)) == 3
    assert len(_gid(ax, "theory")) == 1 + 0 + 2
    # each case's theory line has its points' colour
    sim = _gid(ax, "simulation")
    theory = _gid(ax, "theory")
    assert theory[0].get_color() == sim[0].get_color()
    np.testing.assert_allclose(theory[0].get_ydata(), -0.5 * theory[0].get_xdata())
    # theory without an ln_ratio column falls back to ln(n1/n2)
    ax2 = plot_number_ratio([("d", prof, th.drop(columns="ln_ratio"))])
    np.testing.assert_allclose(
        _gid(ax2, "theory")[0].get_ydata(), -0.5 * _gid(ax2, "theory")[0].get_xdata(), atol=1e-12
    )


def test_volume_fraction_skips_theory_without_nu():
    prof, th = _profiles(), _theory(np.linspace(1, 11, 50))
    ax = plot_volume_fraction([("a", prof, th), ("b", prof, th.drop(columns="nu"))])
    assert len(_errorbars(ax)) == 2 and len(_gid(ax, "theory")) == 1
    assert ax.get_ylabel() == r"$\nu$" and ax.get_ylim()[0] == 0


@pytest.mark.parametrize(
    "fit",
    [
        np.array([0.1, 1.0]),
        lambda z: 1 + 0.1 * z,
        pd.DataFrame({"z": [1.0, 11.0], "T": [1.1, 2.1]}),
    ],
)
def test_temperature_with_fit(fit):
    prof = _profiles()
    ax = plot_temperature(prof, fit=fit, per_species=True)
    assert len(_errorbars(ax)) == 3
    (line,) = _gid(ax, "fit")
    np.testing.assert_allclose(line.get_ydata(), 1 + 0.1 * line.get_xdata(), rtol=1e-12)
    assert len(_errorbars(plot_temperature(prof))) == 1
