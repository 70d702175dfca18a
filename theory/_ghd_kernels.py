r"""Compiled kernels of the Garzó-Hrenya-Dufty (GHD) closure for binary inelastic hard spheres.

One implementation of docs/theory.md §12 for one state at a time, as numba functions over
plain floats; the validated NumPy API is :mod:`theory.ghd`, and the chute equilibrium of
:mod:`theory.equilibrium` calls :func:`chute_rhs_ghd` from its compiled right-hand side.
Nothing here validates its input.

Conventions: species 1 and 2 with radii ``r1, r2`` (contact distance
:math:`\sigma_{ij} = R_i + R_j`), masses ``m1, m2``, number densities ``n1, n2 > 0``,
restitution of the pairs ``a11, a12, a22``, mixture temperature ``T``
(:math:`nT = n_1T_1 + n_2T_2`). The zeroth-order (homogeneous cooling state, HCS) velocity
distributions are Maxwellians at the partial temperatures :math:`T_i = \gamma_i T` (the
leading Sonine approximation), and the Navier-Stokes mass fluxes are in the first Sonine
approximation:

.. math::

    \mathbf j_i = -\sum_l \frac{m_i m_l}{\rho} D_{il}\,\nabla n_l
                  - \frac{\rho\,D_i^T}{T}\,\nabla T
                  - \sum_l D^F_{il}\,\mathbf F_l ,

where the force term vanishes for gravity (:math:`\mathbf F_l = m_l\mathbf g`).
Pair contact values :math:`\chi_{ij}` are BMCSL (:func:`theory._kernels.contact_values`) and the
excess chemical potentials those of :func:`theory._kernels.jacobian_excess` (the revised Enskog
theory). The partial derivatives at constant T with respect to :math:`n_j` of the HCS
quantities (:math:`T_l`, :math:`\zeta^{(0)}`, :math:`p`) follow from the implicit function
theorem on the HCS condition, with five-point central differences (step ``_H``) of smooth
functions for the partials.

References
----------
.. [GD99] V. Garzó, J. W. Dufty, "Homogeneous cooling state for a granular mixture",
   Phys. Rev. E 60, 5706 (1999), doi:10.1103/PhysRevE.60.5706.
.. [GHD07] V. Garzó, C. M. Hrenya, J. W. Dufty, "Enskog theory for polydisperse granular
   mixtures. I. Navier-Stokes order transport" and "II. Sonine polynomial approximation",
   Phys. Rev. E 76, 031303 and 031304 (2007), doi:10.1103/PhysRevE.76.031303,
   doi:10.1103/PhysRevE.76.031304.
.. [MHG] J. A. Murray, V. Garzó, C. M. Hrenya, "Enskog theory for polydisperse granular
   mixtures. III. Comparison of dense and dilute transport coefficients and equations of
   state for a binary mixture", Powder Technol. 220, 24 (2012), arXiv:1009.0208 (the corrected
   binary expressions, in particular of the chemical-potential terms :math:`I_{ilj}`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from theory import _kernels as K

SQRT_PI = math.sqrt(math.pi)
FOUR_PI_3 = 4.0 * math.pi / 3.0
TWO_PI_3 = 2.0 * math.pi / 3.0

#: Step of the five-point central differences, relative to the total number density (in n_j)
#: and to T1/T2 (in the ratio): truncation O(h^4) ~ 1e-12, round-off ~ 1e-13.
_H = 1e-3

#: Names of the values :func:`coefficients` returns, in order.
COEFFICIENTS = (
    "T1", "T2", "zeta0", "p", "dp_dn1", "dp_dn2", "DT1", "DT2", "D11", "D12", "D21", "D22"
)  # fmt: skip


@njit(cache=True)
def _zeta_pair(
    nj: float,
    sij: float,
    chi: float,
    mui: float,
    a: float,
    Ti: float,
    Tj: float,
    mi: float,
    mj: float,
) -> float:  # pragma: no cover - compiled
    """Contribution of collisions with species j to the cooling rate zeta_i of species i.

    zeta_ij = (8/3) sqrt(2 pi) n_j sigma_ij^2 chi_ij mu_ji (1 + a) (T_i/m_i + T_j/m_j)^(1/2)
              [1 - (mu_ji/2)(1 + a)(1 + m_i T_j/(m_j T_i))],   mu_ji = m_j/(m_i + m_j)
    (GD99 Eq. 2.17 for d = 3, Maxwellians at T_i and T_j); ``mui`` is mu_ji.
    """
    s = math.sqrt(Ti / mi + Tj / mj)
    return (
        8.0
        / 3.0
        * math.sqrt(2.0 * math.pi)
        * nj
        * sij**2
        * chi
        * mui
        * (1.0 + a)
        * s
        * (1.0 - 0.5 * mui * (1.0 + a) * (1.0 + mi * Tj / (mj * Ti)))
    )


@njit(cache=True)
def cooling_rates(
    n1: float,
    n2: float,
    r1: float,
    r2: float,
    m1: float,
    m2: float,
    a11: float,
    a12: float,
    a22: float,
    T1: float,
    T2: float,
) -> tuple[float, float]:  # pragma: no cover - compiled
    """Partial cooling rates (zeta_1, zeta_2) for Maxwellians at T1, T2 (dT_i/dt = -zeta_i T_i)."""  # noqa: E501
    g11, g12, g22 = K.contact_values(n1, n2, r1, r2)
    mu21 = m2 / (m1 + m2)
    mu12 = m1 / (m1 + m2)
    z1 = _zeta_pair(n1, 2 * r1, g11, 0.5, a11, T1, T1, m1, m1) + _zeta_pair(
        n2, r1 + r2, g12, mu21, a12, T1, T2, m1, m2
    )
    z2 = _zeta_pair(n2, 2 * r2, g22, 0.5, a22, T2, T2, m2, m2) + _zeta_pair(
        n1, r1 + r2, g12, mu12, a12, T2, T1, m2, m1
    )
    return z1, z2


@njit(cache=True)
def hcs_ratio(
    n1: float,
    n2: float,
    r1: float,
    r2: float,
    m1: float,
    m2: float,
    a11: float,
    a12: float,
    a22: float,
) -> float:  # pragma: no cover - compiled
    """T1/T2 of the HCS: the root of zeta_1 = zeta_2 (GD99), in u = ln(T1/T2).

    zeta_1 - zeta_2 at T2 = 1 runs from -inf (T1 -> 0) to +inf (T1 -> inf); the root is
    unique. A bracket grown from u = 0 is closed by the Illinois (modified regula falsi)
    method to |du| < 1e-14. Returns 1 exactly when every restitution is 1 (equipartition).
    """
    if a11 == 1.0 and a12 == 1.0 and a22 == 1.0:
        return 1.0

    def f(u: float) -> float:
        z1, z2 = cooling_rates(n1, n2, r1, r2, m1, m2, a11, a12, a22, math.exp(u), 1.0)
        return z1 - z2

    lo, hi = -0.25, 0.25
    flo, fhi = f(lo), f(hi)
    while flo > 0.0 and lo > -40.0:
        hi, fhi = lo, flo
        lo = 2.0 * lo
        flo = f(lo)
    while fhi < 0.0 and hi < 40.0:
        lo, flo = hi, fhi
        hi = 2.0 * hi
        fhi = f(hi)
    side = 0
    for _ in range(200):
        u = (lo * fhi - hi * flo) / (fhi - flo)
        if not lo < u < hi:
            u = 0.5 * (lo + hi)
        fu = f(u)
        if fu == 0.0:
            return math.exp(u)
        if fu > 0.0:
            hi, fhi = u, fu
            if side == 1:
                flo *= 0.5
            side = 1
        else:
            lo, flo = u, fu
            if side == -1:
                fhi *= 0.5
            side = -1
        if hi - lo < 1e-14:
            break
    return math.exp(0.5 * (lo + hi)) if hi - lo < 1e-14 else math.exp(u)


@njit(cache=True)
def state_at_ratio(
    n1: float,
    n2: float,
    r1: float,
    r2: float,
    m1: float,
    m2: float,
    a11: float,
    a12: float,
    a22: float,
    T: float,
    r: float,
) -> tuple[float, float, float, float]:  # pragma: no cover - compiled
    """(T1, T2, zeta_1, p) at mixture temperature T and temperature ratio T1/T2 = r.

    The partial temperatures follow from n T = n1 T1 + n2 T2; the pressure is GHD07-I's
    p = n T + (2 pi/3) sum_ij mu_ji (1 + a_ij) sigma_ij^3 chi_ij n_i n_j T_i. Smooth in
    (n1, n2, r), also through n_j = 0 (the central differences of :func:`coefficients` use
    that).
    """
    n = n1 + n2
    T2 = n * T / (n1 * r + n2)
    T1 = r * T2
    z1, _ = cooling_rates(n1, n2, r1, r2, m1, m2, a11, a12, a22, T1, T2)
    g11, g12, g22 = K.contact_values(n1, n2, r1, r2)
    s11, s12, s22 = 2 * r1, r1 + r2, 2 * r2
    mu12 = m1 / (m1 + m2)
    mu21 = m2 / (m1 + m2)
    pc = (
        0.5 * (1 + a11) * s11**3 * g11 * n1 * n1 * T1
        + mu21 * (1 + a12) * s12**3 * g12 * n1 * n2 * T1
        + mu12 * (1 + a12) * s12**3 * g12 * n2 * n1 * T2
        + 0.5 * (1 + a22) * s22**3 * g22 * n2 * n2 * T2
    )
    return T1, T2, z1, n * T + TWO_PI_3 * pc


@njit(cache=True)
def hcs_state(
    n1: float,
    n2: float,
    r1: float,
    r2: float,
    m1: float,
    m2: float,
    a11: float,
    a12: float,
    a22: float,
    T: float,
    tau: float,
) -> tuple[float, float, float, float]:  # pragma: no cover - compiled
    """(T1, T2, zeta0, p) at mixture temperature T (:func:`state_at_ratio`).

    ``tau`` > 0 imposes T1/T2 = tau; otherwise the HCS ratio (:func:`hcs_ratio`), where
    zeta0 = zeta_1 = zeta_2.
    """
    r = tau if tau > 0.0 else hcs_ratio(n1, n2, r1, r2, m1, m2, a11, a12, a22)
    return state_at_ratio(n1, n2, r1, r2, m1, m2, a11, a12, a22, T, r)


@njit(cache=True)
def _ratio_residual(
    n1: float,
    n2: float,
    r1: float,
    r2: float,
    m1: float,
    m2: float,
    a11: float,
    a12: float,
    a22: float,
    r: float,
) -> float:  # pragma: no cover - compiled
    """zeta_1 - zeta_2 at T1 = r, T2 = 1 (zero at the HCS ratio; smooth in n and r)."""
    z1, z2 = cooling_rates(n1, n2, r1, r2, m1, m2, a11, a12, a22, r, 1.0)
    return z1 - z2  # fmt: skip


@njit(cache=True)
def contact_value_derivatives(
    n1: float, n2: float, r1: float, r2: float
) -> NDArray:  # pragma: no cover - compiled
    """d chi_ik / d n_j of the BMCSL contact values, as an array [i, k, j] (species 0, 1)."""
    x2 = FOUR_PI_3 * (n1 * r1**2 + n2 * r2**2)
    w = 1.0 - FOUR_PI_3 * (n1 * r1**3 + n2 * r2**3)
    rad = (r1, r2)
    out = np.empty((2, 2, 2))
    for i in range(2):
        for k in range(2):
            red = rad[i] * rad[k] / (rad[i] + rad[k])
            d3 = 1.0 / w**2 + 6.0 * red * x2 / w**3 + 6.0 * red**2 * x2**2 / w**4
            d2 = 3.0 * red / w**2 + 4.0 * red**2 * x2 / w**3
            for j in range(2):
                out[i, k, j] = d3 * FOUR_PI_3 * rad[j] ** 3 + d2 * FOUR_PI_3 * rad[j] ** 2
    return out


@njit(cache=True)
def coefficients(
    n1: float,
    n2: float,
    r1: float,
    r2: float,
    m1: float,
    m2: float,
    a11: float,
    a12: float,
    a22: float,
    T: float,
    tau: float,
) -> NDArray:  # pragma: no cover - compiled
    """The values named in :data:`COEFFICIENTS` for one state (docs/theory.md §12.2-12.4).

    nu_ij (the first-Sonine diffusion collision frequencies, GHD07-II):
        nu_ii = (4 sqrt(pi)/3) sum_{j != i} n_j sigma_ij^2 chi_ij mu_ji (1 + a_ij) V_ij,
        nu_ij = -(4 sqrt(pi)/3) n_i sigma_ij^2 chi_ij mu_ij (1 + a_ij) V_ij,
        V_ij = (2 (T_i/m_i + T_j/m_j))^(1/2);
    thermal diffusion: sum_j (nu_ij - zeta0 delta_ij) D^T_j = b_i,
        b_i = -(p n_i m_i/rho^2)(1 - rho T_i/(m_i p))
              + (2 pi/3)(n_i/rho) sum_j n_j mu_ij chi_ij sigma_ij^3 T_j (1 + a_ij);
    mass diffusion: sum_l (nu_il - zeta0 delta_il/2)(m_l/m_i) D_lj = b_ij,
        b_ij = (rho^2/(m_i m_j)) (d zeta0/d n_j) D^T_i + (rho/(m_i m_j)) d(n_i T_i)/d n_j
               - (n_i/m_j) dp/d n_j + (2 pi/3)(rho n_i/m_j) S_ij,
        S_ij = sum_l chi_il sigma_il^3 mu_li (1 + a_il) [(T_i/m_i + T_l/m_l)
               (delta_jl + (n_l/chi_il) d chi_il/d n_j / 2 + I_ilj/2) + (n_l/m_l) d T_l/d n_j],
    with the binary I_ilj of MHG (I_iij = 0; for l != i,
        I_ilj = [(3/(2 pi))(d(mu_i^ex/T)/d n_j - (4 pi/3) chi_ij sigma_ij^3)
                 - n_i sigma_ii^3 d chi_ii/d n_j - n_l sigma_il^3 d chi_il/d n_j]
                / (chi_il sigma_il^3)).
    Mass conservation (sum_i m_i D_ij = 0, sum_i D^T_i = 0) closes both 2x2 systems from the
    equation of one species alone, which stays regular in the elastic limit (zeta0 -> 0, where
    the full systems become singular); the minority species' equation is used (no
    cancellation for a dilute species). The two equations agree to the differences' precision
    (tested), since sum_i m_i b_ij = 0.
    """
    out = np.empty(12)
    T1, T2, z0, p = hcs_state(n1, n2, r1, r2, m1, m2, a11, a12, a22, T, tau)
    nn = (n1, n2)
    rad = (r1, r2)
    mm = (m1, m2)
    Ti = (T1, T2)
    aa = ((a11, a12), (a12, a22))
    g11, g12, g22 = K.contact_values(n1, n2, r1, r2)
    chi = ((g11, g12), (g12, g22))
    rho = m1 * n1 + m2 * n2

    # derivatives at constant T. The HCS ratio r(n) is the root of F(n, r) = zeta_1 - zeta_2,
    # so dr/dn_j = -F_nj/F_r (implicit function theorem); then dQ/dn_j = Q_nj + Q_r dr/dn_j
    # for Q = T_l, zeta0, p. Every partial is a five-point central difference of a smooth
    # function (no root solve inside a difference: its stopping rule would be noise), with
    # steps on the scale of the total density (n_j - 2h < 0 is allowed, the formulas are
    # smooth through n_j = 0) and of r.
    r = T1 / T2
    hn = _H * (n1 + n2)
    hr = _H * r
    w = (1.0 / 12.0, -8.0 / 12.0, 8.0 / 12.0, -1.0 / 12.0)
    off = (-2.0, -1.0, 1.0, 2.0)
    dr = np.zeros(2)
    if tau <= 0.0 and not (a11 == 1.0 and a12 == 1.0 and a22 == 1.0):
        Fr = 0.0
        Fn = np.zeros(2)
        for k in range(4):
            Fr += w[k] * _ratio_residual(n1, n2, r1, r2, m1, m2, a11, a12, a22, r + off[k] * hr)
            Fn[0] += w[k] * _ratio_residual(n1 + off[k] * hn, n2, r1, r2, m1, m2, a11, a12, a22, r)
            Fn[1] += w[k] * _ratio_residual(n1, n2 + off[k] * hn, r1, r2, m1, m2, a11, a12, a22, r)
        dr[0] = -(Fn[0] / hn) / (Fr / hr)
        dr[1] = -(Fn[1] / hn) / (Fr / hr)
    Qr = np.zeros(4)
    Qn = np.zeros((2, 4))
    for k in range(4):
        a = state_at_ratio(n1, n2, r1, r2, m1, m2, a11, a12, a22, T, r + off[k] * hr)
        b = state_at_ratio(n1 + off[k] * hn, n2, r1, r2, m1, m2, a11, a12, a22, T, r)
        c = state_at_ratio(n1, n2 + off[k] * hn, r1, r2, m1, m2, a11, a12, a22, T, r)
        for q in range(4):
            Qr[q] += w[k] * a[q] / hr
            Qn[0, q] += w[k] * b[q] / hn
            Qn[1, q] += w[k] * c[q] / hn
    dT = np.empty((2, 2))  # dT[l, j] = d T_l / d n_j
    dz = np.empty(2)
    dp = np.empty(2)
    for j in range(2):
        dT[0, j] = Qn[j, 0] + Qr[0] * dr[j]
        dT[1, j] = Qn[j, 1] + Qr[1] * dr[j]
        dz[j] = Qn[j, 2] + Qr[2] * dr[j]
        dp[j] = Qn[j, 3] + Qr[3] * dr[j]

    # collision frequencies
    nu = np.empty((2, 2))
    for i in range(2):
        k = 1 - i
        sik = rad[i] + rad[k]
        V = math.sqrt(2.0 * (Ti[i] / mm[i] + Ti[k] / mm[k]))
        pref = 4.0 * SQRT_PI / 3.0 * sik**2 * chi[i][k] * (1.0 + aa[i][k]) * V
        nu[i, i] = pref * nn[k] * mm[k] / (mm[i] + mm[k])
        nu[i, k] = -pref * nn[i] * mm[i] / (mm[i] + mm[k])

    # Both 2x2 systems are closed by mass conservation and solved from the equation of the
    # minority species i (by number): its right-hand sides carry the factor n_i explicitly,
    # whereas the other species' equation gives the O(n_i) coefficients of a dilute species i
    # as a difference of O(1) terms (catastrophic cancellation near a free surface).
    ri = 0 if n1 <= n2 else 1
    rk = 1 - ri
    bT = np.empty(2)
    for i in range(2):
        s2 = 0.0
        for j in range(2):
            sij = rad[i] + rad[j]
            s2 += nn[j] * mm[i] / (mm[i] + mm[j]) * chi[i][j] * sij**3 * Ti[j] * (1 + aa[i][j])
        bT[i] = -p * nn[i] * mm[i] / rho**2 * (1.0 - rho * Ti[i] / (mm[i] * p)) + (
            TWO_PI_3 * nn[i] / rho * s2
        )
    DTs = np.empty(2)
    DTs[ri] = bT[ri] / ((nu[ri, ri] - z0) - nu[ri, rk])
    DTs[rk] = -DTs[ri]

    # chemical-potential terms I_ilj (binary, MHG)
    jex11, jex12, jex22, _ = K.jacobian_excess(n1, n2, r1, r2)
    jex = ((jex11, jex12), (jex12, jex22))
    dchi = contact_value_derivatives(n1, n2, r1, r2)
    I = np.zeros((2, 2, 2))  # noqa: E741
    for i in range(2):
        l = 1 - i  # noqa: E741
        sii = 2 * rad[i]
        sil = rad[i] + rad[l]
        for j in range(2):
            sij = rad[i] + rad[j]
            I[i, l, j] = (
                3.0 / (2.0 * math.pi) * (jex[i][j] - FOUR_PI_3 * chi[i][j] * sij**3)
                - nn[i] * sii**3 * dchi[i, i, j]
                - nn[l] * sil**3 * dchi[i, l, j]
            ) / (chi[i][l] * sil**3)

    # mass diffusion D_ij from the equation of species i and m_i D_ij = -m_k D_kj
    i, k = ri, rk
    DTi = DTs[i]
    D = np.empty((2, 2))
    for j in range(2):
        S = 0.0
        for l in range(2):  # noqa: E741
            sil = rad[i] + rad[l]
            delta = 1.0 if j == l else 0.0
            S += (
                chi[i][l] * sil**3 * mm[l] / (mm[i] + mm[l]) * (1.0 + aa[i][l])
                * ((Ti[i] / mm[i] + Ti[l] / mm[l])
                   * (delta + 0.5 * (nn[l] / chi[i][l] * dchi[i, l, j] + I[i, l, j]))
                   + nn[l] / mm[l] * dT[l, j])
            )  # fmt: skip
        dniTi = (Ti[i] if i == j else 0.0) + nn[i] * dT[i, j]
        bij = (
            rho**2 / (mm[i] * mm[j]) * dz[j] * DTi
            + rho / (mm[i] * mm[j]) * dniTi
            - nn[i] / mm[j] * dp[j]
            + TWO_PI_3 * rho * nn[i] / mm[j] * S
        )
        # sum_l (nu_il - z0 delta_il / 2) (m_l/m_i) D_lj with D_kj = -(m_i/m_k) D_ij
        D[i, j] = bij / ((nu[i, i] - 0.5 * z0) - nu[i, k])
        D[k, j] = -(mm[i] / mm[k]) * D[i, j]
    out[0], out[1], out[2], out[3] = T1, T2, z0, p
    out[4], out[5] = dp[0], dp[1]
    out[6], out[7] = DTs[0], DTs[1]
    out[8], out[9], out[10], out[11] = D[0, 0], D[0, 1], D[1, 0], D[1, 1]
    return out


@njit(cache=True)
def dlogn_dz_ghd(
    y1: float,
    y2: float,
    r1: float,
    r2: float,
    m1: float,
    m2: float,
    a11: float,
    a12: float,
    a22: float,
    T: float,
    dTdz: float,
    gz: float,
    tau: float,
    tdiff: bool,
    pdiff: bool,
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """d ln n_i / dz of the GHD chute equilibrium, and nu (docs/theory.md §12.5).

    Zero mass flux of species 1 along z and the momentum balance dp/dz = -rho g_z:

        sum_l (m_1 m_l/rho) D_1l n_l y_l' = -(rho D^T_1/T) T',
        sum_l (dp/dn_l) n_l y_l'          = -rho g_z - (p/T) T',

    ``tdiff`` False drops every T' term, ``pdiff`` False drops gravity (the ablations of
    :func:`theory.equilibrium.chute_profile`).
    """
    n1 = math.exp(y1)
    n2 = math.exp(y2)
    nu = FOUR_PI_3 * (n1 * r1**3 + n2 * r2**3)
    if not nu < 1.0:
        return math.nan, math.nan, nu
    c = coefficients(n1, n2, r1, r2, m1, m2, a11, a12, a22, T, tau)
    rho = m1 * n1 + m2 * n2
    a_11 = m1 * m1 / rho * c[8] * n1
    a_12 = m1 * m2 / rho * c[9] * n2
    a_21 = c[4] * n1
    a_22 = c[5] * n2
    h1 = 0.0
    h2 = -rho * gz if pdiff else 0.0
    if tdiff:
        h1 -= rho * c[6] / T * dTdz
        h2 -= c[3] / T * dTdz
    det = a_11 * a_22 - a_12 * a_21
    return (h1 * a_22 - h2 * a_12) / det, (h2 * a_11 - h1 * a_21) / det, nu


@njit(cache=True)
def chute_rhs_ghd(
    z: float,
    y: NDArray,
    coef: NDArray,
    r1: float,
    r2: float,
    m1: float,
    m2: float,
    a11: float,
    a12: float,
    a22: float,
    gz: float,
    tau: float,
    tdiff: bool,
    pdiff: bool,
) -> NDArray:  # pragma: no cover - compiled
    """Right-hand side of the GHD chute equilibrium in ln n for T(z) = sum_k coef[k] z^k."""
    T, dT = K.polynomial_and_slope(coef, z)
    out = np.empty(2)
    out[0], out[1], _ = dlogn_dz_ghd(
        y[0], y[1], r1, r2, m1, m2, a11, a12, a22, T, dT, gz, tau, tdiff, pdiff
    )
    return out


@njit(cache=True)
def coefficients_many(
    n: NDArray,
    r1: float,
    r2: float,
    m1: float,
    m2: float,
    a11: float,
    a12: float,
    a22: float,
    T: NDArray,
    tau: NDArray,
) -> NDArray:  # pragma: no cover - compiled
    """(N, 12): :func:`coefficients` per state (n (N, 2), T (N,), tau (N,))."""
    out = np.empty((n.shape[0], 12))
    for s in range(n.shape[0]):
        out[s] = coefficients(n[s, 0], n[s, 1], r1, r2, m1, m2, a11, a12, a22, T[s], tau[s])
    return out
