r"""Revised-Enskog first-Sonine transport coefficients of a binary hard-sphere mixture.

The quantities of docs/theory.md §3.2-3.7 that enter the chute equilibrium (Eqs. 24-30) and the
diffusion fluxes (§4): the binary diffusivity :math:`D_{12}`, the diffusion time coefficients
:math:`t_{i0}`, the thermal-diffusion ratio :math:`k_T` and coefficients :math:`a_{i0}`, the
diffusion-force temperature coefficients :math:`A_i` (Eq. 28) and the coefficients
:math:`B_i` of the equilibrium ODE (Eq. 27).

Units are the project's dimensionless ones (docs/theory.md §0: :math:`R_1 = m_1 = g = 1`), but every
formula holds in any consistent units. Shapes: number densities ``n`` have shape ``(..., 2)``
(species on the last axis; species 1 = large/heavy), ``radii`` and ``masses`` have shape
``(2,)``, ``T`` is a scalar or broadcasts against the leading axes ``...``. Every function is
vectorised over the leading axes. Both species must be present (:math:`n_i > 0`): the binary
diffusion problem is singular otherwise.

Thermodynamic input (the contact values :math:`g_{ik}`, the pressure and the chemical-potential
Jacobian) comes from :mod:`theory.thermo` (BMCSL); contact distances are sums of radii,
:math:`R_{ik} = R_i + R_k`.

The thermal-diffusion closure is the standard Chapman-Cowling first approximation
(:math:`S^{(0)}` and :math:`S^{(1)}` Sonine terms), extended to the revised Enskog theory with
:math:`\chi_{ij} = g_{ij}` (docs/theory.md §3.5). It replaces the Arnarson & Willits (1998)
expressions, which were not available (docs/theory.md §10 item 1). :math:`k_T` is the ratio of the
thermal and diffusion problems solved with the same 3x3 collision matrix (Chapman-Cowling's
:math:`[k_T]_1`); its dilute isotopic limit is :math:`(105/118)\,x_1x_2(m_1-m_2)/(m_1+m_2)`.

Temperature dependence. The collision brackets of §3.5 are quoted at :math:`T = 1`. Every
bracket of two Maxwellians scales as :math:`T^{3/2}` (the relative speed times two velocity
factors of the trial functions), and both right-hand sides scale as :math:`T`; so
:math:`k_T`, :math:`t_{i0}`, :math:`a_{i0}`, :math:`A_i` and :math:`B_i` are independent of
:math:`T`, and :math:`D_{12} \propto T^{1/2}`, as the closed form of §3.4 requires.

References
----------
.. [KMO] D. V. Khakhar, J. J. McCarthy, J. M. Ottino, "Mixing and segregation of granular
   materials in chute flows", Chaos 9, 594 (1999), doi:10.1063/1.166434. Eqs. 24-30.
.. [JM] J. T. Jenkins, F. Mancini, "Kinetic theory for binary mixtures of smooth, nearly elastic
   spheres", Phys. Fluids A 1, 2050 (1989), doi:10.1063/1.857479.
.. [CC] S. Chapman, T. G. Cowling, *The Mathematical Theory of Non-Uniform Gases*, 3rd ed.
   (Cambridge University Press, 1970), §§8.5, 9.8, 16.
.. [LCK] M. López de Haro, E. G. D. Cohen, J. M. Kincaid, "The Enskog theory for multicomponent
   mixtures. I. Linear transport theory", J. Chem. Phys. 78, 2746 (1983), doi:10.1063/1.444985.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from theory import _kernels as K
from theory import closures, thermo

__all__ = [
    "TransportCoefficients",
    "binary_diffusivity",
    "sonine_brackets",
    "sonine_right_hand_sides",
    "sonine_solutions",
    "thermal_diffusion_ratio",
    "thermal_diffusion_coefficients",
    "diffusion_time_coefficients",
    "temperature_force_coefficients",
    "temperature_gradient_coefficients",
    "zero_gravity_alpha12",
    "transport_coefficients",
]


# ---------------------------------------------------------------------------------------------
# input handling
# ---------------------------------------------------------------------------------------------
def _as_state(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Validate (n, radii, masses, T); return float arrays with T broadcast to n.shape[:-1]."""
    n = np.asarray(n, dtype=float)
    radii = np.asarray(radii, dtype=float)
    masses = np.asarray(masses, dtype=float)
    if n.ndim == 0 or n.shape[-1] != 2:
        raise ValueError(f"number densities must have shape (..., 2); got shape {n.shape}")
    if radii.shape != (2,) or masses.shape != (2,):
        raise ValueError(
            f"radii and masses must have shape (2,); got {radii.shape} and {masses.shape}"
        )
    if not (np.all(np.isfinite(radii)) and np.all(radii > 0.0)):
        raise ValueError(f"radii must be finite and positive; got {radii.tolist()}")
    if not (np.all(np.isfinite(masses)) and np.all(masses > 0.0)):
        raise ValueError(f"masses must be finite and positive; got {masses.tolist()}")
    if not (np.all(np.isfinite(n)) and np.all(n > 0.0)):
        raise ValueError(
            "number densities must be finite and positive (both species present): binary "
            "diffusion is undefined for a pure species"
        )
    T = np.asarray(T, dtype=float)
    if not (np.all(np.isfinite(T)) and np.all(T > 0.0)):
        raise ValueError("the granular temperature must be finite and positive")
    try:
        T = np.broadcast_to(T, n.shape[:-1])
    except ValueError:
        raise ValueError(
            f"T with shape {T.shape} does not broadcast to the states' shape {n.shape[:-1]}"
        ) from None
    return n, radii, masses, T


