r"""Compiled kernels of the theory: BMCSL thermodynamics and first-Sonine RET transport.

This module is the one implementation of the equations of docs/theory.md §1 (the BMCSL
free-energy derivatives, contact values, excess chemical potentials and their Jacobian) and
§3.3-3.6 (the collision brackets, the 3x3 Sonine system, :math:`k_T`, :math:`D_{12}`,
:math:`t_{i0}`, :math:`a_{i0}`, :math:`A_i`, :math:`B_i`) for one state at a time, as numba
functions over plain floats. The public, validated and vectorised API is in
:mod:`theory.thermo` and :mod:`theory.transport`, which call the ``*_many`` loops below; the
equilibrium ODE of :mod:`theory.equilibrium` calls the scalar kernels directly from its
compiled right-hand side. Nothing here validates its input: the callers do.

Conventions: species 1 and 2, radii ``r1, r2``, masses ``m1, m2``, number densities
``n1, n2`` (both positive where a transport quantity is asked for); every transport kernel
works at :math:`T = 1` (the coefficients other than :math:`D_{12} \propto T^{1/2}` do not
depend on T, docs/theory.md §3.5). The moments are
:math:`\xi_p = (4\pi/3)(n_1r_1^p + n_2r_2^p)` and :math:`x = \xi_3 = \nu`.

The function :math:`q(x) = \ln(1-x)/x^2 + 1/(x(1-x)^2) = \sum_k (k + 2 - 1/(k+2))x^k` and its
derivatives are evaluated from the power series (48 terms, truncation error below 1e-25) for
:math:`x < 0.2`, where the closed form loses digits to cancellation, and in closed form above.

References
----------
.. [MCSL] G. A. Mansoori, N. F. Carnahan, K. E. Starling, T. W. Leland, J. Chem. Phys. 54,
   1523 (1971), doi:10.1063/1.1675048.
.. [CC] S. Chapman, T. G. Cowling, *The Mathematical Theory of Non-Uniform Gases*, 3rd ed.
   (Cambridge University Press, 1970), §§8.5, 9.8, 16.
.. [LCK] M. López de Haro, E. G. D. Cohen, J. M. Kincaid, J. Chem. Phys. 78, 2746 (1983),
   doi:10.1063/1.444985.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

FOUR_PI_3 = 4.0 * math.pi / 3.0

_NQ = 48
_QC = np.array([k + 2.0 - 1.0 / (k + 2.0) for k in range(_NQ)])

#: Names of the eight unlike-pair brackets of one ordered pair (i, j), docs/theory.md §3.5.
PAIR_BRACKETS = ("b00s", "b00c", "b01s", "b01c", "b10s", "b10c", "b11s", "b11c")

#: Kernel codes of the thermal-diffusion closures (the ``closure`` argument of the kernels);
#: the names, labels and what each closure needs are in :data:`theory.closures.CLOSURES`.
CLOSURE_NONE = 0
CLOSURE_ENSKOG = 1


# ---------------------------------------------------------------------------------------------
# BMCSL thermodynamics (docs/theory.md §1.2, §1.4)
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def q_derivatives(x: float) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """q(x), q'(x), q''(x) of the module docstring, for 0 <= x < 1."""
    if x < 0.2:
        q = 0.0
        q1 = 0.0
        q2 = 0.0
        for k in range(_NQ - 1, -1, -1):
            q = q * x + _QC[k]
        for k in range(_NQ - 1, 0, -1):
            q1 = q1 * x + k * _QC[k]
        for k in range(_NQ - 1, 1, -1):
            q2 = q2 * x + k * (k - 1) * _QC[k]
        return q, q1, q2
    lg = math.log1p(-x)
    w = 1.0 - x
    q = lg / x**2 + 1.0 / (x * w**2)
    q1 = -2.0 * lg / x**3 - 1.0 / (x**2 * w) - 1.0 / (x**2 * w**2) + 2.0 / (x * w**3)
    q2 = (
        6.0 * lg / x**4
        + 4.0 / (x**3 * w)
        - 1.0 / (x**2 * w**2)
        + 2.0 / (x**3 * w**2)
        - 4.0 / (x**2 * w**3)
        + 6.0 / (x * w**4)
    )
    return q, q1, q2


