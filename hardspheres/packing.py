"""Packing checks for configurations before any simulation starts."""

from __future__ import annotations

import math

__all__ = ["RANDOM_CLOSE_PACKING", "mean_volume_fraction", "check_mc_packing"]

#: Random close packing of monodisperse hard spheres [-] (Scott & Kilgour 1969; ~0.64).
RANDOM_CLOSE_PACKING = 0.64


def mean_volume_fraction(
    n1: int, n2: int, radius_ratio: float, box_width: float, height: float
) -> float:
    r"""Volume fraction of the particles if spread uniformly over the box.

    .. math:: \bar\nu = \frac{4\pi}{3}\,\frac{n_1 R_1^3 + n_2 R_2^3}{L^2 H}, \qquad R_1 = 1

    Parameters
    ----------
    n1, n2 : int
        Particle numbers of the two species [-].
    radius_ratio : float
        R2/R1 [-].
    box_width : float
        Side L of the square cross-section [R1].
    height : float
        Height H of the box (floor to lid) [R1].

    Returns
    -------
    float
        Mean volume fraction [-].

    Examples
    --------
    >>> round(mean_volume_fraction(300, 300, 1.0, 50.0, 150.0), 5)
    0.0067
    """
    volume = 4.0 * math.pi / 3.0 * (n1 + n2 * radius_ratio**3)
    return volume / (box_width**2 * height)


def check_mc_packing(
    n1: int,
    n2: int,
    radius_ratio: float,
    box_width: float,
    lid_height: float,
    where: str = "mc settings",
) -> float:
    """Refuse a Monte Carlo box that cannot hold its particles.

    The spheres must fit between floor and lid below random close packing, and the cross-section
    must be wider than two large diameters so that the periodic images and cell lists are valid.

    Parameters
    ----------
    n1, n2, radius_ratio, box_width, lid_height
        As in :func:`mean_volume_fraction` [-, -, -, R1, R1].
    where : str
        Names the configuration fields in the error message.

    Returns
    -------
    float
        The mean volume fraction, when it is acceptable.

    Raises
    ------
    ValueError
        Naming ``where``, the volume fraction found and what to change.
    """
    if box_width < 4.0:
        raise ValueError(f"{where}: box_width = {box_width} R1 is below 4 R1 (two large diameters)")
    if lid_height < 2.0:
        raise ValueError(f"{where}: lid_height = {lid_height} R1 is below one large diameter")
    nu = mean_volume_fraction(n1, n2, radius_ratio, box_width, lid_height)
    if nu >= RANDOM_CLOSE_PACKING:
        raise ValueError(
            f"{where}: the particles would fill the box to a mean volume fraction {nu:.3f}, at or "
            f"above random close packing ({RANDOM_CLOSE_PACKING}); impossible packing. Lower n1/n2 "
            "or raise box_width or lid_height."
        )
    return nu
