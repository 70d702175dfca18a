r"""Binary hard-sphere thermodynamics: BMCSL contact values, pressure, chemical potentials.

Everything is in the dimensionless units of the project (docs/theory.md §0): lengths in the large
radius :math:`R_1`, masses in :math:`m_1`, energies (and the granular temperature) in
:math:`m_1 g R_1`, so number densities are :math:`\bar n_i = n_i R_1^3` and the pressure is
:math:`\bar p = p R_1^2/(m_1 g)`. The formulas hold in any consistent units.

Shapes: number densities ``n`` have shape ``(..., 2)`` (species on the last axis, species 1 =
large/heavy); ``radii`` has shape ``(2,)``; ``T`` is a scalar or broadcasts against the leading
axes ``...``. Every function is vectorised over the leading axes.

The free-energy route of docs/theory.md §1.4 is used for the chemical potentials and their
derivatives. With the moments :math:`\xi_p = (4\pi/3)\sum_i n_i R_i^p` and
:math:`x \equiv \xi_3 = \nu`, the BMCSL excess free-energy density is
:math:`f^{ex}/T = (3/4\pi)\,\Phi` with

.. math::

    \Phi = -\xi_0 \ln(1-x) + \frac{3\xi_1\xi_2}{1-x} + \xi_2^3\, q(x), \qquad
    q(x) = \frac{\ln(1-x)}{x^2} + \frac{1}{x(1-x)^2}
         = \sum_{k\ge 0}\Bigl(k+2-\frac{1}{k+2}\Bigr) x^k .

Written this way every derivative is exact and finite as :math:`\nu \to 0`:
:math:`\Phi_0 = -\ln(1-x)`, :math:`\Phi_1 = 3\xi_2/(1-x)`,
:math:`\Phi_2 = 3\xi_1/(1-x) + 3\xi_2^2 q`,
:math:`\Phi_3 = \xi_0/(1-x) + 3\xi_1\xi_2/(1-x)^2 + \xi_2^3 q'`, and the second derivatives
:math:`\Phi_{03} = 1/(1-x)`, :math:`\Phi_{12} = 3/(1-x)`, :math:`\Phi_{13} = 3\xi_2/(1-x)^2`,
:math:`\Phi_{22} = 6\xi_2 q`, :math:`\Phi_{23} = 3\xi_1/(1-x)^2 + 3\xi_2^2 q'`,
:math:`\Phi_{33} = \xi_0/(1-x)^2 + 6\xi_1\xi_2/(1-x)^3 + \xi_2^3 q''` (all others vanish).
:math:`q, q', q''` are evaluated in closed form for :math:`x \ge 0.2` and from their power series
(48 terms, truncation error below 1e-25) below, where the closed forms lose digits to cancellation.

The equations are computed by the compiled kernels of :mod:`theory._kernels` (one state at a
time; the equilibrium ODE calls the same kernels); the functions here validate the input,
broadcast over the leading axes and assemble the arrays.

References
----------
.. [KMO] D. V. Khakhar, J. J. McCarthy, J. M. Ottino, "Mixing and segregation of granular
   materials in chute flows", Chaos 9, 594 (1999), doi:10.1063/1.166434. Eqs. 6, 7, 9, 13, 17-18.
.. [MCSL] G. A. Mansoori, N. F. Carnahan, K. E. Starling, T. W. Leland, "Equilibrium
   thermodynamic properties of the mixture of hard spheres", J. Chem. Phys. 54, 1523 (1971),
   doi:10.1063/1.1675048.
.. [CS] N. F. Carnahan, K. E. Starling, "Equation of state for nonattracting rigid spheres",
   J. Chem. Phys. 51, 635 (1969), doi:10.1063/1.1672048.
.. [RG] T. M. Reed, K. E. Gubbins, *Applied Statistical Mechanics* (McGraw-Hill, 1973).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from granseg.eos import carnahan_starling_contact_value, carnahan_starling_z
from theory import _kernels as K
from theory._inputs import NU_EOS_MAX

__all__ = [
    "moments",
    "volume_fraction",
    "contact_values",
    "pressure",
    "pressure_bmcsl",
    "chemical_potentials",
    "chemical_potentials_reed_gubbins",
    "excess_chemical_potentials",
    "chemical_potential_jacobian",
    "pressure_ideal",
    "chemical_potentials_ideal",
    "chemical_potential_jacobian_ideal",
    "compressibility_carnahan_starling",
    "pressure_carnahan_starling",
    "contact_value_equal_size",
    "free_energy_function_equal_size",
    "excess_chemical_potential_equal_size",
    "chemical_potentials_equal_size",
    "jacobian_offset_equal_size",
]

_FOUR_PI_3 = 4.0 * np.pi / 3.0


# ---------------------------------------------------------------------------------------------
# input handling
# ---------------------------------------------------------------------------------------------
def _as_state(n: ArrayLike, radii: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validate and convert number densities (..., 2) and radii (2,)."""
    n = np.asarray(n, dtype=float)
    radii = np.asarray(radii, dtype=float)
    if n.ndim == 0 or n.shape[-1] != 2:
        raise ValueError(f"number densities must have shape (..., 2); got shape {n.shape}")
    if radii.shape != (2,):
        raise ValueError(f"radii must have shape (2,); got shape {radii.shape}")
    if not np.all(np.isfinite(radii)) or np.any(radii <= 0.0):
        raise ValueError(f"radii must be finite and positive; got {radii.tolist()}")
    if not np.all(np.isfinite(n)):
        raise ValueError("number densities must be finite")
    if np.any(n < 0.0):
        bad = n[np.any(n < 0.0, axis=-1)][0]
        raise ValueError(f"number densities must be non-negative; got n = {bad.tolist()}")
    return n, radii


