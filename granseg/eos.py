r"""Closed-form equations of state of monodisperse hard spheres.

A neutral module: the simulation engines (which check their pressure and collision rate
against these values) and the theory (whose BMCSL mixture reduces to them for equal sizes)
both import it, and it imports neither. The functions are plain arithmetic, so they accept a
float or a NumPy array; validation of the volume fraction is the caller's job.

References
----------
.. [CS] N. F. Carnahan, K. E. Starling, "Equation of state for nonattracting rigid spheres",
   J. Chem. Phys. 51, 635 (1969), doi:10.1063/1.1672048.
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np

__all__ = ["carnahan_starling_z", "carnahan_starling_contact_value"]

_F = TypeVar("_F", float, np.ndarray)


def carnahan_starling_z(nu: _F) -> _F:
    r"""Carnahan-Starling compressibility factor of monodisperse hard spheres.

    .. math::

        Z = \frac{p}{nT} = \frac{1+\nu+\nu^2-\nu^3}{(1-\nu)^3}

    It is the equal-size reduction of the BMCSL mixture pressure (KMO Eq. 18;
    docs/theory.md §1.5).

    Parameters
    ----------
    nu : float or numpy.ndarray
        Solids volume fraction [-], :math:`0 \le \nu < 1`.

    Returns
    -------
    float or numpy.ndarray
        Z [-].

    Examples
    --------
    >>> carnahan_starling_z(0.0)
    1.0
    >>> round(carnahan_starling_z(0.3), 6)  # 1.363 / 0.343
    3.973761

    References
    ----------
    Carnahan & Starling (1969), Eq. 10.
    """
    return (1.0 + nu + nu * nu - nu**3) / (1.0 - nu) ** 3


def carnahan_starling_contact_value(nu: _F) -> _F:
    r"""Contact value of the pair distribution of monodisperse hard spheres (Carnahan-Starling).

    .. math::

        g(\sigma) = \frac{1-\nu/2}{(1-\nu)^3} = \frac{2-\nu}{2(1-\nu)^3},

    so that :math:`Z = 1 + 4\nu g` reproduces :func:`carnahan_starling_z`. It is the equal-size
    limit of the BMCSL contact values (KMO Eq. 7, quoted after Eq. 18; docs/theory.md §1.5).

    Parameters
    ----------
    nu : float or numpy.ndarray
        Solids volume fraction [-], :math:`0 \le \nu < 1`.

    Returns
    -------
    float or numpy.ndarray
        :math:`g(\sigma)` [-].

    Examples
    --------
    >>> nu = 0.3
    >>> abs(1.0 + 4.0 * nu * carnahan_starling_contact_value(nu) - carnahan_starling_z(nu)) < 1e-14
    True
    """
    return (2.0 - nu) / (2.0 * (1.0 - nu) ** 3)
