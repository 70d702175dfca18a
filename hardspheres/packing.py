"""Packing checks for configurations before any simulation starts."""

from __future__ import annotations

import math

__all__ = [
    "RANDOM_CLOSE_PACKING",
    "MC_PACKING_LIMIT",
    "mean_volume_fraction",
    "check_mc_packing",
    "mc_lattice_top",
    "chute_lattice_top",
]

#: Random close packing of monodisperse hard spheres [-] (Scott & Kilgour 1969; ~0.64).
RANDOM_CLOSE_PACKING = 0.64
#: Largest mean volume fraction of a Monte Carlo box (floor to lid) that ``hardspheres.mc``
#: starts: well below random close packing, so the lattice start and the first sweeps can move [-].
MC_PACKING_LIMIT = 0.5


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
    if nu > MC_PACKING_LIMIT:
        raise ValueError(
            f"{where}: the particles would fill the box to a mean volume fraction {nu:.3f}, above "
            f"the Monte Carlo limit {MC_PACKING_LIMIT} (random close packing is "
            f"{RANDOM_CLOSE_PACKING}); impossible packing. Lower n1/n2 or raise box_width or "
            "lid_height."
        )
    top = mc_lattice_top(n1, n2, radius_ratio, box_width)
    if top > lid_height:
        raise ValueError(
            f"{where}: the initial lattice reaches z = {top:.3f} R1, above lid_height = "
            f"{lid_height} R1; raise lid_height or box_width"
        )
    return nu


def mc_lattice_top(n1: int, n2: int, radius_ratio: float, box_width: float) -> float:
    r"""Top of the densest initial lattice of :func:`hardspheres.mc.initial_lattice` [R1].

    Square layers of spacing :math:`a = 2R_\mathrm{max}`, :math:`p = \lfloor L/a\rfloor` per
    row, :math:`\lceil N/p^2\rceil` layers; the top is :math:`2R_\mathrm{max} + (k-1)a`.
    """
    n = n1 + n2
    r_max = max(1.0 if n1 else 0.0, radius_ratio if n2 else 0.0)
    a = 2.0 * r_max * (1.0 + 1e-9)
    per_row = int(box_width // a)
    if per_row < 1 or n < 1:
        return math.inf
    layers = -(-n // (per_row * per_row))
    return r_max + (layers - 1) * a + r_max


def chute_lattice_top(
    n1: int,
    n2: int,
    radius_ratio: float,
    box_width: float,
    base_bead_radius: float,
    base_jitter: float = 0.0,
) -> float:
    r"""Highest sphere top of the initial lattice of :func:`hardspheres.edmd.chute_system` [R1].

    Layers of spacing :math:`a = 2.1R_\mathrm{max}` start :math:`1.05R_\mathrm{max}` above the
    highest bead top (bead centres at most ``base_jitter`` r_b above 0), so the bound holds for
    every seed.
    """
    n = n1 + n2
    r_max = max(1.0 if n1 else 0.0, radius_ratio if n2 else 0.0)
    a = 2.1 * r_max
    m = int(math.floor(box_width / a))
    if m < 1 or n < 1:
        return math.inf
    layers = int(math.ceil(n / (m * m)))
    z_first = base_jitter * base_bead_radius + base_bead_radius + 1.05 * r_max
    return z_first + (layers - 1) * a + r_max
