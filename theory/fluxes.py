r"""Diffusion fluxes of a binary granular mixture and the flux-reversal criterion.

docs/theory.md §4-5 (KMO Sec. III.C, Eqs. 31-53 and 59-62). The mass flux of species 1 in the
mass-averaged frame, :math:`j_1 = \rho_1 v_1 = -j_2`, is

.. math::

    j_1 = -\frac{n^2 m_1m_2}{\rho}D_{12}\bigl[d_1 + k_T\nabla\ln T\bigr],

with the diffusion force :math:`d_1` of Eq. 25 and the coefficients of :mod:`theory.transport`
(:math:`D_{12} = [D_{12}]_2`, :math:`k_T` of the chosen closure). Changing the independent
gradients to :math:`(\nabla p, \nabla T, \nabla f)`, :math:`f = n_1/n`, splits it into pressure,
temperature and ordinary diffusion, :math:`j_1 = j_1^p + j_1^T + j_1^f`.

Gradients are components along one direction (e.g. :math:`z`); the fluxes are linear in them,
so vector gradients are handled component by component (add a leading axis). Shapes follow
:mod:`theory.thermo`: ``n`` is ``(..., 2)``, ``radii`` and ``masses`` are ``(2,)``, ``T`` and
the scalar gradients broadcast against ``n.shape[:-1]``, and ``grad_n`` is ``(..., 2)``.
Units are the project's dimensionless ones (:math:`R_1 = m_1 = g = 1`; a mass flux is then in
units of :math:`m_1 g^{1/2} R_1^{-5/2}`).

References
----------
.. [KMO] D. V. Khakhar, J. J. McCarthy, J. M. Ottino, "Mixing and segregation of granular
   materials in chute flows", Chaos 9, 594 (1999), doi:10.1063/1.166434. Eqs. 25, 31-53, 59-62.
.. [HCB] J. O. Hirschfelder, C. F. Curtiss, R. B. Bird, *Molecular Theory of Gases and
   Liquids* (Wiley, 1954), §7.4 (pressure, thermal and ordinary diffusion).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from theory import thermo
from theory import transport as _tr

__all__ = [
    "pressure_gradient",
    "number_density_gradients",
    "diffusion_force",
    "mass_flux",
    "flux_components",
    "flux_components_ideal",
    "flux_components_equal_size",
    "flux_reversal_bracket",
    "flux_reversal_criterion",
    "predicts_flux_reversal",
]

ExcessChemicalPotentials = Callable[
    [NDArray[np.float64], NDArray[np.float64], ArrayLike], NDArray[np.float64]
]

_Fluxes = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def _state(n, radii, masses, T):
    """Validated float arrays; T broadcast to n.shape[:-1] (errors from theory.transport)."""
    return _tr._as_state(n, radii, masses, T)


def _state_nT(n, T):
    """Validated n (..., 2) and T broadcast to n.shape[:-1], for the gradient conversions."""
    n, _, _, T = _tr._as_state(n, [1.0, 1.0], [1.0, 1.0], T)
    return n, T


def _scalar_grad(x: ArrayLike, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    x = np.asarray(x, dtype=float)
    try:
        return np.broadcast_to(x, shape)
    except ValueError:
        raise ValueError(f"{name} with shape {x.shape} does not broadcast to {shape}") from None


def _grad_n(x: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    x = np.asarray(x, dtype=float)
    if x.ndim == 0 or x.shape[-1] != 2:
        raise ValueError(f"grad_n must have shape (..., 2); got {x.shape}")
    try:
        return np.broadcast_to(x, shape)
    except ValueError:
        raise ValueError(f"grad_n with shape {x.shape} does not broadcast to {shape}") from None


def _prefactor(n: NDArray[np.float64], masses: NDArray[np.float64], d12: NDArray[np.float64]):
    """-(n^2 m1 m2/rho) D12, shape (...)."""
    return -(n.sum(axis=-1) ** 2) * masses.prod() * d12 / (n @ masses)


def _thermo_sums(n, radii, T):
    """mu_ik, p, Lambda = sum_ik n_i n_k mu_ik, S_1 = sum_k n_k mu_1k, n_f (docs/theory.md §4)."""
    jac = thermo.chemical_potential_jacobian(n, radii, T)
    p = thermo.pressure(n, radii, T)
    lam = np.einsum("...i,...ik,...k->...", n, jac, n)
    s1 = np.einsum("...k,...k->...", jac[..., 0, :], n)
    nf = -(n.sum(axis=-1) ** 2) * np.einsum("...i,...i->...", n, jac[..., :, 0] - jac[..., :, 1])
    nf = nf / lam
    return jac, p, lam, s1, nf


# ---------------------------------------------------------------------------------------------
# gradients
# ---------------------------------------------------------------------------------------------
def pressure_gradient(
    n: ArrayLike, radii: ArrayLike, T: ArrayLike, grad_n: ArrayLike, grad_T: ArrayLike = 0.0
) -> NDArray[np.float64]:
    r"""Pressure gradient implied by the equation of state (docs/theory.md §1.4, §4).

    .. math::

        \nabla p = \sum_k \Bigl(\sum_i n_i\mu_{ik}\Bigr)\nabla n_k + \frac{p}{T}\nabla T ,

    using Gibbs-Duhem, :math:`(\partial p/\partial n_k)_T = \sum_i n_i\mu_{ik}`, and
    :math:`p \propto T` for hard spheres.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    T : array_like
        Granular temperature [-], broadcastable to ``n.shape[:-1]``.
    grad_n : array_like, shape (..., 2)
        :math:`\nabla\bar n_i` along one direction [-].
    grad_T : array_like
        :math:`\nabla\bar T` along the same direction [-].

    Returns
    -------
    numpy.ndarray, shape (...)
        :math:`\nabla\bar p` [-].

    Examples
    --------
    >>> g = pressure_gradient([1e-6, 1e-6], [1.0, 1.0], 2.0, [1e-7, 0.0], 0.0)
    >>> round(float(g), 10)  # nearly ideal: T grad n
    2e-07

    References
    ----------
    KMO Eq. 6; docs/theory.md §1.4 (b).
    """
    n, T = _state_nT(n, T)
    gn = _grad_n(grad_n, n.shape)
    gT = _scalar_grad(grad_T, n.shape[:-1], "grad_T")
    jac = thermo.chemical_potential_jacobian(n, radii, T)
    dpdn = np.einsum("...i,...ik->...k", n, jac)
    return np.einsum("...k,...k->...", dpdn, gn) + thermo.pressure(n, radii, T) / T * gT


def number_density_gradients(
    n: ArrayLike,
    radii: ArrayLike,
    T: ArrayLike,
    grad_p: ArrayLike,
    grad_T: ArrayLike = 0.0,
    grad_f: ArrayLike = 0.0,
) -> NDArray[np.float64]:
    r"""Number-density gradients from :math:`(\nabla p, \nabla T, \nabla f)` (docs/theory.md §4).

    .. math::

        \nabla n = \frac{n}{\Lambda}\nabla p - \frac{p}{T}\frac{n}{\Lambda}\nabla T
                   + n_f\nabla f,\qquad
        \nabla n_1 = f\nabla n + n\nabla f,\quad \nabla n_2 = (1-f)\nabla n - n\nabla f,

    with :math:`\Lambda = \sum_{ik}n_in_k\mu_{ik} = n(\partial p/\partial n)_{T,f}` (Eq. 33) and
    :math:`n_f = (\partial n/\partial f)_{p,T} = -n^2\sum_i n_i(\mu_{i1}-\mu_{i2})/\Lambda`.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    T : array_like
        Granular temperature [-].
    grad_p, grad_T, grad_f : array_like
        :math:`\nabla\bar p`, :math:`\nabla\bar T`, :math:`\nabla f` along one direction [-].

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`\nabla\bar n_i` [-].

    Examples
    --------
    >>> g = number_density_gradients([1e-6, 1e-6], [1.0, 1.0], 1.0, 0.0, 0.0, 0.1)
    >>> [round(float(v), 9) for v in g]  # at fixed p and T only the composition changes
    [2e-07, -2e-07]

    References
    ----------
    KMO Eq. 33; docs/theory.md §4.
    """
    n, T = _state_nT(n, T)
    shape = n.shape[:-1]
    gp = _scalar_grad(grad_p, shape, "grad_p")
    gT = _scalar_grad(grad_T, shape, "grad_T")
    gf = _scalar_grad(grad_f, shape, "grad_f")
    _, p, lam, _, nf = _thermo_sums(n, radii, T)
    ntot = n.sum(axis=-1)
    f = n[..., 0] / ntot
    gntot = (ntot / lam) * (gp - p / T * gT) + nf * gf
    return np.stack([f * gntot + ntot * gf, (1.0 - f) * gntot - ntot * gf], axis=-1)


# ---------------------------------------------------------------------------------------------
# diffusion force and direct flux
# ---------------------------------------------------------------------------------------------
def diffusion_force(
    n: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    T: ArrayLike,
    grad_n: ArrayLike,
    grad_T: ArrayLike = 0.0,
) -> NDArray[np.float64]:
    r"""Diffusion forces :math:`d_i` of Eq. 25 (docs/theory.md §3.2, §4).

    .. math::

        d_i = -\frac{\rho_i}{n\rho T}\nabla p + \frac{n_i}{nT}\sum_k\mu_{ik}\nabla n_k
              + A_i\nabla\ln T ,

    with :math:`\nabla p` from the equation of state (:func:`pressure_gradient`) and
    :math:`A_i` of Eq. 28. They sum to zero, :math:`d_1 + d_2 = 0` (Gibbs-Duhem and
    :math:`A_1 + A_2 = p/(nT)`).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-].
    grad_n : array_like, shape (..., 2)
        :math:`\nabla\bar n_i` along one direction [-].
    grad_T : array_like
        :math:`\nabla\bar T` along the same direction [-].

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`\bar d_i = d_i R_1` [-]; :math:`d_1` is ``[..., 0]``.

    Examples
    --------
    >>> d = diffusion_force([0.01, 0.02], [1.0, 0.5], [1.0, 0.125], 1.0, [0.0, 0.0], 0.1)
    >>> abs(float(d[0] + d[1])) < 1e-15
    True

    References
    ----------
    KMO Eq. 25; Jenkins & Mancini (1989); docs/theory.md §3.2.
    """
    n, radii, masses, T = _state(n, radii, masses, T)
    gn = _grad_n(grad_n, n.shape)
    gT = _scalar_grad(grad_T, n.shape[:-1], "grad_T")
    jac = thermo.chemical_potential_jacobian(n, radii, T)
    gp = pressure_gradient(n, radii, T, gn, gT)
    A = _tr.temperature_force_coefficients(n, radii, masses, T)
    ntot = n.sum(axis=-1)[..., None]
    rho = (n @ masses)[..., None]
    T_ = T[..., None]
    return (
        -(n * masses) / (ntot * rho * T_) * gp[..., None]
        + n / (ntot * T_) * np.einsum("...ik,...k->...i", jac, gn)
        + A * (gT / T)[..., None]
    )


def mass_flux(
    n: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    T: ArrayLike,
    grad_n: ArrayLike,
    grad_T: ArrayLike = 0.0,
    closure: str = "enskog",
) -> NDArray[np.float64]:
    r"""Mass flux :math:`j_1 = \rho_1v_1` in the mass-averaged frame (docs/theory.md §4).

    .. math::

        j_1 = -\frac{n^2 m_1m_2}{\rho}D_{12}\bigl[d_1 + k_T\nabla\ln T\bigr] = -j_2 ,

    from :math:`v_1 - v_2 = -(n^2/(n_1n_2))D_{12}(d_1 + k_T\nabla\ln T)` and
    :math:`\rho_1v_1 + \rho_2v_2 = 0`; :math:`d_1` from :func:`diffusion_force`,
    :math:`D_{12} = [D_{12}]_2` and :math:`k_T` from
    :func:`theory.transport.transport_coefficients`.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-].
    grad_n : array_like, shape (..., 2)
        :math:`\nabla\bar n_i` along one direction [-].
    grad_T : array_like
        :math:`\nabla\bar T` along the same direction [-].
    closure : str
        Thermal-diffusion closure with a kernel code (:data:`theory.closures.CLOSURES`).

    Returns
    -------
    numpy.ndarray, shape (...)
        :math:`\bar j_1` [-] (the number flux is :math:`J_1 = j_1/m_1`).

    Examples
    --------
    A dilute gas heated at uniform pressure (:math:`\nabla n_i = -n_i\nabla T/T`): the heavy
    species goes to the cold side.

    >>> j = mass_flux([1e-6, 1e-6], [1.0, 1.0], [1.0, 0.5], 1.0, [-1e-6, -1e-6], 1.0)
    >>> bool(j < 0)
    True

    References
    ----------
    KMO Eqs. 24-25; Hirschfelder, Curtiss & Bird (1954) §7.4; docs/theory.md §4.
    """
    n, radii, masses, T = _state(n, radii, masses, T)
    gT = _scalar_grad(grad_T, n.shape[:-1], "grad_T")
    tc = _tr.transport_coefficients(n, radii, masses, T, closure=closure)
    d1 = diffusion_force(n, radii, masses, T, grad_n, gT)[..., 0]
    return _prefactor(n, masses, tc.D12) * (d1 + tc.kT * gT / T)


# ---------------------------------------------------------------------------------------------
# (p, T, f) decomposition
# ---------------------------------------------------------------------------------------------
def flux_components(
    n: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    T: ArrayLike,
    grad_p: ArrayLike,
    grad_T: ArrayLike = 0.0,
    grad_f: ArrayLike = 0.0,
    closure: str = "enskog",
) -> _Fluxes:
    r"""Pressure, temperature and ordinary diffusion fluxes, general form (docs/theory.md §4).

    With :math:`\Lambda = \sum_{ik}n_in_k\mu_{ik}`, :math:`S_1 = \sum_k n_k\mu_{1k}`,
    :math:`n_f = -n^2\sum_i n_i(\mu_{i1}-\mu_{i2})/\Lambda` and
    :math:`P \equiv -n^2m_1m_2D_{12}/\rho`,

    .. math::

        j_1^p &= P\,\frac{1}{nT}\Bigl[\frac{n_1S_1}{\Lambda} - \frac{\rho_1}{\rho}\Bigr]\nabla p,\\
        j_1^T &= P\,\Bigl[k_T + A_1 - \frac{p\,n_1S_1}{nT\Lambda}\Bigr]\nabla\ln T,\\
        j_1^f &= P\,\frac{n_1}{nT}\Bigl[n(\mu_{11}-\mu_{12}) + \frac{n_f}{n}S_1\Bigr]\nabla f,

    and :math:`j_1 = j_1^p + j_1^T + j_1^f` equals :func:`mass_flux` for the same gradients.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-].
    grad_p, grad_T, grad_f : array_like
        :math:`\nabla\bar p`, :math:`\nabla\bar T`, :math:`\nabla f` along one direction [-].
    closure : str
        Thermal-diffusion closure with a kernel code (:data:`theory.closures.CLOSURES`).

    Returns
    -------
    j_p, j_T, j_f : numpy.ndarray, shape (...)
        Mass fluxes of species 1 [-].

    Examples
    --------
    >>> jp, jT, jf = flux_components([0.01, 0.01], [1.0, 1.0], [1.0, 0.5], 1.0, 1.0)
    >>> bool(jp > 0)  # heavier particles go to high pressure
    True

    References
    ----------
    KMO Eqs. 31-46 ("recast ... in terms of p, T and f"); docs/theory.md §4.
    """
    n, radii, masses, T = _state(n, radii, masses, T)
    shape = n.shape[:-1]
    gp = _scalar_grad(grad_p, shape, "grad_p")
    gT = _scalar_grad(grad_T, shape, "grad_T")
    gf = _scalar_grad(grad_f, shape, "grad_f")
    tc = _tr.transport_coefficients(n, radii, masses, T, closure=closure)
    jac, p, lam, s1, nf = _thermo_sums(n, radii, T)
    ntot = n.sum(axis=-1)
    n1 = n[..., 0]
    rho = n @ masses
    P = _prefactor(n, masses, tc.D12)
    j_p = P / (ntot * T) * (n1 * s1 / lam - n1 * masses[0] / rho) * gp
    j_T = P * (tc.kT + tc.A[..., 0] - p * n1 * s1 / (ntot * T * lam)) * gT / T
    j_f = P * n1 / (ntot * T) * (ntot * (jac[..., 0, 0] - jac[..., 0, 1]) + nf / ntot * s1) * gf
    return j_p, j_T, j_f


def flux_components_ideal(
    n: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    T: ArrayLike,
    grad_p: ArrayLike,
    grad_T: ArrayLike = 0.0,
    grad_f: ArrayLike = 0.0,
    closure: str = "enskog",
) -> _Fluxes:
    r"""Ideal-gas (dilute) forms of the three fluxes (Eqs. 47-49; docs/theory.md §4).

    The Hirschfelder-Curtiss-Bird forms, with :math:`p = nT`:

    .. math::

        j_1^p = \frac{n m_1m_2n_1n_2(m_1-m_2)}{\rho^2 p}D_{12}\nabla p,\qquad
        j_1^T = -\frac{n^2m_1m_2}{\rho}D_{12}k_T\nabla\ln T,\qquad
        j_1^f = -\frac{n^2m_1m_2}{\rho}D_{12}\nabla f .

    :math:`D_{12}` and :math:`k_T` are evaluated at the given state (their dilute values as
    :math:`\nu \to 0`, where these forms equal :func:`flux_components`).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-].
    grad_p, grad_T, grad_f : array_like
        :math:`\nabla\bar p`, :math:`\nabla\bar T`, :math:`\nabla f` along one direction [-].
    closure : str
        Thermal-diffusion closure with a kernel code (:data:`theory.closures.CLOSURES`).

    Returns
    -------
    j_p, j_T, j_f : numpy.ndarray, shape (...)
        Mass fluxes of species 1 [-].

    Examples
    --------
    >>> jp, jT, jf = flux_components_ideal([1e-6, 1e-6], [1.0, 1.0], [1.0, 0.5], 1.0, 0.0, 1.0)
    >>> bool(jT < 0)  # heavier particles go to low temperature
    True

    References
    ----------
    KMO Eqs. 47-49; Hirschfelder, Curtiss & Bird (1954) Eq. 7.4-1; docs/theory.md §4.
    """
    n, radii, masses, T = _state(n, radii, masses, T)
    shape = n.shape[:-1]
    gp = _scalar_grad(grad_p, shape, "grad_p")
    gT = _scalar_grad(grad_T, shape, "grad_T")
    gf = _scalar_grad(grad_f, shape, "grad_f")
    tc = _tr.transport_coefficients(n, radii, masses, T, closure=closure)
    ntot = n.sum(axis=-1)
    rho = n @ masses
    m1, m2 = masses
    P = _prefactor(n, masses, tc.D12)
    p_ideal = ntot * T
    j_p = ntot * m1 * m2 * n[..., 0] * n[..., 1] * (m1 - m2) / (rho**2 * p_ideal) * tc.D12 * gp
    return j_p, P * tc.kT * gT / T, P * gf


def flux_components_equal_size(
    n: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    T: ArrayLike,
    grad_p: ArrayLike,
    grad_T: ArrayLike = 0.0,
    grad_f: ArrayLike = 0.0,
    closure: str = "enskog",
) -> _Fluxes:
    r"""Equal-size forms of the three fluxes (Eqs. 50-53; docs/theory.md §4).

    For :math:`R_1 = R_2`, :math:`n_1S_1/\Lambda = f` and :math:`n_f = 0` at any :math:`\nu`, so

    .. math::

        j_1^p = \frac{m_1m_2n_1n_2(m_1-m_2)}{\rho^2T}D_{12}\nabla p \quad\text{(Eq. 52)},\qquad
        j_1^f = -\frac{D_{12}m_1m_2n^2}{\rho}\nabla f \quad\text{(Eq. 53)},

        j_1^T = -\frac{n^2m_1m_2}{\rho}D_{12}\Bigl[k_T + A_1 - f\frac{p}{nT}\Bigr]\nabla\ln T ,

    the ideal forms with :math:`p \to nT` in :math:`j^p`; :math:`D_{12}` keeps its
    :math:`1/g_{12}`, and :math:`j^T` does not simplify (:math:`A_1` depends on the masses).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-]; must be equal.
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-].
    grad_p, grad_T, grad_f : array_like
        :math:`\nabla\bar p`, :math:`\nabla\bar T`, :math:`\nabla f` along one direction [-].
    closure : str
        Thermal-diffusion closure with a kernel code (:data:`theory.closures.CLOSURES`).

    Returns
    -------
    j_p, j_T, j_f : numpy.ndarray, shape (...)
        Mass fluxes of species 1 [-].

    Raises
    ------
    ValueError
        If the radii differ.

    Examples
    --------
    >>> jp, jT, jf = flux_components_equal_size([0.03, 0.03], [1.0, 1.0], [1.0, 0.5], 1.0, 0, 0, 1)
    >>> bool(jf < 0)  # ordinary diffusion runs down the composition gradient
    True

    References
    ----------
    KMO Eqs. 50-53; docs/theory.md §4.
    """
    n, radii, masses, T = _state(n, radii, masses, T)
    if radii[0] != radii[1]:
        raise ValueError(f"equal-size forms need equal radii; got {radii.tolist()}")
    shape = n.shape[:-1]
    gp = _scalar_grad(grad_p, shape, "grad_p")
    gT = _scalar_grad(grad_T, shape, "grad_T")
    gf = _scalar_grad(grad_f, shape, "grad_f")
    tc = _tr.transport_coefficients(n, radii, masses, T, closure=closure)
    ntot = n.sum(axis=-1)
    rho = n @ masses
    m1, m2 = masses
    P = _prefactor(n, masses, tc.D12)
    f = n[..., 0] / ntot
    z = thermo.pressure(n, radii, T) / (ntot * T)
    j_p = m1 * m2 * n[..., 0] * n[..., 1] * (m1 - m2) / (rho**2 * T) * tc.D12 * gp
    j_T = P * (tc.kT + tc.A[..., 0] - f * z) * gT / T
    return j_p, j_T, P * gf


# ---------------------------------------------------------------------------------------------
# flux reversal (docs/theory.md §5)
# ---------------------------------------------------------------------------------------------
def _excess_derivatives(
    n1: ArrayLike,
    radii: ArrayLike,
    T: ArrayLike,
    excess_chemical_potentials: ExcessChemicalPotentials | None,
    n2: ArrayLike,
    rel_step: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """n1, T and the central differences d mu_i^E/d n1 at (n1, n2), each (...,) / (..., 2)."""
    mu_e = (
        thermo.excess_chemical_potentials
        if excess_chemical_potentials is None
        else (excess_chemical_potentials)
    )
    n1 = np.asarray(n1, dtype=float)
    n2 = np.broadcast_to(np.asarray(n2, dtype=float), n1.shape)
    T = np.broadcast_to(np.asarray(T, dtype=float), n1.shape)
    radii = np.asarray(radii, dtype=float)
    if not (np.all(np.isfinite(n1)) and np.all(n1 > 0.0)):
        raise ValueError("n1 must be finite and positive")
    if np.any(n2 < 0.0):
        raise ValueError("n2 must be non-negative")
    if not (np.all(np.isfinite(T)) and np.all(T > 0.0)):
        raise ValueError("the granular temperature must be finite and positive")
    if not 0.0 < rel_step < 1e-2:
        raise ValueError(f"rel_step must lie in (0, 0.01); got {rel_step}")
    h = rel_step * n1
    plus = np.stack([n1 + h, n2], axis=-1)
    minus = np.stack([n1 - h, n2], axis=-1)
    dmu = (np.asarray(mu_e(plus, radii, T)) - np.asarray(mu_e(minus, radii, T))) / (
        2.0 * h[..., None]
    )
    return n1, T, dmu[..., 0], dmu[..., 1]


def flux_reversal_bracket(
    n1: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    T: ArrayLike = 1.0,
    excess_chemical_potentials: ExcessChemicalPotentials | None = None,
    n2: ArrayLike = 0.0,
    rel_step: float = 1e-5,
) -> NDArray[np.float64]:
    r"""The bracket of Eq. 59: sign of the pressure-diffusion flux as :math:`n_2 \to 0`.

    Expanding :math:`j_1^p` to first order in :math:`n_2` (docs/theory.md §5),

    .. math::

        j_1^p \approx \frac{n\rho_2D_{12}}{\rho\,n_1(\partial p/\partial n_1)_T}
        \Bigl\{m_1 - m_2 + \frac{m_1n_1}{T}\frac{\partial\mu_2^E}{\partial n_1}
              - \frac{m_2n_1}{T}\frac{\partial\mu_1^E}{\partial n_1}\Bigr\}\nabla p ,

    with a positive prefactor, so the large species 1 moves up the pressure gradient (flux
    reversal) when the bracket is negative. The derivatives of the excess chemical potentials
    :math:`\mu_i^E = \mu_i - T\ln n_i` (:math:`= -T\ln P_i^{ins}`, Eq. 60) are central
    differences in :math:`n_1` at :math:`(n_1, n_2)`.

    Parameters
    ----------
    n1 : array_like, shape (...)
        Number density of species 1 [-], positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-]; with hard-sphere :math:`\mu^E \propto T` the bracket does not
        depend on it.
    excess_chemical_potentials : callable, optional
        ``f(n, radii, T) -> (..., 2)`` with ``n`` of shape ``(..., 2)``; default the BMCSL
        :func:`theory.thermo.excess_chemical_potentials`. Pass a fit of measured insertion
        probabilities, :math:`-T\ln P_i^{ins}`, to apply the criterion to simulation data.
    n2 : array_like
        Density of species 2 at which the derivatives are taken [-]; the expansion point is
        :math:`n_2 = 0` (default).
    rel_step : float
        Relative step of the central difference in :math:`n_1`.

    Returns
    -------
    numpy.ndarray, shape (...)
        The bracket [units of mass, :math:`m_1`].

    Examples
    --------
    >>> b = flux_reversal_bracket(1e-8, [1.0, 0.5], [1.0, 0.125])  # dilute: m1 - m2
    >>> round(float(b), 6)
    0.875

    References
    ----------
    KMO Eqs. 59-60; docs/theory.md §5.
    """
    masses = np.asarray(masses, dtype=float)
    n1, T, d1, d2 = _excess_derivatives(n1, radii, T, excess_chemical_potentials, n2, rel_step)
    m1, m2 = masses
    return m1 - m2 + (m1 * n1 / T) * d2 - (m2 * n1 / T) * d1


def flux_reversal_criterion(
    n1: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    T: ArrayLike = 1.0,
    excess_chemical_potentials: ExcessChemicalPotentials | None = None,
    n2: ArrayLike = 0.0,
    rel_step: float = 1e-5,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Left and right sides of the flux-reversal condition, Eq. 61 (docs/theory.md §5).

    .. math::

        -\frac{\partial}{\partial\ln n_1}\bigl[\bar m\ln P_1^{ins} - \ln P_2^{ins}\bigr]
        > 1 - \bar m,\qquad \ln P_i^{ins} = -\mu_i^E/T,\quad \bar m = m_2/m_1 ,

    which is "bracket of Eq. 59 < 0" divided by :math:`m_1`. The paper writes
    :math:`\bar m = R^3` (equal material densities); the general mass ratio is used here.

    Parameters
    ----------
    n1, radii, masses, T, excess_chemical_potentials, n2, rel_step
        As in :func:`flux_reversal_bracket`.

    Returns
    -------
    lhs, rhs : numpy.ndarray, shape (...)
        :math:`\frac{n_1}{T}(\bar m\,\partial_{n_1}\mu_1^E - \partial_{n_1}\mu_2^E)` and
        :math:`1 - \bar m` [-].

    Examples
    --------
    >>> lhs, rhs = flux_reversal_criterion(0.3 / (4 * np.pi / 3), [1.0, 0.7], [1.0, 0.343])
    >>> bool(lhs < 0 < rhs)
    True

    References
    ----------
    KMO Eqs. 60-62; docs/theory.md §5.
    """
    masses = np.asarray(masses, dtype=float)
    n1, T, d1, d2 = _excess_derivatives(n1, radii, T, excess_chemical_potentials, n2, rel_step)
    mbar = masses[1] / masses[0]
    lhs = (n1 / T) * (mbar * d1 - d2)
    return lhs, np.broadcast_to(1.0 - mbar, lhs.shape).copy()