def _check_closure(closure: str) -> int:
    """The kernel code of ``closure`` (:data:`theory.closures.CLOSURES`); ValueError otherwise."""
    return closures.get(closure, kernel=True).code


def _check_order(order: int) -> None:
    if order not in (1, 2):
        raise ValueError(f"order must be 1 (one-term [D12]_1) or 2 ([D12]_2); got {order!r}")


# ---------------------------------------------------------------------------------------------
# calls into the compiled kernels (validated float arrays in, T = 1 unless stated)
# ---------------------------------------------------------------------------------------------
@lru_cache(maxsize=128)
def _pair_brackets(mi: float, mj: float) -> dict[str, float]:
    """Unlike-pair brackets of docs/theory.md §3.5 for the ordered pair (i, j), at T = 1, by
    name (cached: they depend on the masses only; callers must not modify the returned dict)."""
    return dict(zip(K.PAIR_BRACKETS, K.pair_brackets(mi, mj).tolist(), strict=True))


@lru_cache(maxsize=128)
def _bracket_constants(m1: float, m2: float) -> NDArray[np.float64]:
    """All brackets of the kernels for the masses (m1, m2) (read-only, cached)."""
    b = K.bracket_constants(m1, m2)
    b.flags.writeable = False
    return b


def _checked_packing(n: NDArray[np.float64], radii: NDArray[np.float64]) -> None:
    """Refuse states at or beyond nu = 1 (the message of :mod:`theory.thermo`)."""
    thermo._check_packing(thermo.volume_fraction(n, radii), n)


def _sonine_unit_T(
    n: NDArray[np.float64], radii: NDArray[np.float64], masses: NDArray[np.float64]
) -> tuple[NDArray[np.float64], ...]:
    """L (..., 3, 3), r_T, r_D, y^T, y^D (..., 3) and k_T (...) at T = 1 (docs/theory.md §3.5)."""
    m1, m2 = float(masses[0]), float(masses[1])
    out = K.sonine_many(
        thermo._flat(n), float(radii[0]), float(radii[1]), m1, m2, _bracket_constants(m1, m2)
    )
    lead = n.shape[:-1]
    L, rT, rD, yT, yD, kT = out
    return (
        L.reshape(lead + (3, 3)),
        rT.reshape(lead + (3,)),
        rD.reshape(lead + (3,)),
        yT.reshape(lead + (3,)),
        yD.reshape(lead + (3,)),
        kT.reshape(lead),
    )


def _a_i(
    n: NDArray[np.float64], radii: NDArray[np.float64], masses: NDArray[np.float64]
) -> NDArray[np.float64]:
    """A_i (..., 2) of KMO Eq. 28 (docs/theory.md §3.3)."""
    b0 = K.force_coefficients_many(
        thermo._flat(n), float(radii[0]), float(radii[1]), float(masses[0]), float(masses[1])
    )
    return (n / n.sum(axis=-1)[..., None]) * b0.reshape(n.shape)


