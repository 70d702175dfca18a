r"""Equilibrium (zero diffusion flux) number-density profiles of a binary mixture in gravity.

Two problems, one integrator:

* the isothermal elastic case (Eq. 11, docs/theory.md §2), :func:`isothermal_profile`;
* the chute case with a given temperature profile T(z) (Eqs. 27-30, docs/theory.md §3.6),
  :func:`chute_profile`, with the ablations of Figs. 7, 8, 16 and 18.

Both are initial-value problems: :math:`n_i(z_0) = n_{i0}` (Eq. 12) at a height :math:`z_0` a few
diameters above the floor, integrated up and down from there. The state vector is
:math:`y = (\ln n_1, \ln n_2)`; in these variables the system is regular as
:math:`n_i \to 0`. With :math:`A_{ik} = \mu_{ik} n_k / T` (which is
:math:`\delta_{ik} + O(\nu)`) Eq. 27 reads

.. math::

    \sum_k A_{ik}\,\frac{d\ln n_k}{dz} = -\frac{H_i}{T}, \qquad
    H_i = m_i \cos\beta + B_i \frac{dT}{dz},

which is solved for :math:`d\ln n_k/dz` by Cramer's rule (Eqs. 29-30). All quantities are
dimensionless (R1 = m1 = g = 1, docs/theory.md §0).

References
----------
.. [KMO] D. V. Khakhar, J. J. McCarthy, J. M. Ottino, Chaos 9, 594 (1999),
   doi:10.1063/1.166434. Eqs. 11-12, 14-16, 19-22, 27-30.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from theory import _ghd_kernels as GK
from theory import _kernels as K
from theory import closures, ghd, thermo
from theory._inputs import require_finite, require_inclination

log = logging.getLogger(__name__)

__all__ = [
    "TemperatureProfile",
    "ProfileError",
    "NU_MAX_DEFAULT",
    "isothermal_profile",
    "chute_profile",
    "number_ratio_line",
    "equilibrium_rhs",
    "solve_with_truncation",
    "slab_volume_fraction",
]

NU_MAX_DEFAULT = 0.64
"""Default volume fraction at which a profile solve stops (random close packing, ~0.64)."""
MAX_RHS_EVALUATIONS = 2_000_000
"""Bound on the right-hand-side evaluations of one profile solve (a normal solve needs < 10⁴)."""

_RTOL = 1e-10
_ATOL = 1e-12  # on ln n_i, which are O(1..10): an absolute error of 1e-12 is ~1e-12 relative in n


@runtime_checkable
class TemperatureProfile(Protocol):
    """A granular temperature profile: called with heights, returns (T, dT/dz).

    Implementations (constant, linear, polynomial) are in :mod:`theory.fits`. Any callable
    ``z -> (T, dTdz)`` works, with ``T`` in units of :math:`m_1 g R_1` and ``dTdz`` in
    :math:`m_1 g`; both are evaluated at scalar ``z`` by the ODE right-hand side.
    """

    def __call__(self, z: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...


class ProfileError(ValueError):
    """A profile solve failed or left the range of the fluid theory.

    Attributes
    ----------
    z : float
        Height where the solve stopped [R1].
    n : numpy.ndarray
        Number densities there, shape (2,) [R1^-3].
    nu : float
        Volume fraction there [-].
    """

    def __init__(self, message: str, z: float, n: NDArray[np.float64], nu: float) -> None:
        super().__init__(message)
        self.z = float(z)
        self.n = np.asarray(n, dtype=float)
        self.nu = float(nu)


def equilibrium_rhs(n: ArrayLike, radii: ArrayLike, T: float, H: ArrayLike) -> NDArray[np.float64]:
    r"""Density gradients of the equilibrium ODE at one state (Eqs. 11, 27, 29-30).

    .. math::

        \sum_k \mu_{ik}\,\frac{dn_k}{dz} = -H_i
        \quad\Longrightarrow\quad
        \frac{dn_1}{dz} = \frac{\mu_{12}H_2 - \mu_{22}H_1}{\mu_{11}\mu_{22} - \mu_{12}\mu_{21}},\;
        \frac{dn_2}{dz} = \frac{\mu_{21}H_1 - \mu_{11}H_2}{\mu_{11}\mu_{22} - \mu_{12}\mu_{21}} .

    Isothermal elastic case: :math:`H_i = m_i`; chute: :math:`H_i = m_i\cos\beta + B_i\,dT/dz`.

    Parameters
    ----------
    n : array_like, shape (2,)
        Number densities [-].
    radii : array_like, shape (2,)
        Radii [-].
    T : float
        Temperature [-].
    H : array_like, shape (2,)
        Driving terms :math:`\bar H_i` [-].

    Returns
    -------
    numpy.ndarray, shape (2,)
        :math:`d\bar n_i/d\bar z` [-].

    Examples
    --------
    >>> import numpy as np
    >>> dn = equilibrium_rhs([1e-9, 1e-9], [1.0, 1.0], 1.0, [1.0, 0.5])
    >>> bool(np.allclose(dn / 1e-9, [-1.0, -0.5], rtol=1e-6))  # barometric: dn/dz = -m n / T
    True
    """
    n = np.asarray(n, dtype=float)
    radii = np.asarray(radii, dtype=float)
    thermo.volume_fraction(n, radii)  # validates shapes and signs
    if np.any(n <= 0.0):
        raise ValueError(f"equilibrium_rhs needs positive densities; got n = {n.tolist()}")
    H = np.asarray(H, dtype=float)
    d1, d2, nu = K.dlogn_dz(math.log(n[0]), math.log(n[1]), radii[0], radii[1], H[0] / T, H[1] / T)
    if not nu < 1.0:
        raise ValueError(f"volume fraction nu = {nu:.6g} >= 1 at n = {n.tolist()}")
    return n * np.array([d1, d2])


# ---------------------------------------------------------------------------------------------
# integration up and down from z0
# ---------------------------------------------------------------------------------------------
def _validate_common(
    z: ArrayLike, z0: float, n0: ArrayLike, radii: ArrayLike, masses: ArrayLike, name: str
) -> tuple[NDArray[np.float64], float, NDArray[np.float64], NDArray[np.float64], NDArray]:
    z = np.asarray(z, dtype=float)
    if z.ndim != 1:
        raise ValueError(f"{name}: z must be one-dimensional; got shape {z.shape}")
    if not np.all(np.isfinite(z)) or not np.isfinite(z0):
        raise ValueError(f"{name}: z and z0 must be finite")
    n0 = np.asarray(n0, dtype=float)
    radii = np.asarray(radii, dtype=float)
    masses = np.asarray(masses, dtype=float)
    if masses.shape != (2,) or np.any(masses <= 0.0) or not np.all(np.isfinite(masses)):
        raise ValueError(f"{name}: masses must be two positive numbers; got {masses.tolist()}")
    if n0.shape != (2,) or np.any(n0 <= 0.0) or not np.all(np.isfinite(n0)):
        raise ValueError(
            f"{name}: n0 must be two positive number densities (a species absent at z0 is "
            f"absent everywhere at equilibrium); got {n0.tolist()}"
        )
    nu0 = float(thermo.volume_fraction(n0, radii))  # validates radii
    return z, float(z0), n0, radii, masses, nu0


def _integrate(
    rhs: Callable[[float, NDArray[np.float64]], NDArray[np.float64]],
    z: NDArray[np.float64],
    z0: float,
    n0: NDArray[np.float64],
    radii: NDArray[np.float64],
    nu_max: float,
    name: str,
    rtol: float,
    atol: float,
) -> NDArray[np.float64]:
    """Integrate d(ln n)/dz = rhs up and down from z0; return n at z (order kept), shape (2, m)."""
    out = np.empty((2, z.size))
    y0 = np.log(n0)
    r3 = radii**3

    def close_packing(_z: float, y: NDArray[np.float64]) -> float:
        return K.FOUR_PI_3 * float(np.exp(y) @ r3) - nu_max

    close_packing.terminal = True  # type: ignore[attr-defined]
    close_packing.direction = 1.0  # type: ignore[attr-defined]

    calls = [0]

    def bounded(zz: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        # a NaN derivative makes the step-size control shrink the step forever; stop instead
        calls[0] += 1
        if calls[0] > MAX_RHS_EVALUATIONS:
            raise ValueError(
                f"more than {MAX_RHS_EVALUATIONS} right-hand-side evaluations (stiff or "
                f"singular profile near z = {zz:.6g}); restrict z or loosen rtol/atol"
            )
        dy = rhs(zz, y)
        if not np.all(np.isfinite(dy)):
            raise ValueError(f"the derivative is not finite at z = {zz:.6g}, ln n = {y.tolist()}")
        return dy

    at_z0 = z == z0
    out[:, at_z0] = n0[:, None]
    for sign in (1.0, -1.0):
        sel = (z - z0) * sign > 0.0
        if not np.any(sel):
            continue
        idx = np.flatnonzero(sel)
        zs, inverse = np.unique(z[idx], return_inverse=True)  # strictly increasing
        if sign < 0:
            zs, inverse = zs[::-1], zs.size - 1 - inverse
        end = float(zs[-1])
        where = "up" if sign > 0 else "down"
        try:
            sol = solve_ivp(
                bounded,
                (z0, end),
                y0,
                method="DOP853",
                t_eval=zs,
                events=close_packing,
                rtol=rtol,
                atol=atol,
            )
        except ValueError as err:  # raised by a temperature profile or the transport code
            raise ValueError(f"{name}: integrating {where} from z0 = {z0:g}: {err}") from err
        if sol.status == 1 and sol.t_events[0].size:
            ze = float(sol.t_events[0][0])
            ne = np.exp(sol.y_events[0][0])
            raise ProfileError(
                f"{name}: the volume fraction reaches nu = {nu_max:g} (random close packing, "
                f"where the fluid theory ends) at z = {ze:.6g} while integrating {where} from "
                f"z0 = {z0:g} (n1 = {ne[0]:.6g}, n2 = {ne[1]:.6g}, nu = {nu_max:g}); the "
                f"requested heights reach z = {end:g}. Choose a higher z0, lower densities n0 "
                "at z0, or restrict z.",
                ze,
                ne,
                nu_max,
            )
        ts, ys = np.asarray(sol.t, dtype=float), np.asarray(sol.y, dtype=float)
        if not sol.success or ts.size != zs.size or not np.all(np.isfinite(ys)):
            zl = float(ts[-1]) if ts.size else z0
            nl = np.exp(ys.reshape(2, -1)[:, -1]) if ys.size else n0
            nul = K.FOUR_PI_3 * float(nl @ r3)
            raise ProfileError(
                f"{name}: solve_ivp failed integrating {where} from z0 = {z0:g} "
                f"({sol.message}); last state z = {zl:.6g}, n1 = {nl[0]:.6g}, "
                f"n2 = {nl[1]:.6g}, nu = {nul:.6g}",
                zl,
                nl,
                nul,
            )
        out[:, idx] = np.exp(ys)[:, inverse]
    return out


def _check_start(name: str, z0: float, n0: NDArray[np.float64], nu0: float, nu_max: float):
    if nu0 >= nu_max:
        raise ProfileError(
            f"{name}: the boundary state at z0 = {z0:g} (n1 = {n0[0]:.6g}, n2 = {n0[1]:.6g}) "
            f"has nu = {nu0:.6g} >= nu_max = {nu_max:g} (close packing); choose a higher z0 or "
            "lower densities",
            z0,
            n0,
            nu0,
        )


def isothermal_profile(
    z: ArrayLike,
    z0: float,
    n0: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    T: float,
    *,
    nu_max: float = NU_MAX_DEFAULT,
    rtol: float = _RTOL,
    atol: float = _ATOL,
) -> NDArray[np.float64]:
    r"""Isothermal equilibrium profiles of elastic spheres in gravity (Eq. 11, docs/theory.md §2).

    .. math::

        m_i g + \sum_k \mu_{ik}\,\frac{dn_k}{dz} = 0, \quad i = 1, 2, \qquad
        n_i(z_0) = n_{i0} \ \text{(Eq. 12)},

    with the BMCSL :math:`\mu_{ik}` of :func:`theory.thermo.chemical_potential_jacobian`,
    integrated in :math:`\ln n_i` with ``scipy.integrate.solve_ivp`` (DOP853) up and down from
    :math:`z_0`.

    Parameters
    ----------
    z : array_like, shape (m,)
        Heights [R1], in any order; need not contain ``z0``.
    z0 : float
        Height of the boundary condition [R1].
    n0 : array_like, shape (2,)
        Number densities at ``z0`` [R1^-3], both positive.
    radii : array_like, shape (2,)
        Radii (1, R̄) [R1].
    masses : array_like, shape (2,)
        Masses (1, m̄) [m1].
    T : float
        Temperature :math:`\bar T = T/(m_1 g R_1)` [-], positive.
    nu_max : float, optional
        Volume fraction at which the solve stops with :class:`ProfileError` (default 0.64).
    rtol, atol : float, optional
        Tolerances of ``solve_ivp`` on :math:`\ln n_i`.

    Returns
    -------
    numpy.ndarray, shape (2, m)
        :math:`\bar n_1(z), \bar n_2(z)` in the order of ``z``.

    Raises
    ------
    ProfileError
        (a ``ValueError``) if the volume fraction reaches ``nu_max`` within the requested heights
        or the solver fails; the message names the state (z, n1, n2, nu), the attributes hold it.
    ValueError
        For invalid inputs.

    Examples
    --------
    >>> import numpy as np
    >>> n = isothermal_profile([0.0, 5.0], 0.0, [1e-6, 1e-6], [1.0, 1.0], [1.0, 0.5], 1.0)
    >>> bool(np.allclose(n[:, 1], 1e-6 * np.exp([-5.0, -2.5]), rtol=1e-6))  # dilute: Eq. 14
    True

    References
    ----------
    KMO Eqs. 10-12; docs/theory.md §2.
    """
    name = "isothermal_profile"
    require_finite(name, T=T, nu_max=nu_max, rtol=rtol, atol=atol)
    z, z0, n0, radii, masses, nu0 = _validate_common(z, z0, n0, radii, masses, name)
    T = float(T)
    if not T > 0.0 or not np.isfinite(T):
        raise ValueError(f"{name}: temperature must be positive and finite; got T = {T}")
    _check_start(name, z0, n0, nu0, nu_max)
    r1, r2 = float(radii[0]), float(radii[1])
    h1, h2 = float(masses[0]) / T, float(masses[1]) / T

    def rhs(_z: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        d1, d2, _ = K.dlogn_dz(y[0], y[1], r1, r2, h1, h2)
        return np.array([d1, d2])

    return _integrate(rhs, z, z0, n0, radii, nu_max, name, rtol, atol)


def _as_temperature(temperature: TemperatureProfile | float) -> TemperatureProfile:
    if callable(temperature):
        return temperature
    T = float(temperature)

    def constant(zz: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        zz = np.asarray(zz, dtype=float)
        return np.full_like(zz, T), np.zeros_like(zz)

    return constant


def _check_temperature(temp: TemperatureProfile, lo: float, hi: float, name: str) -> None:
    """Refuse a temperature profile that is not positive and finite on [lo, hi]."""
    if hasattr(temp, "minimum_on"):  # polynomial profiles of theory.fits: exact minimum
        tmin, where = temp.minimum_on(lo, hi)
    else:  # any other callable: a dense sample of the range
        zz = np.linspace(lo, hi, 2001)
        tt = np.asarray(temp(zz)[0], dtype=float) * np.ones_like(zz)
        bad = ~(np.isfinite(tt) & (tt > 0.0))
        i = int(np.argmax(bad)) if np.any(bad) else int(np.argmin(tt))
        tmin, where = float(tt[i]), float(zz[i])
    if not (math.isfinite(tmin) and tmin > 0.0):
        raise ValueError(
            f"{name}: the temperature profile gives T = {tmin:.6g} <= 0 (or not finite) at "
            f"z = {where:.6g}, inside the integration range [{lo:.6g}, {hi:.6g}]"
        )


def chute_profile(
    z: ArrayLike,
    z0: float,
    n0: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    temperature: TemperatureProfile | float,
    *,
    beta_deg: float = 0.0,
    temperature_diffusion: bool = True,
    pressure_diffusion: bool = True,
    closure: str = "enskog",
    transport: Callable | None = None,
    restitution: ArrayLike | None = None,
    temperature_ratio: float | None = None,
    nu_max: float = NU_MAX_DEFAULT,
    rtol: float = _RTOL,
    atol: float = _ATOL,
) -> NDArray[np.float64]:
    r"""Equilibrium profiles in chute flow for a given T(z) (Eqs. 27-30, docs/theory.md §3.6).

    .. math::

        0 = m_i g\cos\beta + B_i\,\frac{dT}{dz} + \sum_k \mu_{ik}\,\frac{dn_k}{dz},
        \qquad B_i = \frac{n}{n_i}\left(A_i + s_i k_T\right),\ s_1 = +1,\ s_2 = -1,

    where T(z) is an input (a fit to the simulated temperature), :math:`\mu_{ik}` is taken at the
    local T, and :math:`B_i` (T-independent) are those of
    :func:`theory.transport.transport_coefficients`. Integrated in :math:`\ln n_i` up and down
    from :math:`z_0` (IC :math:`n_i(z_0) = n_{i0}`). Ablations (Figs. 7, 8, 16, 18):
    ``temperature_diffusion=False`` sets :math:`B_i = 0`; ``pressure_diffusion=False`` drops
    :math:`m_i\cos\beta`. With dT/dz = 0 and β = 0 this is :func:`isothermal_profile`.

    Parameters
    ----------
    z : array_like, shape (m,)
        Heights normal to the base [R1], any order.
    z0 : float
        Height of the boundary condition [R1].
    n0 : array_like, shape (2,)
        Number densities at ``z0`` [R1^-3].
    radii : array_like, shape (2,)
        Radii [R1].
    masses : array_like, shape (2,)
        Masses [m1].
    temperature : TemperatureProfile or float
        Callable ``z -> (T, dT/dz)`` (see :mod:`theory.fits`), or a constant T [m1 g R1].
        T must stay positive on the integration range.
    beta_deg : float, optional
        Chute inclination β [degrees]; the gravity component normal to the base is g cos β.
    temperature_diffusion : bool, optional
        Keep the :math:`B_i\,dT/dz` term (default True).
    pressure_diffusion : bool, optional
        Keep the :math:`m_i\cos\beta` term (default True).
    closure : str, optional
        Thermal-diffusion closure, a name of :data:`theory.closures.CLOSURES` (default
        "enskog", docs/theory.md §3.5). One with a kernel code sets the :math:`k_T` of
        :math:`B_i` (that of ``theory.transport.transport_coefficients``); one without (GHD,
        the inelastic Garzó-Hrenya-Dufty theory of :mod:`theory.ghd`, docs/theory.md §12.5)
        solves its own equations: zero mass flux of species 1 and the momentum balance
        :math:`dp/dz = -\rho g\cos\beta` with the GHD pressure, in place of Eq. 27. The
        ablations keep their meaning: ``temperature_diffusion=False`` drops every dT/dz term,
        ``pressure_diffusion=False`` drops gravity.
    transport : callable, optional
        ``transport(n, radii, masses, T, closure) -> object with attribute B`` (shape (2,)).
        Default None: the compiled kernel that
        :func:`theory.transport.transport_coefficients` itself calls for ``B``, evaluated
        inside the compiled right-hand side. Pass another model of B_i (or
        ``theory.transport.transport_coefficients``, the same numbers through the NumPy API,
        about 20x slower) to use it.
    restitution : float or array_like, shape (2, 2), optional
        Pair restitution coefficients; required by (and only accepted with) the closures
        whose entry has ``restitution`` (``"ghd"``).
    temperature_ratio : float, optional
        With such a closure: impose :math:`T_1/T_2` (e.g. the measured bulk value) instead
        of the local HCS ratio.
    nu_max : float, optional
        Volume fraction at which the solve stops with :class:`ProfileError`.
    rtol, atol : float, optional
        ``solve_ivp`` tolerances on :math:`\ln n_i`.

    Returns
    -------
    numpy.ndarray, shape (2, m)
        :math:`\bar n_1(z), \bar n_2(z)` in the order of ``z``.

    Raises
    ------
    ProfileError
        As :func:`isothermal_profile`.
    ValueError
        For invalid inputs, or where T <= 0 is met during the solve.

    Examples
    --------
    >>> import numpy as np
    >>> z = np.array([0.0, 3.0])
    >>> a = chute_profile(z, 1.0, [0.02, 0.02], [1.0, 0.7], [1.0, 0.343], 1.0)
    >>> b = isothermal_profile(z, 1.0, [0.02, 0.02], [1.0, 0.7], [1.0, 0.343], 1.0)
    >>> bool(np.allclose(a, b, rtol=1e-12))
    True

    References
    ----------
    KMO Eqs. 23a, 24-30; docs/theory.md §3.2-3.6.
    """
    name = "chute_profile"
    beta_deg = require_inclination(name, beta_deg)
    require_finite(name, nu_max=nu_max, rtol=rtol, atol=atol)
    z, z0, n0, radii, masses, nu0 = _validate_common(z, z0, n0, radii, masses, name)
    _check_start(name, z0, n0, nu0, nu_max)
    temp = _as_temperature(temperature)
    if z.size:
        _check_temperature(temp, min(float(z.min()), z0), max(float(z.max()), z0), name)
    r1, r2 = float(radii[0]), float(radii[1])
    cosb = math.cos(math.radians(float(beta_deg)))
    g1 = float(masses[0]) * cosb if pressure_diffusion else 0.0
    g2 = float(masses[1]) * cosb if pressure_diffusion else 0.0

    m1, m2 = float(masses[0]), float(masses[1])
    entry = closures.get(closure, name)
    if entry.code is None:  # a closure with its own chute equations (GHD)
        return _chute_profile_ghd(
            name, z, z0, n0, radii, masses, temp, temperature, cosb, restitution,
            temperature_ratio, temperature_diffusion, pressure_diffusion, nu_max, rtol, atol,
        )  # fmt: skip
    if not entry.restitution and (restitution is not None or temperature_ratio is not None):
        takes = " or ".join(f"closure={k!r}" for k, c in closures.CLOSURES.items() if c.restitution)
        raise ValueError(
            f"{name}: restitution and temperature_ratio belong to {takes}, not closure={closure!r}"
        )
    consts = K.bracket_constants(m1, m2)
    code = entry.code

    coef = getattr(temp, "coefficients", None)  # polynomial profiles (theory.fits)
    if not callable(temperature):
        coef = (float(temperature),)
    if coef is not None and transport is None:
        coef_a = np.asarray(coef, dtype=float)

        def rhs_compiled(zz: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
            return K.chute_rhs_polynomial(
                zz, y, coef_a, r1, r2, m1, m2, consts, code, g1, g2, temperature_diffusion
            )

        return _integrate(rhs_compiled, z, z0, n0, radii, nu_max, name, rtol, atol)

    def rhs(zz: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        T, dT = temp(zz)
        T, dT = float(T), float(dT)
        if not T > 0.0:
            raise ValueError(f"the temperature profile gives T = {T:.6g} <= 0 at z = {zz:.6g}")
        h1, h2 = g1, g2
        if temperature_diffusion and dT != 0.0:
            if transport is None:
                b1, b2 = K.temperature_coefficients(
                    math.exp(y[0]), math.exp(y[1]), r1, r2, m1, m2, consts, code
                )
            else:
                b1, b2 = (float(v) for v in transport(np.exp(y), radii, masses, T, closure).B)
            h1 += b1 * dT
            h2 += b2 * dT
        d1, d2, _ = K.dlogn_dz(y[0], y[1], r1, r2, h1 / T, h2 / T)
        return np.array([d1, d2])

    return _integrate(rhs, z, z0, n0, radii, nu_max, name, rtol, atol)


def _chute_profile_ghd(
    name, z, z0, n0, radii, masses, temp, temperature, cosb, restitution, tau,
    tdiff, pdiff, nu_max, rtol, atol,
):  # fmt: skip
    """The ``closure="ghd"`` branch of :func:`chute_profile` (docs/theory.md §12.5)."""
    if restitution is None:
        raise ValueError(f"{name}: closure='ghd' needs the pair restitution coefficients")
    e = ghd.restitution_matrix(restitution)
    if tau is not None and not (math.isfinite(float(tau)) and float(tau) > 0.0):
        raise ValueError(f"{name}: temperature_ratio must be finite and positive; got {tau!r}")
    tau_f = 0.0 if tau is None else float(tau)
    r1, r2 = float(radii[0]), float(radii[1])
    m1, m2 = float(masses[0]), float(masses[1])
    a11, a12, a22 = float(e[0, 0]), float(e[0, 1]), float(e[1, 1])
    coef = getattr(temp, "coefficients", None)
    if not callable(temperature):
        coef = (float(temperature),)
    if coef is not None:
        coef_a = np.asarray(coef, dtype=float)

        def rhs(zz: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
            return GK.chute_rhs_ghd(
                zz, y, coef_a, r1, r2, m1, m2, a11, a12, a22, cosb, tau_f, tdiff, pdiff
            )

    else:

        def rhs(zz: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
            T, dT = (float(v) for v in temp(zz))
            if not T > 0.0:
                raise ValueError(f"the temperature profile gives T = {T:.6g} <= 0 at z = {zz:.6g}")
            d1, d2, _ = GK.dlogn_dz_ghd(
                y[0], y[1], r1, r2, m1, m2, a11, a12, a22, T, dT, cosb, tau_f, tdiff, pdiff
            )
            return np.array([d1, d2])

    return _integrate(rhs, z, z0, n0, radii, nu_max, name, rtol, atol)


def number_ratio_line(
    z: ArrayLike,
    z0: float,
    n0: ArrayLike,
    masses: ArrayLike,
    T: float,
    cos_beta: float = 1.0,
) -> NDArray[np.float64]:
    r"""Analytic number-ratio line :math:`\ln(n_1/n_2)` (Eqs. 16, 21-22, docs/theory.md §2).

    .. math::

        \ln\frac{n_1}{n_2} = \ln\frac{n_{10}}{n_{20}}
            - \frac{(m_1 - m_2)\,g\cos\beta\,(z - z_0)}{T} ,

    a straight line of slope :math:`M = -(1-\bar m)\cos\beta/\bar T`. It is **exact for equal
    sizes** at any volume fraction (Eq. 21: the excess chemical potentials of equal spheres are
    equal, so they cancel in the difference of the two Eq. 11 equations) and the ideal-gas
    result (Eq. 16) for unequal sizes, where it holds only as :math:`\nu \to 0`. ``cos_beta``
    scales gravity to its component normal to a chute base (isothermal chute, Eq. 27 with
    dT/dz = 0); it is 1 for the box of Sec. IV.A.

    Parameters
    ----------
    z : array_like
        Heights [R1].
    z0 : float
        Reference height [R1].
    n0 : array_like, shape (2,)
        Number densities at ``z0`` [R1^-3] (only their ratio matters).
    masses : array_like, shape (2,)
        Masses (1, m̄) [m1].
    T : float
        Temperature [m1 g R1].
    cos_beta : float, optional
        cos β of the chute inclination (default 1).

    Returns
    -------
    numpy.ndarray
        :math:`\ln(n_1/n_2)` at ``z``, same shape as ``z``.

    Examples
    --------
    >>> float(number_ratio_line(2.0, 0.0, [0.1, 0.1], [1.0, 0.5], 1.0))  # slope -(1 - 0.5) / 1
    -1.0

    References
    ----------
    KMO Eqs. 16, 21, 22.
    """
    z = np.asarray(z, dtype=float)
    n0 = np.asarray(n0, dtype=float)
    masses = np.asarray(masses, dtype=float)
    if n0.shape != (2,) or np.any(n0 <= 0.0):
        raise ValueError(f"number_ratio_line: n0 must be two positive densities; got {n0}")
    if not float(T) > 0.0:
        raise ValueError(f"number_ratio_line: temperature must be positive; got T = {T}")
    return np.log(n0[0] / n0[1]) - (masses[0] - masses[1]) * cos_beta * (z - z0) / float(T)


def solve_with_truncation(
    solve: Callable[[np.ndarray], np.ndarray], z: np.ndarray, z0: float
) -> tuple[np.ndarray, float]:
    """Solve a profile on z; where the downward branch leaves the fluid range, keep what is above.

    Parameters
    ----------
    solve : callable
        ``solve(z) -> (2, len(z))`` that raises :class:`theory.equilibrium.ProfileError` with the
        height where it stopped.
    z : numpy.ndarray
        Heights [R1].
    z0 : float
        Boundary height [R1]; a failure above it is re-raised (nothing sensible to keep).

    Returns
    -------
    n : numpy.ndarray
        Shape (2, len(z)), NaN below the lowest valid height.
    z_valid : float
        Lowest height with a solution [R1].
    """
    try:
        return solve(z), float(z.min())
    except ProfileError as err:
        if err.z >= z0:
            raise
        log.warning("theory: no fluid solution below z = %.3f R1 (%s)", err.z, err)
        cut = err.z
    out = np.full((2, len(z)), np.nan)
    ok = z > cut
    out[:, ok] = solve(z[ok])
    return out, float(z[ok].min())


def slab_volume_fraction(z: np.ndarray, n: np.ndarray, radii) -> np.ndarray:
    r"""Volume fraction of slices at height z of spheres whose centres have densities n_i(z).

    .. math::
        \nu_{\rm slab}(z) = \sum_i \int n_i(z')\,\pi\,[R_i^2 - (z - z')^2]_+\,dz'

    This is what a simulation measures with exact sphere–slab volumes: the centre-density
    volume fraction :math:`\nu = \tfrac{4\pi}{3}\sum_i n_i R_i^3` smeared over each sphere's
    height. For :math:`n \propto e^{-kz}` the two differ by the factor
    :math:`1 + (kR)^2/10 + O(k^4R^4)` (7 % for the heavy species at T̄ = 1), so simulation
    ν must be compared with this, not with ν.

    Parameters
    ----------
    z : numpy.ndarray
        Uniform grid [R1], shape (m,).
    n : numpy.ndarray
        Number densities on the grid, shape (2, m) [R1^-3]; NaN where the theory has no
        solution (the result is NaN wherever a sphere would reach such a point).
    radii : sequence of float
        R_1, R_2 [R1].

    Returns
    -------
    numpy.ndarray
        Shape (m,).
    """
    dz = float(z[1] - z[0])
    out = np.zeros(len(z))
    for i, r in enumerate(radii):
        k = int(np.floor(r / dz))
        s = np.arange(-k, k + 1) * dz
        kernel = np.pi * np.clip(r * r - s * s, 0.0, None) * dz
        kernel *= (4.0 * np.pi * r**3 / 3.0) / kernel.sum()  # exact sphere volume on the grid
        out += np.convolve(n[i], kernel, mode="same")
    return out