def predicts_flux_reversal(
    n1: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    T: ArrayLike = 1.0,
    excess_chemical_potentials: ExcessChemicalPotentials | None = None,
    n2: ArrayLike = 0.0,
    rel_step: float = 1e-5,
) -> NDArray[np.bool_]:
    r"""Whether Eq. 61 predicts reversal of the pressure-diffusion flux (docs/theory.md §5).

    .. math::

        -\frac{\partial}{\partial\ln n_1}\bigl[\bar m\ln P_1^{ins} - \ln P_2^{ins}\bigr]
        > 1 - \bar m .

    True means the large species moves towards low pressure (up a gravity bed), i.e. the
    Eq. 59 bracket is negative. The criterion is temperature-independent.

    Parameters
    ----------
    n1, radii, masses, T, excess_chemical_potentials, n2, rel_step
        As in :func:`flux_reversal_bracket`.

    Returns
    -------
    numpy.ndarray of bool, shape (...)

    Examples
    --------
    >>> nu = np.array([0.1, 0.3, 0.5, 0.6])
    >>> predicts_flux_reversal(nu / (4 * np.pi / 3), [1.0, 0.5], [1.0, 0.125]).tolist()
    [False, False, False, False]

    References
    ----------
    KMO Eq. 61; docs/theory.md §5.
    """
    lhs, rhs = flux_reversal_criterion(
        n1, radii, masses, T, excess_chemical_potentials, n2, rel_step
    )
    return lhs > rhs
