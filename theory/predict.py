"""Theory profiles for a simulated case: boundary densities from the simulation, then Eq. 11.

This module is the bridge the workflow calls: it reads a binned profile table, estimates
n_i(z0) there (Eq. 12) and integrates the equilibrium ODE up and down from z0.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd

from hardspheres.checkpoint import atomic_write_json, atomic_write_text
from theory.equilibrium import isothermal_profile, number_ratio_line, solve_with_truncation
from theory.thermo import volume_fraction

__all__ = ["boundary_densities", "isothermal_prediction", "slab_volume_fraction"]

log = logging.getLogger(__name__)


def boundary_densities(
    profiles: pd.DataFrame, z0: float, window: float
) -> tuple[np.ndarray, np.ndarray]:
    r"""Estimate the number densities n_i(z0) of a simulation profile (the IC of Eq. 12).

    A weighted polynomial is fitted to :math:`\ln n_i` against z over the bins with
    :math:`|z - z_0| \le w` and evaluated at :math:`z_0`: a parabola when the window holds at
    least five bins, else a straight line. The weights are :math:`(n_i/\sigma_{n_i})^2`, the inverse
    variances of :math:`\ln n_i`. Fitting a window rather than reading one bin cuts the noise of the
    boundary value, which every theory point inherits; the parabola removes the bias a straight
    line has on a curved :math:`\ln n_i(z)` (for a window of ±1 R1 at T̄ = 1 the line is biased
    by about the statistical error of a 2×10⁴-sweep run).

    Parameters
    ----------
    profiles : pandas.DataFrame
        Columns ``z``, ``n1``, ``n2``, ``n1_se``, ``n2_se`` [R1, R1^-3].
    z0 : float
        Boundary height [R1].
    window : float
        Half-width w of the fitting window [R1].

    Returns
    -------
    n0, n0_se : numpy.ndarray
        Shape (2,): n_i(z0) and its standard error [R1^-3].

    Raises
    ------
    ValueError
        When fewer than two bins with particles of a species lie in the window.
    """
    sel = profiles[(profiles["z"] - z0).abs() <= window + 1e-9]
    n0, se = np.empty(2), np.empty(2)
    for i, col in enumerate(("n1", "n2")):
        s = sel[sel[col] > 0]
        if len(s) < 2:
            raise ValueError(
                f"boundary densities: fewer than two bins with species {i + 1} within {window} R1 "
                f"of z0 = {z0} R1; move theory.z0 into the bed or widen theory.z0_window"
            )
        y = np.log(s[col].to_numpy())
        rel = (s[f"{col}_se"] / s[col]).to_numpy()
        w = np.where(rel > 0, 1.0 / np.maximum(rel, 1e-12) ** 2, 1.0)
        x = s["z"].to_numpy() - z0
        degree = 2 if len(s) >= 5 else 1
        a = np.vander(x, degree + 1, increasing=True)
        cov = np.linalg.inv(a.T @ (w[:, None] * a))
        coef = cov @ (a.T @ (w * y))
        n0[i] = np.exp(coef[0])
        se[i] = n0[i] * np.sqrt(cov[0, 0])
    return n0, se


def slab_volume_fraction(z: np.ndarray, n: np.ndarray, radii) -> np.ndarray:
    r"""Volume fraction of slices at height z of spheres whose centres have densities n_i(z).

    .. math::
        \nu_{\rm slab}(z) = \sum_i \int n_i(z')\,\pi\,[R_i^2 - (z - z')^2]_+\,dz'

    This is what a simulation measures with exact sphere–slab volumes: the centre-density
    volume fraction :math:`\nu = \tfrac{4\pi}{3}\sum_i n_i R_i^3` smeared over each sphere's
    height. For :math:`n \propto e^{-kz}` the two differ by the factor
    :math:`1 + (kR)^2/10 + O(k^4R^4)` (7 % for the heavy species at T̄ = 1), so simulation
    ν must be compared with this, not with ν.

    Parameters
    ----------
    z : numpy.ndarray
        Uniform grid [R1], shape (m,).
    n : numpy.ndarray
        Number densities on the grid, shape (2, m) [R1^-3]; NaN where the theory has no
        solution (the result is NaN wherever a sphere would reach such a point).
    radii : sequence of float
        R_1, R_2 [R1].

    Returns
    -------
    numpy.ndarray
        Shape (m,).
    """
    dz = float(z[1] - z[0])
    out = np.zeros(len(z))
    for i, r in enumerate(radii):
        k = int(np.floor(r / dz))
        s = np.arange(-k, k + 1) * dz
        kernel = np.pi * np.clip(r * r - s * s, 0.0, None) * dz
        kernel *= (4.0 * np.pi * r**3 / 3.0) / kernel.sum()  # exact sphere volume on the grid
        out += np.convolve(n[i], kernel, mode="same")
    return out


def isothermal_prediction(
    profiles_csv: str | Path,
    out_csv: str | Path,
    out_meta: str | Path,
    *,
    radii: list[float],
    masses: list[float],
    temperature: float,
    z0: float,
    z0_window: float,
    z_max: float,
    dz: float = 0.05,
) -> pd.DataFrame:
    r"""Isothermal elastic theory profiles (Eq. 11) for one simulated case.

    Boundary densities come from :func:`boundary_densities`; the profile is integrated up and down
    from :math:`z_0` on a grid from the smallest particle's radius to ``z_max``. Where the downward
    branch reaches close packing the theory has no solution; the table then holds NaN below the
    lowest valid height, which the sidecar records. The analytic number ratio of Eq. 21 is added
    (exact for equal sizes, ideal-gas form otherwise).

    Parameters
    ----------
    profiles_csv : path
        Binned simulation profile (``analysis.profiles`` table).
    out_csv, out_meta : path
        Theory table (columns ``z``, ``n1``, ``n2``, ``nu``, ``nu_slab``, ``ln_ratio``,
        ``ln_ratio_eq21``)
        and JSON sidecar (z0, n0 with errors, valid range).
    radii, masses : list of float
        [1, R̄] and [1, m̄] [R1, m1].
    temperature : float
        T̄ [-].
    z0, z0_window : float
        Boundary height and the half-width of its fitting window [R1].
    z_max : float
        Top of the grid [R1].
    dz : float
        Grid spacing [R1].

    Returns
    -------
    pandas.DataFrame
        The theory table.
    """
    profiles = pd.read_csv(profiles_csv)
    n0, n0_se = boundary_densities(profiles, z0, z0_window)
    z = np.arange(min(radii), z_max + 0.5 * dz, dz)
    n, z_valid = solve_with_truncation(
        lambda zz: isothermal_profile(zz, z0, n0, radii, masses, temperature), z, z0
    )
    nu = np.where(np.isfinite(n[0]), volume_fraction(np.nan_to_num(n.T), np.asarray(radii)), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.log(n[0] / n[1])
    table = pd.DataFrame(
        {
            "z": z,
            "n1": n[0],
            "n2": n[1],
            "nu": nu,
            "nu_slab": slab_volume_fraction(z, n, radii),
            "ln_ratio": ratio,
            "ln_ratio_eq21": number_ratio_line(z, z0, n0, masses, temperature),
        }
    )
    atomic_write_text(out_csv, table.to_csv(index=False))
    meta = {
        "model": "isothermal elastic, BMCSL (Eq. 11)",
        "z0": z0,
        "z0_window": z0_window,
        "n0": n0.tolist(),
        "n0_se": n0_se.tolist(),
        "radii": list(radii),
        "masses": list(masses),
        "temperature": temperature,
        "z_lowest_valid": z_valid,
        "truncated_below": z_valid if z_valid > z.min() else None,
    }
    atomic_write_json(out_meta, meta)
    return table