@njit(cache=True)
def moments(
    n1: float, n2: float, r1: float, r2: float
) -> tuple[float, float, float, float]:  # pragma: no cover - compiled
    """xi_0 .. xi_3 (xi_3 = nu)."""
    x0 = FOUR_PI_3 * (n1 + n2)
    x1 = FOUR_PI_3 * (n1 * r1 + n2 * r2)
    x2 = FOUR_PI_3 * (n1 * r1**2 + n2 * r2**2)
    x = FOUR_PI_3 * (n1 * r1**3 + n2 * r2**3)
    return x0, x1, x2, x


@njit(cache=True)
def contact_values(
    n1: float, n2: float, r1: float, r2: float
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """BMCSL g_11, g_12, g_22 (KMO Eq. 7 with the (1 - nu)^3 denominator)."""
    x2 = FOUR_PI_3 * (n1 * r1**2 + n2 * r2**2)
    w = 1.0 - FOUR_PI_3 * (n1 * r1**3 + n2 * r2**3)
    red11, red12, red22 = 0.5 * r1, r1 * r2 / (r1 + r2), 0.5 * r2  # R_i R_k / (R_i + R_k)
    g11 = 1.0 / w + 3.0 * red11 * x2 / w**2 + 2.0 * red11**2 * x2**2 / w**3
    g12 = 1.0 / w + 3.0 * red12 * x2 / w**2 + 2.0 * red12**2 * x2**2 / w**3
    g22 = 1.0 / w + 3.0 * red22 * x2 / w**2 + 2.0 * red22**2 * x2**2 / w**3
    return g11, g12, g22


@njit(cache=True)
def excess_mu_over_T(
    n1: float, n2: float, r1: float, r2: float
) -> tuple[float, float]:  # pragma: no cover - compiled
    """mu_i^E / T = sum_p R_i^p Phi_p for both species."""
    x0, x1, x2, x = moments(n1, n2, r1, r2)
    w = 1.0 - x
    q, q1, _ = q_derivatives(x)
    p0 = -math.log1p(-x)
    p1 = 3.0 * x2 / w
    p2 = 3.0 * x1 / w + 3.0 * x2**2 * q
    p3 = x0 / w + 3.0 * x1 * x2 / w**2 + x2**3 * q1
    mu1 = p0 + r1 * p1 + r1**2 * p2 + r1**3 * p3
    mu2 = p0 + r2 * p1 + r2**2 * p2 + r2**3 * p3
    return mu1, mu2


@njit(cache=True)
def jacobian_excess(
    n1: float, n2: float, r1: float, r2: float
) -> tuple[float, float, float, float]:  # pragma: no cover - compiled
    """(4 pi/3) sum_pq R_i^p R_k^q Phi_pq for (i, k) = 11, 12, 22, and nu.

    This is mu_ik / T - delta_ik / n_i; for nu >= 1 it returns NaNs (and nu).
    """
    x0, x1, x2, x = moments(n1, n2, r1, r2)
    if not x < 1.0:
        return math.nan, math.nan, math.nan, x
    w = 1.0 - x
    q, q1, q2 = q_derivatives(x)
    p03 = 1.0 / w
    p12 = 3.0 / w
    p13 = 3.0 * x2 / w**2
    p22 = 6.0 * x2 * q
    p23 = 3.0 * x1 / w**2 + 3.0 * x2**2 * q1
    p33 = x0 / w**2 + 6.0 * x1 * x2 / w**3 + x2**3 * q2

    def quad(a: float, b: float) -> float:
        # sum_pq a^p b^q Phi_pq over the non-zero Phi_pq
        return (
            p03 * (b**3 + a**3)
            + p12 * (a * b**2 + a**2 * b)
            + p13 * (a * b**3 + a**3 * b)
            + p22 * a**2 * b**2
            + p23 * (a**2 * b**3 + a**3 * b**2)
            + p33 * a**3 * b**3
        )

    return FOUR_PI_3 * quad(r1, r1), FOUR_PI_3 * quad(r1, r2), FOUR_PI_3 * quad(r2, r2), x


@njit(cache=True)
def log_jacobian(
    n1: float, n2: float, r1: float, r2: float
) -> tuple[float, float, float, float, float]:  # pragma: no cover - compiled
    """A_ik = (mu_ik / T) n_k (which is delta_ik + O(nu)) and nu, for one state."""
    j11, j12, j22, x = jacobian_excess(n1, n2, r1, r2)
    return 1.0 + j11 * n1, j12 * n2, j12 * n1, 1.0 + j22 * n2, x


@njit(cache=True)
def dlogn_dz(
    y1: float, y2: float, r1: float, r2: float, h1: float, h2: float
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """Solve sum_k A_ik dy_k/dz = -h_i for dy/dz, y = ln n (Cramer's rule, KMO Eqs. 29-30).

    Also returns nu; NaN gradients where nu >= 1.
    """
    a11, a12, a21, a22, nu = log_jacobian(math.exp(y1), math.exp(y2), r1, r2)
    det = a11 * a22 - a12 * a21
    return (h2 * a12 - h1 * a22) / det, (h1 * a21 - h2 * a11) / det, nu


# ---------------------------------------------------------------------------------------------
# first-Sonine revised-Enskog transport (docs/theory.md §3.3-3.6), T = 1
# ---------------------------------------------------------------------------------------------
def pair_brackets(mi: float, mj: float) -> NDArray[np.float64]:
    """The eight unlike-pair brackets of the ordered pair (i, j) at T = 1, in the order of
    :data:`PAIR_BRACKETS` (docs/theory.md §3.5)."""
    c = math.sqrt(2.0 * math.pi)
    m0 = mi + mj
    return np.array(
        [
            -(8.0 / 3.0) * c * math.sqrt(mj / (mi * m0)),  # b00s
            (8.0 / 3.0) * c * math.sqrt(mi / (mj * m0)),  # b00c
            -(4.0 / 3.0) * c * mj**1.5 * mi**-0.5 * m0**-1.5,  # b01s
            (4.0 / 3.0) * c * mi**1.5 * mj**-0.5 * m0**-1.5,  # b01c
            -(4.0 / 3.0) * c * mj**1.5 * mi**-1.5 * m0**-1.5,  # b10s
            (4.0 / 3.0) * c * mj**0.5 * mi**-0.5 * m0**-1.5,  # b10c
            -(2.0 / 3.0) * c * mj**0.5 * (30 * mi**2 + 16 * mi * mj + 13 * mj**2)
            * mi**-1.5 * m0**-2.5,  # b11s
            18.0 * c * math.sqrt(mi * mj) * m0**-2.5,  # b11c
        ]
    )  # fmt: skip


def bracket_constants(m1: float, m2: float) -> NDArray[np.float64]:
    """All brackets the kernels need, shape (18,): pair (1, 2) [0:8], pair (2, 1) [8:16], and
    the like-pair b11L of species 1 and 2 [16], [17] (docs/theory.md §3.5)."""
    like = [-(16.0 / 3.0) * math.sqrt(math.pi) * m**-1.5 for m in (m1, m2)]
    return np.concatenate([pair_brackets(m1, m2), pair_brackets(m2, m1), np.array(like)])


@njit(cache=True)
def sonine_system(
    n1: float, n2: float, r1: float, r2: float, m1: float, m2: float, b: NDArray
) -> tuple[NDArray, NDArray, NDArray]:  # pragma: no cover - compiled
    """The 3x3 matrix L and the right-hand sides r_T, r_D at T = 1 (docs/theory.md §3.5).

    Unknowns (alpha_1, beta_1, beta_2), alpha_2 = -(n1/n2) alpha_1; rows: the alpha-row and
    the beta-rows of species 1 and 2.
    """
    g11, g12, g22 = contact_values(n1, n2, r1, r2)
    e12 = (r1 + r2) ** 2 * n1 * n2 * g12  # E_ij = R_ij^2 n_i n_j g_ij
    e11 = 4.0 * r1**2 * n1 * n1 * g11
    e22 = 4.0 * r2**2 * n2 * n2 * g22
    x = n1 / n2
    L = np.empty((3, 3))
    L[0, 0] = e12 * (b[0] - x * b[1])
    L[0, 1] = e12 * b[2]
    L[0, 2] = e12 * b[3]
    L[1, 0] = e12 * (b[4] - x * b[5])
    L[1, 1] = e12 * b[6] + e11 * b[16]
    L[1, 2] = e12 * b[7]
    L[2, 0] = e12 * (b[13] - x * b[12])
    L[2, 1] = e12 * b[15]
    L[2, 2] = e12 * b[14] + e22 * b[17]
    s11, s12, s22 = 8.0 * r1**3, (r1 + r2) ** 3, 8.0 * r2**3  # R_ik^3
    M12, M21 = m1 / (m1 + m2), m2 / (m1 + m2)  # M_ik = m_i / (m_i + m_k); M_ii = 1/2
    # K_i = 1 + (8 pi/5) sum_j n_j R_ij^3 g_ij M_ij M_ji
    K1 = 1.0 + (8.0 * math.pi / 5.0) * (n1 * s11 * g11 * 0.25 + n2 * s12 * g12 * M12 * M21)
    K2 = 1.0 + (8.0 * math.pi / 5.0) * (n1 * s12 * g12 * M21 * M12 + n2 * s22 * g22 * 0.25)
    rT = np.zeros(3)
    rT[1] = 2.5 * n1 / m1 * K1
    rT[2] = 2.5 * n2 / m2 * K2
    rD = np.zeros(3)
    rD[0] = n1 + n2
    return L, rT, rD


@njit(cache=True)
def _det3(L: NDArray, col: int, r: NDArray) -> float:  # pragma: no cover - compiled
    """det of L with column ``col`` replaced by r (col = -1: det L itself)."""
    a = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            a[i, j] = r[i] if j == col else L[i, j]
    return (
        a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
        - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
        + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0])
    )


