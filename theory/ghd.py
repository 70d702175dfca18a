r"""The Garzó-Hrenya-Dufty (GHD) closure: inelastic binary mixtures beside the elastic theory.

The paper's transport coefficients (:mod:`theory.transport`) are those of elastic mixtures.
The revised Enskog theory of inelastic polydisperse mixtures of Garzó, Hrenya & Dufty
(GHD07) expands about the homogeneous cooling state (HCS) instead: each species has its own
temperature :math:`T_i = \gamma_i T` (non-equipartition), the mixture cools at
:math:`\zeta^{(0)}`, and the Navier-Stokes mass flux (first Sonine approximation) is

.. math::

    \mathbf j_1 = -\frac{m_1}{\rho}\sum_l m_l D_{1l}\,\nabla n_l
                  - \frac{\rho\,D_1^T}{T}\,\nabla T, \qquad \mathbf j_2 = -\mathbf j_1,

with gravity entering only through the momentum balance :math:`\nabla p = \rho\mathbf g`
(docs/theory.md §12). This module is its validated NumPy API; the compiled implementation
is :mod:`theory._ghd_kernels`, which the chute equilibrium
(:func:`theory.equilibrium.chute_profile` with ``closure="ghd"``) calls from its compiled
right-hand side.

Assumptions, and where the project's flows violate them (:func:`validity`):

* smooth (frictionless) spheres: the DEM's frictional spheres are outside the theory;
* Maxwellian HCS (leading Sonine) and first-Sonine fluxes: a few per cent in
  :math:`T_1/T_2` for :math:`e \gtrsim 0.7`, worse at larger mass ratios;
* Enskog's molecular chaos: velocity correlations grow above :math:`\nu \approx 0.5`;
* Navier-Stokes order: gradients weak on the mean free path,
  :math:`\ell\,|\partial_z \ln T| \ll 1`, and no shear-rate effect on :math:`T_1/T_2` (the chute
  is sheared, the HCS is not).

Units are the project's (:math:`R_1 = m_1 = g = 1`); restitution is a scalar or a symmetric
2x2 pair matrix.

References
----------
.. [GD99] V. Garzó, J. W. Dufty, Phys. Rev. E 60, 5706 (1999), doi:10.1103/PhysRevE.60.5706.
.. [GHD07] V. Garzó, C. M. Hrenya, J. W. Dufty, Phys. Rev. E 76, 031303 and 031304 (2007).
.. [MHG] J. A. Murray, V. Garzó, C. M. Hrenya, Powder Technol. 220, 24 (2012),
   arXiv:1009.0208.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from theory import _ghd_kernels as G
from theory import thermo, transport

__all__ = [
    "VARIANT_PREFIX",
    "HomogeneousCoolingState",
    "GHDCoefficients",
    "restitution_matrix",
    "homogeneous_cooling_state",
    "transport_coefficients",
    "mutual_diffusivity",
    "binary_diffusivity",
    "mean_free_path",
    "validity",
]


#: Label prefix of the chute-theory variants that use this closure (theory_variants.csv).
VARIANT_PREFIX = "ghd"


@dataclass(frozen=True)
class HomogeneousCoolingState:
    """The HCS of a binary mixture (Maxwellian approximation, GD99).

    Attributes
    ----------
    temperatures : ndarray, shape (..., 2)
        :math:`T_1, T_2` at the mixture temperature, :math:`nT = n_1T_1 + n_2T_2`.
    ratio : ndarray, shape (...)
        :math:`T_1/T_2`.
    cooling_rate : ndarray, shape (...)
        :math:`\\zeta^{(0)}` in :math:`dT/dt = -\\zeta^{(0)} T` [1/time].
    pressure : ndarray, shape (...)
        GHD pressure :math:`p` [m1 g / R1^2].
    """

    temperatures: NDArray[np.float64]
    ratio: NDArray[np.float64]
    cooling_rate: NDArray[np.float64]
    pressure: NDArray[np.float64]


@dataclass(frozen=True)
class GHDCoefficients:
    """First-Sonine GHD coefficients of a binary mixture (docs/theory.md §12.3-12.4).

    Attributes
    ----------
    temperatures, cooling_rate, pressure
        As :class:`HomogeneousCoolingState` (``temperatures`` from the imposed ratio where
        one was given).
    dp_dn : ndarray, shape (..., 2)
        :math:`\\partial p/\\partial n_j` at constant T.
    DT : ndarray, shape (..., 2)
        Thermal-diffusion coefficients :math:`D_i^T` (:math:`D_1^T = -D_2^T`) [R1^2/time].
    D : ndarray, shape (..., 2, 2)
        Mass-diffusion coefficients :math:`D_{ij}` (:math:`m_1D_{1j} = -m_2D_{2j}`).
    """

    temperatures: NDArray[np.float64]
    cooling_rate: NDArray[np.float64]
    pressure: NDArray[np.float64]
    dp_dn: NDArray[np.float64]
    DT: NDArray[np.float64]
    D: NDArray[np.float64]


def restitution_matrix(restitution: ArrayLike) -> NDArray[np.float64]:
    """A scalar or symmetric 2x2 restitution as the 2x2 pair matrix, validated.

    Raises
    ------
    ValueError
        Unless every entry lies in (0, 1] and the matrix is symmetric.
    """
    e = np.asarray(restitution, dtype=float)
    if e.ndim == 0:
        e = np.full((2, 2), float(e))
    if e.shape != (2, 2):
        raise ValueError(f"restitution must be a scalar or a 2x2 matrix; got shape {e.shape}")
    if not (np.all(np.isfinite(e)) and np.all(e > 0.0) and np.all(e <= 1.0)):
        raise ValueError(f"restitution coefficients must lie in (0, 1]; got {e.tolist()}")
    if e[0, 1] != e[1, 0]:
        raise ValueError(f"the restitution matrix must be symmetric; got {e.tolist()}")
    return e


def _prepare(n, radii, masses, restitution, T, temperature_ratio):
    n, radii, masses, T = transport._as_state(n, radii, masses, T)
    thermo._check_packing(thermo.volume_fraction(n, radii), n)
    e = restitution_matrix(restitution)
    lead = n.shape[:-1]
    if temperature_ratio is None:
        tau = np.zeros(lead)
    else:
        tau = np.broadcast_to(np.asarray(temperature_ratio, dtype=float), lead)
        if not (np.all(np.isfinite(tau)) and np.all(tau > 0.0)):
            raise ValueError("temperature_ratio T1/T2 must be finite and positive")
    flat = np.ascontiguousarray(n.reshape(-1, 2))
    out = G.coefficients_many(
        flat,
        float(radii[0]),
        float(radii[1]),
        float(masses[0]),
        float(masses[1]),
        float(e[0, 0]),
        float(e[0, 1]),
        float(e[1, 1]),
        np.ascontiguousarray(T.reshape(-1)),
        np.ascontiguousarray(tau.reshape(-1)),
    )
    return out.reshape(lead + (12,))


def homogeneous_cooling_state(
    n: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    restitution: ArrayLike,
    T: ArrayLike = 1.0,
) -> HomogeneousCoolingState:
    r"""Temperature ratio, cooling rate and pressure of the HCS (GD99, Maxwellian approximation).

    The partial cooling rates of Maxwellians at :math:`T_i`, :math:`T_j` (GD99 Eq. 2.17, d = 3),

    .. math::

        \zeta_i = \tfrac83\sqrt{2\pi}\sum_j n_j\sigma_{ij}^2\chi_{ij}\mu_{ji}(1+e_{ij})
        \Big(\frac{T_i}{m_i}+\frac{T_j}{m_j}\Big)^{1/2}
        \Big[1-\frac{\mu_{ji}}{2}(1+e_{ij})\Big(1+\frac{m_iT_j}{m_jT_i}\Big)\Big],

    with :math:`\mu_{ji} = m_j/(m_i+m_j)` and :math:`\sigma_{ij} = R_i+R_j`, are equal in the
    HCS, :math:`\zeta_1 = \zeta_2 = \zeta^{(0)}`; that fixes :math:`T_1/T_2`. For one species
    :math:`\zeta^{(0)} = \tfrac43\sqrt\pi(1-e^2)\chi n\sigma^2\sqrt{T/m}` (Haff's law).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [R1^-3].
    radii, masses : array_like, shape (2,)
        [R1], [m1].
    restitution : float or array_like, shape (2, 2)
        Coefficients of normal restitution of the pairs.
    T : float or array_like, shape (...)
        Mixture temperature [m1 g R1].

    Returns
    -------
    HomogeneousCoolingState

    Examples
    --------
    >>> s = homogeneous_cooling_state([0.01, 0.01], [1.0, 1.0], [1.0, 1.0], 0.8)
    >>> round(float(s.ratio), 12)
    1.0
    """
    c = _prepare(n, radii, masses, restitution, T, None)
    return HomogeneousCoolingState(
        temperatures=c[..., 0:2].copy(),
        ratio=c[..., 0] / c[..., 1],
        cooling_rate=c[..., 2].copy(),
        pressure=c[..., 3].copy(),
    )


def transport_coefficients(
    n: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    restitution: ArrayLike,
    T: ArrayLike = 1.0,
    temperature_ratio: ArrayLike | None = None,
) -> GHDCoefficients:
    r"""GHD first-Sonine mass and thermal diffusion coefficients (docs/theory.md §12.3-12.4).

    See :func:`theory._ghd_kernels.coefficients` for the equations (GHD07-II with the binary
    chemical-potential terms of MHG). At :math:`e = 1` they reduce to the revised Enskog
    first-Sonine coefficients with :math:`k_T = 0` (the ``"none"`` closure of
    :mod:`theory.transport`): the second Sonine term that gives the elastic theory its
    thermal diffusion is outside the first Sonine approximation.

    Parameters
    ----------
    n, radii, masses, restitution, T
        As :func:`homogeneous_cooling_state`.
    temperature_ratio : float or array_like, optional
        Impose :math:`T_1/T_2` (e.g. a measured one) instead of the HCS value, everywhere the
        partial temperatures enter (their derivatives in :math:`n_j` then come from the
        normalisation :math:`nT = n_1T_1 + n_2T_2` alone).

    Returns
    -------
    GHDCoefficients
    """
    c = _prepare(n, radii, masses, restitution, T, temperature_ratio)
    lead = c.shape[:-1]
    return GHDCoefficients(
        temperatures=c[..., 0:2].copy(),
        cooling_rate=c[..., 2].copy(),
        pressure=c[..., 3].copy(),
        dp_dn=c[..., 4:6].copy(),
        DT=c[..., 6:8].copy(),
        D=c[..., 8:12].reshape(lead + (2, 2)).copy(),
    )


def mutual_diffusivity(
    n: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    restitution: ArrayLike,
    T: ArrayLike = 1.0,
    temperature_ratio: ArrayLike | None = None,
) -> NDArray[np.float64]:
    r"""The mutual diffusivity of species 1 at uniform T and pressure [R1^2/time].

    With :math:`\nabla T = 0` and :math:`\nabla p = 0` (mechanical equilibrium, reached long
    before diffusion acts), :math:`\partial_j p\,\nabla n_j = 0` links the two density
    gradients, and the flux is Fickian in :math:`n_1`:

    .. math::

        \mathbf j_1 = -m_1 D_\mathrm{mut}\nabla n_1, \qquad
        D_\mathrm{mut} = \frac{m_1 D_{11} - m_2 D_{12}\,(\partial_1 p/\partial_2 p)}{\rho}.

    This is the coefficient that sets the segregation time :math:`\tau_\mathrm{seg} \sim
    H^2/(\pi^2 D_\mathrm{mut})` beside the elastic :math:`D_{12}` of :mod:`theory.transport`
    (whose flux has the same form at uniform T and p).
    """
    c = transport_coefficients(n, radii, masses, restitution, T, temperature_ratio)
    nn = np.asarray(n, dtype=float)
    m = np.asarray(masses, dtype=float)
    rho = nn @ m
    ratio = c.dp_dn[..., 0] / c.dp_dn[..., 1]
    return (m[0] * c.D[..., 0, 0] - m[1] * c.D[..., 0, 1] * ratio) / rho


def binary_diffusivity(
    n: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    restitution: ArrayLike,
    T: ArrayLike = 1.0,
) -> NDArray[np.float64]:
    r"""The GHD binary diffusivity in the elastic theory's normalisation [R1^2/time].

    .. math::

        D_{12}^{GHD}(e) = [D_{12}]_1\,rac{D_\mathrm{mut}(e)}{D_\mathrm{mut}(e=1)},

    where :math:`D_\mathrm{mut}` is :func:`mutual_diffusivity`: at :math:`e = 1` GHD's mutual
    diffusivity is the first-approximation Enskog :math:`[D_{12}]_1` times the thermodynamic
    factor of the mixture (tested), so this is the :math:`D_{12}` that, put into the elastic
    theory's flux (:mod:`theory.fluxes`, :mod:`theory.transient`), gives GHD's mutual
    diffusion at uniform T and p. It is the option ``restitution=`` of
    :func:`theory.transient.prescribed_bed_transient`.
    """
    d1 = transport.binary_diffusivity(n, radii, masses, T, order=1)
    ratio = mutual_diffusivity(n, radii, masses, restitution, T) / mutual_diffusivity(
        n, radii, masses, 1.0, T
    )
    return d1 * ratio


def mean_free_path(n: ArrayLike, radii: ArrayLike) -> NDArray[np.float64]:
    r"""Enskog mean free path of the mixture, :math:`\ell = 1/(\sqrt2\pi\sum_{ij} x_i n_j
    \sigma_{ij}^2\chi_{ij})` [R1] (the collision rate over the mean speed, equal masses).
    """
    n = np.asarray(n, dtype=float)
    radii = np.asarray(radii, dtype=float)
    g = thermo.contact_values(n, radii)
    s = radii[:, None] + radii[None, :]
    x = n / n.sum(axis=-1)[..., None]
    rate = np.einsum("...i,...j,ij,...ij->...", x, n, s**2, g)
    return 1.0 / (math.sqrt(2.0) * math.pi * rate)


def validity(
    n: ArrayLike,
    radii: ArrayLike,
    dlnT_dz: ArrayLike,
    *,
    frictional: bool,
    nu: ArrayLike | None = None,
    nu_max: float = 0.5,
    gradient_max: float = 0.2,
) -> list[str]:
    r"""Plain statements of where the GHD assumptions are violated on a profile (empty if none).

    Parameters
    ----------
    n : array_like, shape (m, 2)
        Number densities along the profile [R1^-3].
    radii : array_like, shape (2,)
    dlnT_dz : array_like, shape (m,)
        :math:`\partial_z\ln T` along the profile [1/R1].
    frictional : bool
        Whether the particles have tangential friction (DEM).
    nu : array_like, shape (m,), optional
        Volume fractions to judge (e.g. the sphere-smeared ones a simulation measures);
        default: those of ``n``. The Knudsen number uses the states of ``n`` whose volume
        fraction is below 0.6 (a bin of point densities in a layered bed can exceed close
        packing, where no mean free path is defined).
    nu_max : float
        Volume fraction above which molecular chaos is no longer a fair assumption.
    gradient_max : float
        Largest acceptable Knudsen number :math:`\ell\,|\partial_z\ln T|`.
    """
    n = np.atleast_2d(np.asarray(n, dtype=float))
    out = []
    if frictional:
        out.append("the particles are frictional; GHD is a theory of smooth spheres")
    nu_n = thermo.volume_fraction(n, radii)
    nu = nu_n if nu is None else np.asarray(nu, dtype=float)
    if np.nanmax(nu) > nu_max:
        out.append(
            f"the volume fraction reaches {np.nanmax(nu):.2f} > {nu_max} (velocity correlations "
            "beyond Enskog's molecular chaos)"
        )
    fluid = nu_n < 0.6
    grad = np.broadcast_to(np.abs(np.asarray(dlnT_dz, dtype=float)), nu_n.shape)
    kn = mean_free_path(n[fluid], radii) * grad[fluid] if fluid.any() else np.zeros(1)
    if np.nanmax(kn) > gradient_max:
        out.append(
            f"the temperature varies on the mean free path (Knudsen number l|dlnT/dz| up to "
            f"{np.nanmax(kn):.2f} > {gradient_max}): beyond Navier-Stokes order"
        )
    return out