def _b_i(
    n: NDArray[np.float64], radii: NDArray[np.float64], masses: NDArray[np.float64], code: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """B_i (..., 2) of KMO Eq. 27 (docs/theory.md §3.6), the kernel the equilibrium ODE uses,
    and k_T (...) of the closure with kernel code ``code``."""
    m1, m2 = float(masses[0]), float(masses[1])
    consts = _bracket_constants(m1, m2)
    b = K.temperature_coefficients_many(
        thermo._flat(n), float(radii[0]), float(radii[1]), m1, m2, consts, code
    )
    return b[:, :2].reshape(n.shape), b[:, 2].reshape(n.shape[:-1])


def _d12_first(
    n: NDArray[np.float64],
    radii: NDArray[np.float64],
    masses: NDArray[np.float64],
    T: NDArray[np.float64],
    g: NDArray[np.float64],
) -> NDArray[np.float64]:
    m1, m2 = masses
    r12 = radii[0] + radii[1]
    ntot = n.sum(axis=-1)
    return (
        3.0
        / (8.0 * ntot * r12**2 * g[..., 0, 1])
        * np.sqrt(T * (m1 + m2) / (2.0 * np.pi * m1 * m2))
    )


def _d12_second(
    n: NDArray[np.float64],
    masses: NDArray[np.float64],
    T: NDArray[np.float64],
    yD: NDArray[np.float64],
) -> NDArray[np.float64]:
    # [D12]_2 = -(n1 T rho/(n^2 m1 m2)) alpha_1^D with alpha^D(T) = alpha^D(1)/sqrt(T)
    m1, m2 = masses
    ntot = n.sum(axis=-1)
    rho = n @ masses
    return -(n[..., 0] * rho / (ntot**2 * m1 * m2)) * np.sqrt(T) * yD[..., 0]


def _t0_from_d12(
    n: NDArray[np.float64],
    masses: NDArray[np.float64],
    T: NDArray[np.float64],
    d12: NDArray[np.float64],
) -> NDArray[np.float64]:
    # t_i0 = (2 m_i/T)^(1/2) n m_k D12/(rho n_i), k != i
    ntot = n.sum(axis=-1)[..., None]
    rho = (n @ masses)[..., None]
    return np.sqrt(2.0 * masses / T[..., None]) * ntot * masses[::-1] * d12[..., None] / (rho * n)


def _alpha12(
    n: NDArray[np.float64],
    jac: NDArray[np.float64],
    B: NDArray[np.float64],
    T: NDArray[np.float64],
) -> NDArray[np.float64]:
    m11, m12 = jac[..., 0, 0], jac[..., 0, 1]
    m21, m22 = jac[..., 1, 0], jac[..., 1, 1]
    b1, b2 = B[..., 0], B[..., 1]
    num = (m22 * b1 - m12 * b2) / n[..., 0] - (m11 * b2 - m21 * b1) / n[..., 1]
    return T * num / (m11 * m22 - m12 * m21)


# ---------------------------------------------------------------------------------------------
# public functions
# ---------------------------------------------------------------------------------------------
def binary_diffusivity(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike, order: int = 2
) -> NDArray[np.float64]:
    r"""Revised-Enskog binary diffusivity :math:`D_{12}` (docs/theory.md §3.4-3.5).

    ``order=1`` is the one-term (Chapman-Cowling :math:`[D_{12}]_1`) closed form divided by
    the contact value,

    .. math::

        [D_{12}]_1 = \frac{3}{8\,n R_{12}^2 g_{12}}
            \left[\frac{T(m_1+m_2)}{2\pi m_1m_2}\right]^{1/2} ,

    and ``order=2`` (default) the same-order coefficient of the three-term Sonine problem,

    .. math::

        [D_{12}]_2 = -\frac{n_1 T\rho}{n^2 m_1 m_2}\,\alpha_1^D ,\qquad
        \mathsf{L}\,y^D = (nT, 0, 0)^{\mathsf T},

    with :math:`\mathsf L` from :func:`sonine_brackets`. Here :math:`R_{12} = R_1 + R_2` and the
    diffusion velocities obey :math:`v_1 - v_2 = -(n^2/(n_1n_2)) D_{12}\, d_1`.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities :math:`\bar n_i = n_i R_1^3` [-], both positive.
    radii : array_like, shape (2,)
        Radii :math:`\bar R_i = R_i/R_1` [-].
    masses : array_like, shape (2,)
        Masses :math:`\bar m_i = m_i/m_1` [-].
    T : array_like
        Granular temperature :math:`\bar T = T/(m_1 g R_1)` [-], broadcastable to ``n.shape[:-1]``.
    order : {1, 2}
        Number of Sonine terms in the diffusion problem.

    Returns
    -------
    numpy.ndarray, shape (...)
        :math:`\bar D_{12} = D_{12}/(R_1^{3/2} g^{1/2})` [-].

    Raises
    ------
    ValueError
        For an unknown ``order`` or a non-physical state.

    Examples
    --------
    >>> n = [0.035810, 0.035810]
    >>> round(float(binary_diffusivity(n, [1.0, 1.0], [1.0, 0.5], 1.0, order=1)), 4)
    0.365
    >>> round(float(binary_diffusivity(n, [1.0, 1.0], [1.0, 0.5], 1.0)), 4)
    0.3737

    References
    ----------
    Chapman & Cowling (1970) §9.81, §16.3; docs/theory.md §3.4 (closed form), §3.5 ([D12]_2).
    """
    _check_order(order)
    n, radii, masses, T = _as_state(n, radii, masses, T)
    if order == 1:
        return _d12_first(n, radii, masses, T, thermo.contact_values(n, radii))
    _checked_packing(n, radii)
    yD = _sonine_unit_T(n, radii, masses)[4]
    return _d12_second(n, masses, T, yD)


def sonine_brackets(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike
) -> NDArray[np.float64]:
    r"""The 3x3 first-Sonine collision matrix :math:`\mathsf L` of docs/theory.md §3.5.

    Trial functions :math:`\Phi_i = \mathbf V\cdot[\alpha_i + \beta_i(W_i^2 - 5/2)]`,
    :math:`W_i^2 = m_iV^2/(2T)`, :math:`v_i = (T/m_i)\alpha_i`, unknowns
    :math:`(\alpha_1, \beta_1, \beta_2)` with :math:`\alpha_2 = -(n_1/n_2)\alpha_1`. With
    :math:`E_{ij} = R_{ij}^2 n_in_jg_{ij}` and the pair brackets :math:`b` of §3.5 (ordered pair
    in parentheses),

    .. math::

        \mathsf L = T^{3/2}\begin{pmatrix}
          E_{12}[b^{00s}_{12} - \tfrac{n_1}{n_2}b^{00c}_{12}] & E_{12}b^{01s}_{12}
            & E_{12}b^{01c}_{12} \\
          E_{12}[b^{10s}_{12} - \tfrac{n_1}{n_2}b^{10c}_{12}]
            & E_{12}b^{11s}_{12} + E_{11}b^{11L}_{1} & E_{12}b^{11c}_{12} \\
          E_{12}[b^{10c}_{21} - \tfrac{n_1}{n_2}b^{10s}_{21}] & E_{12}b^{11c}_{21}
            & E_{12}b^{11s}_{21} + E_{22}b^{11L}_{2}
        \end{pmatrix} .

    The brackets are quoted at :math:`T = 1`; the factor :math:`T^{3/2}` is their scaling with
    temperature (module docstring).

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-], broadcastable to ``n.shape[:-1]``.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        :math:`\mathsf L`; rows (alpha-row, beta-row 1, beta-row 2), columns
        :math:`(\alpha_1, \beta_1, \beta_2)`.

    Examples
    --------
    >>> L = sonine_brackets([0.01, 0.01], [1.0, 1.0], [1.0, 1.0], 1.0)
    >>> L.shape
    (3, 3)

    References
    ----------
    Chapman & Cowling (1970) §§8.5, 9.8; López de Haro, Cohen & Kincaid (1983); docs/theory.md §3.5.
    """
    n, radii, masses, T = _as_state(n, radii, masses, T)
    _checked_packing(n, radii)
    return T[..., None, None] ** 1.5 * _sonine_unit_T(n, radii, masses)[0]


def sonine_right_hand_sides(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Right-hand sides of the thermal and diffusion problems (docs/theory.md §3.5).

    .. math::

        r_T = T\,\bigl(0,\ \tfrac52\tfrac{n_1}{m_1}K_1,\
              \tfrac52\tfrac{n_2}{m_2}K_2\bigr)^{\mathsf T},
        \qquad r_D = (nT, 0, 0)^{\mathsf T},

        K_i = 1 + \frac{8\pi}{5}\sum_j n_jR_{ij}^3 g_{ij} M_{ij}M_{ji},
        \qquad M_{ij} = \frac{m_i}{m_i+m_j},

    per unit :math:`\nabla\ln T` and per unit diffusion force :math:`d_1` respectively.
    :math:`K_i` is the revised-Enskog collisional-transfer factor of the heat flux.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-], broadcastable to ``n.shape[:-1]``.

    Returns
    -------
    r_T, r_D : numpy.ndarray, shape (..., 3)

    Examples
    --------
    >>> r_T, r_D = sonine_right_hand_sides([1e-9, 1e-9], [1.0, 1.0], [1.0, 1.0], 1.0)
    >>> round(float(r_T[1] / 1e-9), 6), round(float(r_D[0] / 1e-9), 6)
    (2.5, 2.0)

    References
    ----------
    Chapman & Cowling (1970) §16.3-16.5; docs/theory.md §3.5.
    """
    n, radii, masses, T = _as_state(n, radii, masses, T)
    _checked_packing(n, radii)
    _, r_T, r_D, _, _, _ = _sonine_unit_T(n, radii, masses)
    return T[..., None] * r_T, T[..., None] * r_D


def sonine_solutions(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Solutions :math:`y^T` and :math:`y^D` of :math:`\mathsf L y = r` (docs/theory.md §3.5).

    .. math::

        \mathsf L\,y^T = r_T ,\qquad \mathsf L\,y^D = r_D ,
        \qquad y = (\alpha_1, \beta_1, \beta_2)^{\mathsf T},

    solved with the batched :func:`numpy.linalg.solve`; :math:`\alpha_2 = -(n_1/n_2)\alpha_1`.
    Both solutions scale as :math:`T^{-1/2}`.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-], broadcastable to ``n.shape[:-1]``.

    Returns
    -------
    y_T, y_D : numpy.ndarray, shape (..., 3)

    Examples
    --------
    >>> y_T, y_D = sonine_solutions([0.01, 0.01], [1.0, 1.0], [1.0, 1.0], 1.0)
    >>> abs(float(y_T[0])) < 1e-12  # identical species: no thermal diffusion
    True

    References
    ----------
    docs/theory.md §3.5.
    """
    n, radii, masses, T = _as_state(n, radii, masses, T)
    _checked_packing(n, radii)
    _, _, _, yT, yD, _ = _sonine_unit_T(n, radii, masses)
    s = 1.0 / np.sqrt(T)[..., None]
    return s * yT, s * yD


def thermal_diffusion_ratio(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike
) -> NDArray[np.float64]:
    r"""Thermal-diffusion ratio :math:`k_T` (first approximation, RET; docs/theory.md §3.5).

    Defined by :math:`v_1 - v_2 = -(n^2/(n_1n_2))D_{12}(d_1 + k_T\nabla\ln T)` and computed as
    the same-order ratio (Chapman-Cowling's :math:`[k_T]_1`)

    .. math::

        k_T = \frac{\alpha_1^T}{\alpha_1^D} ,

    with :math:`y^T, y^D` from :func:`sonine_solutions`. :math:`k_T > 0` when the heavier
    species 1 goes to the cold side. Independent of :math:`T`. Dilute isotopic limit:
    :math:`k_T = \tfrac{105}{118}x_1x_2(m_1-m_2)/(m_1+m_2)`.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-] (the result does not depend on it).

    Returns
    -------
    numpy.ndarray, shape (...)
        :math:`k_T` [-].

    Examples
    --------
    >>> round(float(thermal_diffusion_ratio([1e-9, 1e-9], [1.0, 1.0], [1.0, 0.5], 1.0)), 7)
    0.0690109

    References
    ----------
    Chapman & Cowling (1970) §9.8, Eq. 9.81,1-9.82; docs/theory.md §3.5.
    """
    n, radii, masses, T = _as_state(n, radii, masses, T)
    _checked_packing(n, radii)
    return _sonine_unit_T(n, radii, masses)[5]


def thermal_diffusion_coefficients(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike
) -> NDArray[np.float64]:
    r"""Thermal-diffusion coefficients :math:`a_{i0}` of Eq. 24 (docs/theory.md §3.5).

    .. math::

        a_{i0} = -\left(\frac{2T}{m_i}\right)^{1/2}\alpha_i^T ,
        \qquad \alpha_2^T = -\frac{n_1}{n_2}\alpha_1^T ,

    which equals :math:`a_{i0} = s_i\, n k_T t_{i0}` (:math:`s_1 = +1, s_2 = -1`) with
    :math:`t_{i0}` built from :math:`[D_{12}]_2`, and satisfies the mass-average constraint
    :math:`n_1\sqrt{m_1}a_{10} + n_2\sqrt{m_2}a_{20} = 0`. Independent of :math:`T`.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-] (the result does not depend on it).

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`\bar a_{i0} = a_{i0}/R_1` [-] (dimension of a length, like :math:`n t_{i0}`).

    Examples
    --------
    >>> a0 = thermal_diffusion_coefficients([0.01, 0.01], [1.0, 1.0], [1.0, 1.0], 1.0)
    >>> bool(np.all(np.abs(a0) < 1e-10))
    True

    References
    ----------
    KMO Eq. 24; Jenkins & Mancini (1989); docs/theory.md §3.5.
    """
    n, radii, masses, T = _as_state(n, radii, masses, T)
    _checked_packing(n, radii)
    yT = _sonine_unit_T(n, radii, masses)[3]
    alpha = np.stack([yT[..., 0], -(n[..., 0] / n[..., 1]) * yT[..., 0]], axis=-1)
    return -np.sqrt(2.0 / masses) * alpha  # (2T/m_i)^(1/2) alpha_i^T(T), alpha^T ~ T^(-1/2)


def diffusion_time_coefficients(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike, order: int = 2
) -> NDArray[np.float64]:
    r"""Diffusion coefficients :math:`t_{i0}` of Eqs. 8 and 24 (docs/theory.md §3.4).

    .. math::

        t_{i0} = \left(\frac{2m_i}{T}\right)^{1/2} \frac{n\, m_k D_{12}}{\rho\, n_i},
        \qquad k \ne i ,

    with :math:`D_{12} = [D_{12}]_2` by default (``order=2``, consistent with :math:`k_T`,
    docs/theory.md §3.4). With ``order=1`` it is the closed form
    :math:`t_{i0} = 3[m_k(m_i+m_k)]^{1/2}/(8\sqrt\pi\,\rho n_iR_{ik}^2g_{ik})`.
    Independent of :math:`T`; dimension of a length to the fourth.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-] (the result does not depend on it).
    order : {1, 2}
        Sonine order of :math:`D_{12}` (see :func:`binary_diffusivity`).

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`\bar t_{i0} = t_{i0}/R_1^4` [-].

    Examples
    --------
    >>> t0 = diffusion_time_coefficients([0.035810, 0.035810], [1.0, 1.0], [1.0, 0.5], 1.0)
    >>> [round(float(v), 2) for v in t0]
    [9.84, 13.91]

    References
    ----------
    KMO Eq. 8; Jenkins & Mancini (1989); docs/theory.md §3.4.
    """
    _check_order(order)
    n, radii, masses, T = _as_state(n, radii, masses, T)
    if order == 1:
        d12 = _d12_first(n, radii, masses, T, thermo.contact_values(n, radii))
    else:
        _checked_packing(n, radii)
        d12 = _d12_second(n, masses, T, _sonine_unit_T(n, radii, masses)[4])
    return _t0_from_d12(n, masses, T, d12)


def temperature_force_coefficients(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike
) -> NDArray[np.float64]:
    r"""Temperature coefficients :math:`A_i` of the diffusion force (Eq. 28; docs/theory.md §3.3).

    .. math::

        A_i = \frac{n_i}{n}\Bigl[1 + \frac{4\pi}{3}\sum_k n_kR_{ik}^3 g_{ik}
              \frac{m_i}{m_i+m_k}\Bigr],

    the temperature term of the revised-Enskog diffusion force (López de Haro, Cohen & Kincaid
    1983). The like term is the paper's :math:`(16\pi/3)n_iR_i^3g_{ii}`. Identity:
    :math:`A_1 + A_2 = p/(nT)`. Independent of :math:`T`.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-] (the result does not depend on it).

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`A_i` [-].

    Examples
    --------
    >>> A = temperature_force_coefficients([1e-9, 3e-9], [1.0, 0.5], [1.0, 0.125], 1.0)
    >>> [round(float(v), 6) for v in A]  # dilute: A_i -> x_i
    [0.25, 0.75]

    References
    ----------
    KMO Eq. 28; López de Haro, Cohen & Kincaid (1983); docs/theory.md §3.3.
    """
    n, radii, masses, T = _as_state(n, radii, masses, T)
    _checked_packing(n, radii)
    return _a_i(n, radii, masses)


def temperature_gradient_coefficients(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike, closure: str = "enskog"
) -> NDArray[np.float64]:
    r"""Coefficients :math:`B_i` of :math:`dT/dz` in Eq. 27 (docs/theory.md §3.6).

    .. math::

        B_i = \frac{n A_i}{n_i} + \frac{a_{i0}}{n_i t_{i0}}
            = \frac{n}{n_i}\left(A_i + s_i k_T\right),\qquad s_1 = +1,\ s_2 = -1 .

    With ``closure="none"`` (:math:`a_{i0} = 0`) this is :math:`B_i = nA_i/n_i`.
    Independent of :math:`T`.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-] (the result does not depend on it).
    closure : str
        Thermal-diffusion closure (:data:`theory.closures.CLOSURES`, see
        :func:`transport_coefficients`).

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`B_i` [-].

    Examples
    --------
    >>> B = temperature_gradient_coefficients([1e-9, 1e-9], [1.0, 1.0], [1.0, 0.5], 1.0)
    >>> round(float(B[0] - B[1]), 6)  # dilute: B1 - B2 = k_T/(x1 x2)
    0.276044

    References
    ----------
    KMO Eqs. 27, 29-30; docs/theory.md §3.6.
    """
    return transport_coefficients(n, radii, masses, T, closure=closure).B


def zero_gravity_alpha12(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike, closure: str = "enskog"
) -> NDArray[np.float64]:
    r"""Zero-gravity thermal-diffusion factor :math:`\alpha_{12}` (docs/theory.md §3.7).

    :math:`\alpha_{12} \equiv -d\ln(n_1/n_2)/d\ln T` at zero flux from the two Eq. 27
    equations without gravity:

    .. math::

        \alpha_{12} = T\,\frac{(\mu_{22}B_1 - \mu_{12}B_2)/n_1 - (\mu_{11}B_2 - \mu_{21}B_1)/n_2}
                              {\mu_{11}\mu_{22} - \mu_{12}\mu_{21}} ,

    with :math:`\mu_{ik}` from :func:`theory.thermo.chemical_potential_jacobian`. It reduces to
    :math:`B_1 - B_2` for equal sizes and to :math:`k_T/(x_1x_2)` for a dilute gas.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-] (the result does not depend on it).
    closure : str
        Thermal-diffusion closure (:data:`theory.closures.CLOSURES`, see
        :func:`transport_coefficients`).

    Returns
    -------
    numpy.ndarray, shape (...)
        :math:`\alpha_{12}` [-].

    Examples
    --------
    >>> a12 = zero_gravity_alpha12([1e-9, 1e-9], [1.0, 1.0], [1.0, 0.5], 1.0)
    >>> round(float(a12), 6)
    0.276044

    References
    ----------
    KMO Eq. 27; docs/theory.md §3.7.
    """
    tc = transport_coefficients(n, radii, masses, T, closure=closure)
    n, radii, masses, T = _as_state(n, radii, masses, T)
    jac = thermo.chemical_potential_jacobian(n, radii, T)
    return _alpha12(n, jac, tc.B, T)


@dataclass(frozen=True)
class TransportCoefficients:
    r"""First-Sonine revised-Enskog coefficients at a set of states (docs/theory.md §3).

    Attributes
    ----------
    D12 : numpy.ndarray, shape (...)
        Binary diffusivity :math:`[D_{12}]_2` [-] (:func:`binary_diffusivity`, ``order=2``).
    t0 : numpy.ndarray, shape (..., 2)
        :math:`t_{i0}` from :math:`[D_{12}]_2` [-] (:func:`diffusion_time_coefficients`).
    a0 : numpy.ndarray, shape (..., 2)
        :math:`a_{i0} = s_i\,nk_Tt_{i0}` [-] (:func:`thermal_diffusion_coefficients` for
        ``closure="enskog"``; zero for ``"none"``).
    kT : numpy.ndarray, shape (...)
        Thermal-diffusion ratio [-] of the closure (:func:`thermal_diffusion_ratio` for
        ``"enskog"``; zero for ``"none"``).
    A : numpy.ndarray, shape (..., 2)
        :math:`A_i` [-] (:func:`temperature_force_coefficients`).
    B : numpy.ndarray, shape (..., 2)
        :math:`B_i = (n/n_i)(A_i + s_ik_T)` [-] (:func:`temperature_gradient_coefficients`).
    closure : str
        The thermal-diffusion closure used (:data:`theory.closures.CLOSURES`).
    """

    D12: NDArray[np.float64]
    t0: NDArray[np.float64]
    a0: NDArray[np.float64]
    kT: NDArray[np.float64]
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    closure: str = "enskog"


def transport_coefficients(
    n: ArrayLike, radii: ArrayLike, masses: ArrayLike, T: ArrayLike, closure: str = "enskog"
) -> TransportCoefficients:
    r"""All first-Sonine transport coefficients of docs/theory.md §3 at once.

    One contact-value evaluation and one batched 3x3 solve give

    .. math::

        D_{12} = [D_{12}]_2,\quad t_{i0},\quad k_T = \alpha_1^T/\alpha_1^D,\quad
        a_{i0} = s_i\,n k_T t_{i0},\quad A_i,\quad B_i = \frac{n}{n_i}(A_i + s_ik_T),

    as documented in the single-quantity functions of this module.

    Parameters
    ----------
    n : array_like, shape (..., 2)
        Number densities [-], both positive.
    radii : array_like, shape (2,)
        Radii [-].
    masses : array_like, shape (2,)
        Masses [-].
    T : array_like
        Granular temperature [-], broadcastable to ``n.shape[:-1]``.
    closure : str
        Thermal-diffusion closure: a name of :data:`theory.closures.CLOSURES` with a kernel
        code. ``"enskog"`` (default) is the first-approximation RET closure of docs/theory.md
        §3.5; ``"none"`` the lowest-order Jenkins-Mancini truncation :math:`k_T = 0`, so
        :math:`B_i = nA_i/n_i`. A closure sets :math:`k_T` only: ``D12``, ``t0`` and ``A`` are
        the same for all, and :math:`a_{i0} = s_i\,nk_Tt_{i0}` (for ``"enskog"`` from the Sonine
        thermal solution, equal to round-off).

    Returns
    -------
    TransportCoefficients

    Raises
    ------
    ValueError
        For an unknown ``closure`` or a non-physical state.

    Examples
    --------
    >>> tc = transport_coefficients([0.035810, 0.035810], [1.0, 1.0], [1.0, 0.5], 1.0)
    >>> round(float(tc.kT), 4), [round(float(b), 3) for b in tc.B]
    (0.1853, [4.84, 3.108])

    References
    ----------
    KMO Eqs. 24-30; Jenkins & Mancini (1989); docs/theory.md §3.2-3.6.
    """
    code = _check_closure(closure)
    n, radii, masses, T = _as_state(n, radii, masses, T)
    _checked_packing(n, radii)
    _, _, _, yT, yD, _ = _sonine_unit_T(n, radii, masses)
    d12 = _d12_second(n, masses, T, yD)
    t0 = _t0_from_d12(n, masses, T, d12)
    A = _a_i(n, radii, masses)
    B, kT = _b_i(n, radii, masses, code)
    if code == K.CLOSURE_ENSKOG:
        # the Sonine thermal solution itself, which equals s_i n k_T t_i0 to round-off
        alpha = np.stack([yT[..., 0], -(n[..., 0] / n[..., 1]) * yT[..., 0]], axis=-1)
        a0 = -np.sqrt(2.0 / masses) * alpha
    else:
        a0 = np.array([1.0, -1.0]) * (n.sum(axis=-1) * kT)[..., None] * t0
    return TransportCoefficients(D12=d12, t0=t0, a0=a0, kT=kT, A=A, B=B, closure=closure)