@njit(cache=True)
def thermal_diffusion_ratio(L: NDArray, rT: NDArray, n: float) -> float:  # pragma: no cover
    """k_T = alpha_1^T / alpha_1^D by Cramer's rule; det L and the alpha-column cancel.

    alpha_1^D = n det(minor_00) / det L because r_D = (n, 0, 0).
    """
    num = -rT[1] * (L[0, 1] * L[2, 2] - L[0, 2] * L[2, 1]) + rT[2] * (
        L[0, 1] * L[1, 2] - L[0, 2] * L[1, 1]
    )
    return num / (n * (L[1, 1] * L[2, 2] - L[1, 2] * L[2, 1]))


@njit(cache=True)
def sonine_solutions(
    L: NDArray, rT: NDArray, rD: NDArray
) -> tuple[NDArray, NDArray]:  # pragma: no cover - compiled
    """y^T = L^-1 r_T and y^D = L^-1 r_D (Cramer's rule), each (alpha_1, beta_1, beta_2)."""
    det = _det3(L, -1, rT)
    yT = np.empty(3)
    yD = np.empty(3)
    for j in range(3):
        yT[j] = _det3(L, j, rT) / det
        yD[j] = _det3(L, j, rD) / det
    return yT, yD


@njit(cache=True)
def force_coefficients(
    n1: float, n2: float, r1: float, r2: float, m1: float, m2: float
) -> tuple[float, float]:  # pragma: no cover - compiled
    """n A_i / n_i = 1 + (4 pi/3) sum_k n_k R_ik^3 g_ik M_ik (KMO Eq. 28), i = 1, 2."""
    g11, g12, g22 = contact_values(n1, n2, r1, r2)
    s11, s12, s22 = 8.0 * r1**3, (r1 + r2) ** 3, 8.0 * r2**3
    M12, M21 = m1 / (m1 + m2), m2 / (m1 + m2)
    B1 = 1.0 + FOUR_PI_3 * (n1 * s11 * g11 * 0.5 + n2 * s12 * g12 * M12)
    B2 = 1.0 + FOUR_PI_3 * (n1 * s12 * g12 * M21 + n2 * s22 * g22 * 0.5)
    return B1, B2


