r"""Chute-flow theory with pressure and temperature diffusion switched on and off (Figs. 8, 18).

The chute equilibrium of Eq. 27 (docs/theory.md §3.6),

.. math:: 0 = m_i g\cos\beta + B_i\,\frac{dT}{dz} + \sum_k \mu_{ik}\,\frac{dn_k}{dz},

is solved for a given temperature profile in three variants: the full theory, *no temperature
diffusion* (B_i = 0) and *no pressure diffusion* (the m_i g cos β term dropped). The paper's
Figs. 8 and 18 compare them to show which mechanism drives the segregation. For equal sizes the
paper states that temperature diffusion "has no effect"; this module also tabulates the quantity
that decides it, B_1 − B_2 (docs/theory.md §10 item 1).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from granseg.io import atomic_write_json, atomic_write_text
from theory._inputs import NU_EOS_MAX, require_finite, require_inclination
from theory.equilibrium import chute_profile, slab_volume_fraction, solve_with_truncation
from theory.fits import PolynomialTemperature
from theory.thermo import volume_fraction
from theory.transport import transport_coefficients, zero_gravity_alpha12

__all__ = [
    "VARIANTS",
    "densities_from_volume_fraction",
    "chute_variants",
    "chute_ablations",
    "equal_size_temperature_diffusion",
    "solve_chute_theory",
]

#: variant name -> (temperature_diffusion, pressure_diffusion)
VARIANTS: dict[str, tuple[bool, bool]] = {
    "full": (True, True),
    "no temperature diffusion": (False, True),
    "no pressure diffusion": (True, False),
}


def densities_from_volume_fraction(nu: float, x1: float, radii: Sequence[float]) -> np.ndarray:
    r"""Number densities of a mixture with volume fraction ν and number fraction x_1.

    .. math::
        n = \frac{\nu}{\tfrac{4\pi}{3}(x_1R_1^3 + (1-x_1)R_2^3)},\quad
        n_1 = x_1 n,\ n_2 = (1-x_1) n

    Parameters
    ----------
    nu : float
        Volume fraction, in (0, 0.64) [-].
    x1 : float
        Number fraction of species 1, in (0, 1) [-].
    radii : sequence of float
        (1, R̄) [R1].

    Returns
    -------
    numpy.ndarray
        (n_1, n_2) [R1^-3].

    Examples
    --------
    >>> n = densities_from_volume_fraction(0.3, 0.5, [1.0, 1.0])
    >>> round(float(n.sum() * 4 * math.pi / 3), 12)
    0.3
    """
    if not 0.0 < nu < NU_EOS_MAX:
        raise ValueError(f"volume fraction nu0 = {nu} must lie in (0, {NU_EOS_MAX})")
    if not 0.0 < x1 < 1.0:
        raise ValueError(f"number fraction x0 = {x1} must lie in (0, 1)")
    r1, r2 = radii
    n = nu / (4.0 * math.pi / 3.0 * (x1 * r1**3 + (1.0 - x1) * r2**3))
    return np.array([x1 * n, (1.0 - x1) * n])


def chute_variants(
    z: np.ndarray,
    z0: float,
    n0: np.ndarray,
    radii,
    masses,
    beta_deg: float,
    temperatures: dict[str, tuple],
    closure: str,
) -> pd.DataFrame:
    """Long table of chute profiles (Eq. 27), one block per variant.

    Parameters
    ----------
    z : numpy.ndarray
        Heights [R1].
    z0, n0 : float, sequence of float
        Boundary height [R1] and n_i(z0) [R1^-3] (Eq. 12).
    radii, masses : sequence of float
        (1, R̄) [R1] and (1, m̄) [m1].
    beta_deg : float
        Chute inclination β [deg].
    temperatures : dict
        label -> (temperature profile ``z -> (T, dT/dz)``, temperature_diffusion,
        pressure_diffusion) or (..., options): ``options`` a dict of further keyword
        arguments of :func:`theory.equilibrium.chute_profile` for that variant (e.g.
        ``closure="ghd"``, ``restitution``, ``temperature_ratio``).
    closure : str
        Thermal-diffusion closure of :func:`theory.transport.transport_coefficients` (for the
        variants whose options do not name another).

    Returns
    -------
    pandas.DataFrame
        ``variant``, ``z``, ``n1``, ``n2``, ``nu``, ``nu_slab`` (sphere-smeared, as a
        simulation measures it), ``ln_ratio``, ``T``; NaN where a variant has no fluid solution.
    """
    frames = []
    for label, (temperature, tdiff, pdiff, *rest) in temperatures.items():
        options = {"closure": closure, **(rest[0] if rest else {})}

        def solve(zz, temperature=temperature, tdiff=tdiff, pdiff=pdiff, options=options):
            return chute_profile(
                zz,
                z0,
                n0,
                radii,
                masses,
                temperature,
                beta_deg=beta_deg,
                temperature_diffusion=tdiff,
                pressure_diffusion=pdiff,
                **options,
            )

        n, _ = solve_with_truncation(solve, z, z0)
        finite = np.isfinite(n[0])
        nu = np.full(len(z), np.nan)
        nu[finite] = volume_fraction(n[:, finite].T, np.asarray(radii, dtype=float))
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.log(n[0] / n[1])
        frames.append(
            pd.DataFrame(
                {
                    "variant": label,
                    "z": z,
                    "n1": n[0],
                    "n2": n[1],
                    "nu": nu,
                    "nu_slab": slab_volume_fraction(z, n, radii),
                    "ln_ratio": ratio,
                    "T": temperature(z)[0],
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def chute_ablations(
    z: np.ndarray,
    z0: float,
    n0: Sequence[float],
    radii: Sequence[float],
    masses: Sequence[float],
    temperature: Callable,
    beta_deg: float,
    closure: str = "enskog",
) -> pd.DataFrame:
    """Chute equilibrium profiles (Eq. 27) for the full theory and its two ablations.

    :func:`chute_variants` with one temperature profile and the switches of :data:`VARIANTS`.

    Parameters
    ----------
    z, z0, n0, radii, masses, beta_deg, closure
        As in :func:`chute_variants`.
    temperature : callable
        ``z -> (T, dT/dz)`` (e.g. :class:`theory.fits.PolynomialTemperature`).

    Returns
    -------
    pandas.DataFrame
        The long table of :func:`chute_variants`, variants "full", "no temperature diffusion",
        "no pressure diffusion".
    """
    variants = {name: (temperature, t, p) for name, (t, p) in VARIANTS.items()}
    return chute_variants(z, z0, n0, radii, masses, beta_deg, variants, closure)


def equal_size_temperature_diffusion(
    density_ratio: float,
    volume_fractions: Sequence[float] = (1e-6, 0.1, 0.2, 0.3, 0.4, 0.5),
    x1: float = 0.5,
) -> pd.DataFrame:
    r"""The coefficient that decides whether T-diffusion acts on equal-size mixtures.

    For equal sizes Eq. 27 gives (docs/theory.md §3.6)

    .. math::
        \frac{d\ln(n_1/n_2)}{d\bar z}
        = -\frac{(1-\bar m)\cos\beta + (B_1 - B_2)\,d\bar T/d\bar z}{\bar T},

    so temperature diffusion leaves the number ratio alone only if :math:`B_1 = B_2`. With
    :math:`B_i = (n/n_i)(A_i + s_i k_T)` the difference splits into the part from the
    temperature-force coefficients A_i (zero as ν → 0) and the thermal-diffusion part
    :math:`n k_T (1/n_1 + 1/n_2)`, which at ν → 0 is the Chapman–Cowling
    :math:`k_T/(x_1x_2)` and cannot vanish for unequal masses.

    Parameters
    ----------
    density_ratio : float
        ρ̄ = m̄ (equal sizes) [-].
    volume_fractions : sequence of float
        States to tabulate [-].
    x1 : float
        Number fraction of species 1 [-].

    Returns
    -------
    pandas.DataFrame
        Columns ``nu``, ``B1``, ``B2``, ``B1_minus_B2``, ``A_part``, ``kT_part``, ``kT``,
        ``alpha12`` (zero-gravity α_12, which equals B_1 − B_2 for equal sizes).
    """
    radii = np.array([1.0, 1.0])
    masses = np.array([1.0, density_ratio])
    n = np.array([densities_from_volume_fraction(nu, x1, radii) for nu in volume_fractions])
    tc = transport_coefficients(n, radii, masses, 1.0)
    ntot = n.sum(axis=1)
    a_part = ntot * (tc.A[:, 0] / n[:, 0] - tc.A[:, 1] / n[:, 1])
    kt_part = ntot * tc.kT * (1.0 / n[:, 0] + 1.0 / n[:, 1])
    return pd.DataFrame(
        {
            "nu": np.asarray(volume_fractions, dtype=float),
            "B1": tc.B[:, 0],
            "B2": tc.B[:, 1],
            "B1_minus_B2": tc.B[:, 0] - tc.B[:, 1],
            "A_part": a_part,
            "kT_part": kt_part,
            "kT": tc.kT,
            "alpha12": zero_gravity_alpha12(n, radii, masses, 1.0),
        }
    )


def solve_chute_theory(
    out_csv: str | Path,
    out_meta: str | Path,
    *,
    radius_ratio: float,
    density_ratio: float,
    beta_deg: float,
    z0: float,
    nu0: float,
    x0: float,
    temperature_coefficients: Sequence[float],
    z_min: float,
    z_max: float,
    closure: str = "enskog",
    dz: float = 0.05,
) -> pd.DataFrame:
    """Theory-only chute profiles of one figure (full / no T-diffusion / no p-diffusion).

    Parameters
    ----------
    out_csv, out_meta : path
        Long profile table (see :func:`chute_ablations`) and JSON sidecar.
    radius_ratio, density_ratio : float
        R̄ and ρ̄ [-]; m̄ = ρ̄R̄³.
    beta_deg : float
        Chute inclination [deg].
    z0, nu0, x0 : float
        Boundary height [R1], volume fraction and number fraction of species 1 there [-].
    temperature_coefficients : sequence of float
        T̄(z̄) = c_0 + c_1 z̄ + c_2 z̄² + … (increasing powers).
    z_min, z_max : float
        Height range [R1].
    closure : str
        Thermal-diffusion closure.
    dz : float
        Grid spacing [R1].

    Returns
    -------
    pandas.DataFrame
        The profile table.
    """
    where = "solve_chute_theory"
    require_finite(
        where,
        radius_ratio=radius_ratio,
        density_ratio=density_ratio,
        z0=z0,
        nu0=nu0,
        x0=x0,
        temperature_coefficients=temperature_coefficients,
        z_min=z_min,
        z_max=z_max,
        dz=dz,
    )
    beta_deg = require_inclination(where, beta_deg)
    if not z_min < z_max:
        raise ValueError(f"{where}: z_min = {z_min} must be below z_max = {z_max}")
    if not 0.0 < dz < z_max - z_min:
        raise ValueError(f"{where}: dz = {dz} must lie in (0, z_max - z_min)")
    radii = [1.0, radius_ratio]
    masses = [1.0, density_ratio * radius_ratio**3]
    n0 = densities_from_volume_fraction(nu0, x0, radii)
    temperature = PolynomialTemperature(tuple(temperature_coefficients))
    z = np.arange(z_min, z_max + 0.5 * dz, dz)
    t_min = float(temperature.value(z).min())
    if t_min <= 0.0:
        raise ValueError(
            f"chute theory: T(z) = {list(temperature_coefficients)} reaches {t_min:.3g} <= 0 on "
            f"[{z_min}, {z_max}] R1; choose coefficients with T > 0 on the whole range"
        )
    table = chute_ablations(z, z0, n0, radii, masses, temperature, beta_deg, closure)
    atomic_write_text(out_csv, table.to_csv(index=False))
    meta = {
        "model": "chute equilibrium, Eq. 27 (docs/theory.md §3.6), revised-Enskog first Sonine",
        "radii": radii,
        "masses": masses,
        "beta_deg": beta_deg,
        "z0": z0,
        "n0": n0.tolist(),
        "nu0": nu0,
        "x0": x0,
        "temperature_coefficients": list(temperature_coefficients),
        "closure": closure,
        "variants": {
            k: {"temperature_diffusion": v[0], "pressure_diffusion": v[1]}
            for k, v in VARIANTS.items()
        },
    }
    atomic_write_json(out_meta, meta)
    return table