def _check_packing(nu: NDArray[np.float64], n: NDArray[np.float64]) -> None:
    """Raise if any state exceeds the fluid range nu <= NU_EOS_MAX (random close packing)."""
    bad = nu > NU_EOS_MAX
    if np.any(bad):
        idx = np.argmax(bad) if nu.ndim else ()
        nu_bad = np.ravel(nu)[idx] if nu.ndim else float(nu)
        n_bad = n.reshape(-1, 2)[idx] if nu.ndim else n
        raise ValueError(
            f"volume fraction nu = {float(nu_bad):.6g} > {NU_EOS_MAX} at n = "
            f"{np.asarray(n_bad).tolist()}: beyond random close packing, where the BMCSL fluid "
            "equation of state ends (it diverges only at nu = 1, so the numbers there mean nothing)"
        )


def _flat(n: NDArray[np.float64]) -> NDArray[np.float64]:
    """States (..., 2) as the C-contiguous (N, 2) float64 array the kernels take."""
    return np.ascontiguousarray(n.reshape(-1, 2), dtype=np.float64)


def _symmetric(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., 3) values for (11, 12, 22) as a symmetric (..., 2, 2) array."""
    out = np.empty(v.shape[:-1] + (2, 2))
    out[..., 0, 0] = v[..., 0]
    out[..., 0, 1] = out[..., 1, 0] = v[..., 1]
    out[..., 1, 1] = v[..., 2]
    return out


def _moments(n: NDArray[np.float64], radii: NDArray[np.float64]) -> NDArray[np.float64]:
    xi = K.moments_many(_flat(n), float(radii[0]), float(radii[1]))
    return xi.reshape(n.shape[:-1] + (4,))


# ---------------------------------------------------------------------------------------------
# BMCSL mixture
# ---------------------------------------------------------------------------------------------
def moments(n: ArrayLike, radii: ArrayLike) -> NDArray[np.float64]:
    r"""Moments :math:`\xi_0 \ldots \xi_3` of the size distribution (docs/theory.md §0).

    .. math::

        \xi_p = \frac{4\pi}{3}\left(n_1 R_1^p + n_2 R_2^p\right), \quad p = 0, 1, 2, 3 .

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities :math:`\bar n_i = n_i R_1^3` [-].
    radii : array_like, shape (2,)
        Radii :math:`\bar R_i = R_i/R_1` [-].

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        :math:`\xi_p` in units of :math:`R_1^{p-3}`; :math:`\xi_3 = \nu` is the volume fraction.

    Examples
    --------
    >>> import numpy as np
    >>> xi = moments([0.1, 0.0], [1.0, 0.5])
    >>> bool(np.isclose(xi[3], 4 * np.pi / 30))
    True
    """
    n, radii = _as_state(n, radii)
    return _moments(n, radii)


def volume_fraction(n: ArrayLike, radii: ArrayLike) -> NDArray[np.float64]:
    r"""Solids volume fraction :math:`\nu = \xi_3 = (4\pi/3)\sum_i n_i R_i^3` (docs/theory.md §0).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    radii : array_like, shape (2,)
        Radii [-].

    Returns
    -------
    numpy.ndarray, shape (...)
        Volume fraction [-].

    Examples
    --------
    >>> round(float(volume_fraction([0.035810, 0.035810], [1.0, 1.0])), 4)
    0.3
    """
    return moments(n, radii)[..., 3]


def contact_values(n: ArrayLike, radii: ArrayLike) -> NDArray[np.float64]:
    r"""BMCSL contact values of the pair distribution function (Eq. 7, Mansoori et al.).

    .. math::

        g_{ik} = \frac{1}{1-\nu} + \frac{3 R_iR_k}{R_i+R_k}\frac{\xi_2}{(1-\nu)^2}
                 + 2\left(\frac{R_iR_k}{R_i+R_k}\right)^2 \frac{\xi_2^2}{(1-\nu)^3} .

    The last denominator is :math:`(1-\nu)^3` (docs/theory.md §1.2: the paper's text shows a square,
    which contradicts its own equal-size value).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    radii : array_like, shape (2,)
        Radii [-].

    Returns
    -------
    numpy.ndarray, shape (..., 2, 2)
        :math:`g_{ik}` [-], symmetric.

    Raises
    ------
    ValueError
        If any density is negative or :math:`\nu \ge 1`.

    Examples
    --------
    >>> g = contact_values([0.035810, 0.035810], [1.0, 1.0])
    >>> round(float(g[0, 1]), 4)
    2.4781

    References
    ----------
    KMO Eq. 7; Mansoori et al. (1971); docs/theory.md §1.2.
    """
    n, radii = _as_state(n, radii)
    _check_packing(_moments(n, radii)[..., 3], n)
    g = K.contact_values_many(_flat(n), float(radii[0]), float(radii[1]))
    return _symmetric(g.reshape(n.shape[:-1] + (3,)))


def pressure(n: ArrayLike, radii: ArrayLike, T: ArrayLike) -> NDArray[np.float64]:
    r"""Pressure of the hard-sphere mixture from the contact values (Eq. 6).

    .. math::

        p = nT + \frac{2\pi}{3} T \sum_i\sum_k g_{ik} R_{ik}^3 n_i n_k, \qquad R_{ik} = R_i + R_k .

    With the contact values of Eq. 7 this equals the BMCSL pressure
    (:func:`pressure_bmcsl`).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    radii : array_like, shape (2,)
        Radii [-].
    T : array_like
        Granular temperature :math:`\bar T = T/(m_1 g R_1)` [-], broadcastable to ``n.shape[:-1]``.

    Returns
    -------
    numpy.ndarray, shape (...)
        :math:`\bar p = p R_1^2/(m_1 g)` [-].

    Examples
    --------
    >>> round(float(pressure([0.035810, 0.035810], [1.0, 1.0], 1.0)), 4)
    0.2846

    References
    ----------
    KMO Eq. 6; docs/theory.md §1.1.
    """
    n, radii = _as_state(n, radii)
    g = contact_values(n, radii)
    r3 = np.add.outer(radii, radii) ** 3
    coll = np.einsum("...ik,ik,...i,...k->...", g, r3, n, n)
    return np.asarray(T, dtype=float) * (n.sum(axis=-1) + (2.0 * np.pi / 3.0) * coll)


def pressure_bmcsl(n: ArrayLike, radii: ArrayLike, T: ArrayLike) -> NDArray[np.float64]:
    r"""BMCSL pressure written with the moments (Mansoori et al. 1971).

    .. math::

        \frac{p}{T} = \frac{3}{4\pi}\left[\frac{\xi_0}{1-\nu} + \frac{3\xi_1\xi_2}{(1-\nu)^2}
                      + \frac{(3-\nu)\,\xi_2^3}{(1-\nu)^3}\right] .

    An independent form of :func:`pressure` (used to check Eqs. 6-7).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    radii : array_like, shape (2,)
        Radii [-].
    T : array_like
        Temperature [-].

    Returns
    -------
    numpy.ndarray, shape (...)
        Pressure [-].

    Examples
    --------
    >>> round(float(pressure_bmcsl([0.035810, 0.035810], [1.0, 1.0], 1.0)), 4)
    0.2846
    """
    n, radii = _as_state(n, radii)
    xi = _moments(n, radii)
    nu = xi[..., 3]
    _check_packing(nu, n)
    w = 1.0 - nu
    x0, x1, x2 = xi[..., 0], xi[..., 1], xi[..., 2]
    core = x0 / w + 3.0 * x1 * x2 / w**2 + (3.0 - nu) * x2**3 / w**3
    return np.asarray(T, dtype=float) * core / _FOUR_PI_3


def excess_chemical_potentials(n: ArrayLike, radii: ArrayLike, T: ArrayLike) -> NDArray[np.float64]:
    r"""Excess chemical potentials :math:`\mu_i^E = \mu_i - T\ln n_i` (docs/theory.md §1.4, §5).

    .. math::

        \frac{\mu_i^E}{T} = \sum_{p=0}^{3} R_i^p\,\Phi_p(\xi_0,\ldots,\xi_3) .

    This is the Widom insertion free energy :math:`-T\ln P_i^{ins}` of the flux-reversal
    criterion (Eq. 60).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    radii : array_like, shape (2,)
        Radii [-].
    T : array_like
        Temperature [-], broadcastable to ``n.shape[:-1]``.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`\bar\mu_i^E` [-].

    Examples
    --------
    >>> float(excess_chemical_potentials([0.0, 0.0], [1.0, 0.5], 1.0)[0])
    0.0
    """
    n, radii = _as_state(n, radii)
    _check_packing(_moments(n, radii)[..., 3], n)
    mu = K.excess_mu_many(_flat(n), float(radii[0]), float(radii[1])).reshape(n.shape)
    return np.asarray(T, dtype=float)[..., None] * mu


def chemical_potentials(n: ArrayLike, radii: ArrayLike, T: ArrayLike) -> NDArray[np.float64]:
    r"""BMCSL chemical potentials per particle (Eq. 9 via the free energy, docs/theory.md §1.3-1.4).

    .. math::

        \frac{\mu_i}{T} = \ln n_i + \sum_{p=0}^{3} R_i^p\,\Phi_p ,

    with :math:`\Phi_p = \partial\Phi/\partial\xi_p` of the BMCSL excess free energy (module
    docstring). The thermal de Broglie term is dropped, as in the paper; it cancels in every
    derivative at constant T. This is identical to the Reed-Gubbins form of Eq. 9
    (:func:`chemical_potentials_reed_gubbins`). A zero density gives :math:`-\infty`.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    radii : array_like, shape (2,)
        Radii [-].
    T : array_like
        Temperature [-], broadcastable to ``n.shape[:-1]``.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`\bar\mu_i = \mu_i/(m_1 g R_1)` [-].

    Examples
    --------
    >>> mu = chemical_potentials([0.035552, 0.035552], [1.0, 0.7], 1.0)
    >>> [round(float(v), 4) for v in mu]
    [-0.3119, -1.6675]

    References
    ----------
    KMO Eq. 9; docs/theory.md §1.3-1.4.
    """
    n, radii = _as_state(n, radii)
    with np.errstate(divide="ignore"):
        logn = np.log(n)
    return excess_chemical_potentials(n, radii, T) + np.asarray(T, dtype=float)[..., None] * logn


def chemical_potentials_reed_gubbins(
    n: ArrayLike, radii: ArrayLike, T: ArrayLike
) -> NDArray[np.float64]:
    r"""Chemical potentials in the Reed-Gubbins form printed as Eq. 9 (docs/theory.md §1.3).

    .. math::

        \frac{\mu_i}{T} &= \ln n_i - \ln(1-\nu) + \frac{4\pi p R_i^3}{3T}
            + \frac{3\xi_2 R_i + 3\xi_1 R_i^2}{1-\nu} + \frac{9\xi_2^2R_i^2}{2(1-\nu)^2} \\
          &\quad + 3\left(\frac{\xi_2R_i}{\nu}\right)^2
               \left[\ln(1-\nu) + \frac{\nu}{1-\nu} - \frac{\nu^2}{2(1-\nu)^2}\right]
            - \left(\frac{\xi_2R_i}{\nu}\right)^3
               \left[2\ln(1-\nu) + \frac{\nu(2-\nu)}{1-\nu}\right],

    with p from Eq. 6. Mathematically identical to :func:`chemical_potentials`; kept as an
    independent check. It loses digits as :math:`\nu \to 0` (the brackets cancel) and needs
    :math:`\nu > 0`.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], not both zero.
    radii : array_like, shape (2,)
        Radii [-].
    T : array_like
        Temperature [-].

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`\bar\mu_i` [-].

    Examples
    --------
    >>> mu = chemical_potentials_reed_gubbins([0.035810, 0.035810], [1.0, 1.0], 1.0)
    >>> round(float(mu[0]), 4)
    1.5422

    References
    ----------
    KMO Eq. 9; Reed & Gubbins (1973).
    """
    n, radii = _as_state(n, radii)
    xi = _moments(n, radii)
    nu = xi[..., 3]
    _check_packing(nu, n)
    if np.any(nu <= 0.0):
        raise ValueError("the Reed-Gubbins form needs nu > 0; use chemical_potentials instead")
    T = np.asarray(T, dtype=float)
    p_over_T = pressure(n, radii, 1.0)
    x1, x2 = xi[..., 1][..., None], xi[..., 2][..., None]
    nu_, w = nu[..., None], 1.0 - nu[..., None]
    lg = np.log1p(-nu_)
    s = x2 * radii / nu_
    with np.errstate(divide="ignore"):
        logn = np.log(n)
    mu_over_T = (
        logn
        - lg
        + _FOUR_PI_3 * p_over_T[..., None] * radii**3
        + 3.0 * x2 * radii / w
        + 3.0 * x1 * radii**2 / w
        + 4.5 * x2**2 * radii**2 / w**2
        + 3.0 * s**2 * (lg + nu_ / w - nu_**2 / (2.0 * w**2))
        - s**3 * (2.0 * lg + nu_ * (2.0 - nu_) / w)
    )
    return T[..., None] * mu_over_T


def chemical_potential_jacobian(
    n: ArrayLike, radii: ArrayLike, T: ArrayLike
) -> NDArray[np.float64]:
    r"""Derivatives :math:`\mu_{ik} = (\partial\mu_i/\partial n_k)_T` (docs/theory.md §1.4).

    .. math::

        \frac{\mu_{ik}}{T} = \frac{\delta_{ik}}{n_i}
            + \frac{4\pi}{3}\sum_{p,q=0}^{3} R_i^p R_k^q\,\Phi_{pq},
        \qquad \Phi_{pq} = \frac{\partial^2\Phi}{\partial\xi_p\,\partial\xi_q},

    with the closed-form :math:`\Phi_{pq}` of the module docstring. The matrix is symmetric
    (Maxwell relation) and obeys Gibbs-Duhem, :math:`\partial p/\partial n_k = \sum_i n_i\mu_{ik}`.
    A zero density gives an infinite diagonal element.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    radii : array_like, shape (2,)
        Radii [-].
    T : array_like
        Temperature [-], broadcastable to ``n.shape[:-1]``.

    Returns
    -------
    numpy.ndarray, shape (..., 2, 2)
        :math:`\bar\mu_{ik} = \partial\bar\mu_i/\partial\bar n_k` [-]; index ``[..., i, k]``.

    Examples
    --------
    >>> J = chemical_potential_jacobian([0.035810, 0.035810], [1.0, 1.0], 1.0)
    >>> [round(float(v), 1) for v in (J[0, 0], J[0, 1])]
    [157.0, 129.1]

    References
    ----------
    KMO Eqs. 9, 11, 27; docs/theory.md §1.4.
    """
    n, radii = _as_state(n, radii)
    _check_packing(_moments(n, radii)[..., 3], n)
    ex = K.jacobian_excess_many(_flat(n), float(radii[0]), float(radii[1]))
    ex = _symmetric(ex.reshape(n.shape[:-1] + (3,)))
    with np.errstate(divide="ignore"):
        inv = 1.0 / n
    ideal = inv[..., :, None] * np.eye(2)
    ideal = np.where(np.eye(2, dtype=bool), ideal, 0.0)
    T = np.asarray(T, dtype=float)[..., None, None]
    return T * (ideal + ex)


# ---------------------------------------------------------------------------------------------
# ideal gas (Eq. 13, docs/theory.md §1.6)
# ---------------------------------------------------------------------------------------------
def pressure_ideal(n: ArrayLike, T: ArrayLike) -> NDArray[np.float64]:
    r"""Ideal-gas pressure :math:`p = nT`, :math:`n = n_1 + n_2` (Eq. 13, docs/theory.md §1.6).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    T : array_like
        Temperature [-].

    Returns
    -------
    numpy.ndarray, shape (...)
        Pressure [-].

    Examples
    --------
    >>> float(pressure_ideal([0.1, 0.2], 2.0))
    0.6000000000000001
    """
    n, _ = _as_state(n, [1.0, 1.0])
    return np.asarray(T, dtype=float) * n.sum(axis=-1)


def chemical_potentials_ideal(n: ArrayLike, T: ArrayLike) -> NDArray[np.float64]:
    r"""Ideal-gas chemical potentials :math:`\mu_i = T\ln n_i` (Eq. 13, docs/theory.md §1.6).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    T : array_like
        Temperature [-].

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`\bar\mu_i` [-].

    Examples
    --------
    >>> float(chemical_potentials_ideal([1.0, 1.0], 1.0)[0])
    0.0
    """
    n, _ = _as_state(n, [1.0, 1.0])
    with np.errstate(divide="ignore"):
        return np.asarray(T, dtype=float)[..., None] * np.log(n)


def chemical_potential_jacobian_ideal(n: ArrayLike, T: ArrayLike) -> NDArray[np.float64]:
    r"""Ideal-gas derivatives :math:`\mu_{ik} = T\delta_{ik}/n_i` (Eq. 13).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    T : array_like
        Temperature [-].

    Returns
    -------
    numpy.ndarray, shape (..., 2, 2)
        :math:`\bar\mu_{ik}` [-].

    Examples
    --------
    >>> chemical_potential_jacobian_ideal([0.5, 0.25], 1.0).tolist()
    [[2.0, 0.0], [0.0, 4.0]]
    """
    n, _ = _as_state(n, [1.0, 1.0])
    with np.errstate(divide="ignore"):
        inv = 1.0 / n
    diag = np.where(np.eye(2, dtype=bool), inv[..., :, None], 0.0)
    return np.asarray(T, dtype=float)[..., None, None] * diag


# ---------------------------------------------------------------------------------------------
# equal sizes (Eqs. 17-18, docs/theory.md §1.5)
# ---------------------------------------------------------------------------------------------
def _check_nu_scalar(nu: NDArray[np.float64]) -> None:
    if np.any(nu < 0.0):
        raise ValueError("volume fraction must be non-negative")
    if not np.all(np.isfinite(nu)):
        raise ValueError("volume fraction must be finite")
    if np.any(nu > NU_EOS_MAX):
        raise ValueError(
            f"volume fraction nu = {float(np.max(nu)):.6g} > {NU_EOS_MAX}: beyond random close "
            "packing, where the Carnahan-Starling fluid equation of state ends"
        )


def compressibility_carnahan_starling(nu: ArrayLike) -> NDArray[np.float64]:
    r"""Carnahan-Starling compressibility factor :math:`Z = p/(nT)` (Eq. 18, docs/theory.md §1.5).

    .. math::

        Z = \frac{1+\nu+\nu^2-\nu^3}{(1-\nu)^3} .

    Parameters
    ----------
    nu : array_like
        Volume fraction [-].

    Returns
    -------
    numpy.ndarray
        Z [-].

    Examples
    --------
    >>> float(compressibility_carnahan_starling(0.0))
    1.0
    """
    nu = np.asarray(nu, dtype=float)
    _check_nu_scalar(nu)
    return carnahan_starling_z(nu)


def pressure_carnahan_starling(n_total: ArrayLike, R: float, T: ArrayLike) -> NDArray[np.float64]:
    r"""Equal-size pressure :math:`p = nTZ(\nu)`, :math:`\nu = (4\pi/3)nR^3` (Eq. 18).

    Parameters
    ----------
    n_total : array_like
        Total number density :math:`n = n_1 + n_2` [-].
    R : float
        Common radius [-].
    T : array_like
        Temperature [-].

    Returns
    -------
    numpy.ndarray
        Pressure [-].

    Examples
    --------
    >>> round(float(pressure_carnahan_starling(2 * 0.035810, 1.0, 1.0)), 4)
    0.2846
    """
    n_total = np.asarray(n_total, dtype=float)
    nu = _FOUR_PI_3 * n_total * R**3
    return np.asarray(T, dtype=float) * n_total * compressibility_carnahan_starling(nu)


def contact_value_equal_size(nu: ArrayLike) -> NDArray[np.float64]:
    r"""Equal-size contact value :math:`g = (2-\nu)/[2(1-\nu)^3]` (Eq. 18, docs/theory.md §1.5).

    Parameters
    ----------
    nu : array_like
        Volume fraction [-].

    Returns
    -------
    numpy.ndarray
        :math:`g_{ik}` (the same for all pairs) [-].

    Examples
    --------
    >>> round(float(contact_value_equal_size(0.3)), 5)
    2.47813
    """
    nu = np.asarray(nu, dtype=float)
    _check_nu_scalar(nu)
    return carnahan_starling_contact_value(nu)


def free_energy_function_equal_size(nu: ArrayLike) -> NDArray[np.float64]:
    r"""Function :math:`F(\nu) = (7\nu - 3\nu^2 - \nu^3)/(1-\nu)^2` (Eq. 17, docs/theory.md §1.5).

    Parameters
    ----------
    nu : array_like
        Volume fraction [-].

    Returns
    -------
    numpy.ndarray
        F [-].

    Examples
    --------
    >>> float(free_energy_function_equal_size(0.0))
    0.0
    """
    nu = np.asarray(nu, dtype=float)
    _check_nu_scalar(nu)
    return (7.0 * nu - 3.0 * nu**2 - nu**3) / (1.0 - nu) ** 2


def excess_chemical_potential_equal_size(nu: ArrayLike) -> NDArray[np.float64]:
    r"""Carnahan-Starling excess chemical potential :math:`\mu^{ex}/T` (docs/theory.md §1.5).

    .. math::

        \frac{\mu^{ex}}{T} = F(\nu) + \nu Z(\nu) = \frac{8\nu - 9\nu^2 + 3\nu^3}{(1-\nu)^3} .

    Parameters
    ----------
    nu : array_like
        Volume fraction [-].

    Returns
    -------
    numpy.ndarray
        :math:`\mu^{ex}/T` [-].

    Examples
    --------
    >>> round(float(excess_chemical_potential_equal_size(0.3)), 5)
    4.87172
    """
    nu = np.asarray(nu, dtype=float)
    _check_nu_scalar(nu)
    return (8.0 * nu - 9.0 * nu**2 + 3.0 * nu**3) / (1.0 - nu) ** 3


def chemical_potentials_equal_size(n: ArrayLike, R: float, T: ArrayLike) -> NDArray[np.float64]:
    r"""Equal-size chemical potentials (Eq. 17, docs/theory.md §1.5).

    .. math::

        \mu_i = T\left[\ln n_i + F(\nu)\right] + \frac{4\pi}{3} p R^3 ,
        \qquad p = nTZ(\nu) .

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-].
    R : float
        Common radius [-].
    T : array_like
        Temperature [-].

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`\bar\mu_i` [-].

    Examples
    --------
    >>> mu = chemical_potentials_equal_size([0.035810, 0.035810], 1.0, 1.0)
    >>> round(float(mu[1]), 4)
    1.5422
    """
    n, _ = _as_state(n, [R, R])
    T = np.asarray(T, dtype=float)
    ntot = n.sum(axis=-1)
    nu = _FOUR_PI_3 * ntot * R**3
    p = pressure_carnahan_starling(ntot, R, T)
    with np.errstate(divide="ignore"):
        logn = np.log(n)
    return (
        T[..., None] * (logn + free_energy_function_equal_size(nu)[..., None])
        + (_FOUR_PI_3 * p * R**3)[..., None]
    )


def jacobian_offset_equal_size(n_total: ArrayLike, R: float, T: ArrayLike) -> NDArray[np.float64]:
    r"""Equal-size G of :math:`\mu_{ik} = T\delta_{ik}/n_i + G` (docs/theory.md §1.5).

    .. math::

        G = T\,\frac{4\pi R^3}{3}\,\frac{d(\mu^{ex}/T)}{d\nu}
          = T\,\frac{4\pi R^3}{3}\,\frac{8 - 2\nu}{(1-\nu)^4} .

    Parameters
    ----------
    n_total : array_like
        Total number density [-].
    R : float
        Common radius [-].
    T : array_like
        Temperature [-].

    Returns
    -------
    numpy.ndarray
        G [-] (the same for every (i, k)).

    Examples
    --------
    >>> round(float(jacobian_offset_equal_size(2 * 0.035810, 1.0, 1.0)), 3)
    129.101
    """
    n_total = np.asarray(n_total, dtype=float)
    nu = _FOUR_PI_3 * n_total * R**3
    _check_nu_scalar(nu)
    return np.asarray(T, dtype=float) * _FOUR_PI_3 * R**3 * (8.0 - 2.0 * nu) / (1.0 - nu) ** 4