@njit(cache=True)
def closure_thermal_diffusion_ratio(
    n1: float, n2: float, r1: float, r2: float, m1: float, m2: float, b: NDArray, closure: int
) -> float:  # pragma: no cover - compiled
    """k_T of the closure with kernel code ``closure`` (``CLOSURE_*``) at one state, T = 1.

    The one place where the closures differ (NaN for a code without a branch; callers validate
    the code against :data:`theory.closures.CLOSURES`).
    """
    if closure == CLOSURE_NONE:  # lowest-order Jenkins-Mancini truncation
        return 0.0
    if closure == CLOSURE_ENSKOG:  # first-approximation RET k_T, docs/theory.md §3.5
        L, rT, _ = sonine_system(n1, n2, r1, r2, m1, m2, b)
        return thermal_diffusion_ratio(L, rT, n1 + n2)
    return math.nan


@njit(cache=True)
def temperature_coefficients_kT(
    n1: float, n2: float, r1: float, r2: float, m1: float, m2: float, b: NDArray, closure: int
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """B_1, B_2 of :func:`temperature_coefficients` and the k_T they contain."""
    B1, B2 = force_coefficients(n1, n2, r1, r2, m1, m2)
    ntot = n1 + n2
    kT = closure_thermal_diffusion_ratio(n1, n2, r1, r2, m1, m2, b, closure)
    return B1 + ntot * kT / n1, B2 - ntot * kT / n2, kT


@njit(cache=True)
def temperature_coefficients(
    n1: float, n2: float, r1: float, r2: float, m1: float, m2: float, b: NDArray, closure: int
) -> tuple[float, float]:  # pragma: no cover - compiled
    """B_i = (n/n_i)(A_i + s_i k_T), s = (+1, -1), KMO Eq. 27, k_T of the closure code."""
    B1, B2, _ = temperature_coefficients_kT(n1, n2, r1, r2, m1, m2, b, closure)
    return B1, B2


# ---------------------------------------------------------------------------------------------
# the equilibrium ODE (KMO Eq. 27 in ln n) for a polynomial T(z)
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def polynomial_and_slope(coef: NDArray, z: float) -> tuple[float, float]:  # pragma: no cover
    """T(z) = sum_k coef[k] z^k and dT/dz (Horner), for the compiled chute right-hand sides."""
    T = 0.0
    dT = 0.0
    for k in range(coef.size - 1, -1, -1):
        dT = dT * z + T
        T = T * z + coef[k]
    return T, dT


@njit(cache=True)
def chute_rhs_polynomial(
    z: float,
    y: NDArray,
    coef: NDArray,
    r1: float,
    r2: float,
    m1: float,
    m2: float,
    b: NDArray,
    closure: int,
    g1: float,
    g2: float,
    tdiff: bool,
) -> NDArray:  # pragma: no cover - compiled
    """Right-hand side of Eq. 27 in ln n for T(z) = sum_k coef[k] z^k, all compiled."""
    T, dT = polynomial_and_slope(coef, z)
    h1, h2 = g1, g2
    if tdiff and dT != 0.0:
        b1, b2 = temperature_coefficients(
            math.exp(y[0]), math.exp(y[1]), r1, r2, m1, m2, b, closure
        )
        h1 += b1 * dT
        h2 += b2 * dT
    out = np.empty(2)
    out[0], out[1], _ = dlogn_dz(y[0], y[1], r1, r2, h1 / T, h2 / T)
    return out


# ---------------------------------------------------------------------------------------------
# loops over many states, for the vectorised NumPy API (n: C-contiguous (N, 2) float64)
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def moments_many(n: NDArray, r1: float, r2: float) -> NDArray:  # pragma: no cover
    """(N, 4): xi_0 .. xi_3 per state."""
    out = np.empty((n.shape[0], 4))
    for s in range(n.shape[0]):
        out[s, 0], out[s, 1], out[s, 2], out[s, 3] = moments(n[s, 0], n[s, 1], r1, r2)
    return out


@njit(cache=True)
def contact_values_many(n: NDArray, r1: float, r2: float) -> NDArray:  # pragma: no cover
    """(N, 3): g_11, g_12, g_22 per state."""
    out = np.empty((n.shape[0], 3))
    for s in range(n.shape[0]):
        out[s, 0], out[s, 1], out[s, 2] = contact_values(n[s, 0], n[s, 1], r1, r2)
    return out


@njit(cache=True)
def excess_mu_many(n: NDArray, r1: float, r2: float) -> NDArray:  # pragma: no cover
    """(N, 2): mu_i^E / T per state."""
    out = np.empty((n.shape[0], 2))
    for s in range(n.shape[0]):
        out[s, 0], out[s, 1] = excess_mu_over_T(n[s, 0], n[s, 1], r1, r2)
    return out


@njit(cache=True)
def jacobian_excess_many(n: NDArray, r1: float, r2: float) -> NDArray:  # pragma: no cover
    """(N, 3): the excess parts of mu_11/T, mu_12/T, mu_22/T per state."""
    out = np.empty((n.shape[0], 3))
    for s in range(n.shape[0]):
        out[s, 0], out[s, 1], out[s, 2], _ = jacobian_excess(n[s, 0], n[s, 1], r1, r2)
    return out


@njit(cache=True)
def sonine_many(
    n: NDArray, r1: float, r2: float, m1: float, m2: float, b: NDArray
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray, NDArray]:  # pragma: no cover
    """Per state at T = 1: L (N, 3, 3), r_T, r_D, y^T, y^D (N, 3) and k_T (N,)."""
    N = n.shape[0]
    Ls = np.empty((N, 3, 3))
    rTs = np.empty((N, 3))
    rDs = np.empty((N, 3))
    yTs = np.empty((N, 3))
    yDs = np.empty((N, 3))
    kTs = np.empty(N)
    for s in range(N):
        L, rT, rD = sonine_system(n[s, 0], n[s, 1], r1, r2, m1, m2, b)
        yT, yD = sonine_solutions(L, rT, rD)
        Ls[s] = L
        rTs[s] = rT
        rDs[s] = rD
        yTs[s] = yT
        yDs[s] = yD
        kTs[s] = thermal_diffusion_ratio(L, rT, n[s, 0] + n[s, 1])
    return Ls, rTs, rDs, yTs, yDs, kTs


@njit(cache=True)
def force_coefficients_many(
    n: NDArray, r1: float, r2: float, m1: float, m2: float
) -> NDArray:  # pragma: no cover
    """(N, 2): n A_i / n_i per state."""
    out = np.empty((n.shape[0], 2))
    for s in range(n.shape[0]):
        out[s, 0], out[s, 1] = force_coefficients(n[s, 0], n[s, 1], r1, r2, m1, m2)
    return out


@njit(cache=True)
def temperature_coefficients_many(
    n: NDArray, r1: float, r2: float, m1: float, m2: float, b: NDArray, closure: int
) -> NDArray:  # pragma: no cover
    """(N, 3): B_1, B_2 (:func:`temperature_coefficients`) and k_T of the closure per state."""
    out = np.empty((n.shape[0], 3))
    for s in range(n.shape[0]):
        out[s, 0], out[s, 1], out[s, 2] = temperature_coefficients_kT(
            n[s, 0], n[s, 1], r1, r2, m1, m2, b, closure
        )
    return out
