"""Contact models of the DEM chute: damping, contact times, timestep and unit conversion.

Two normal-force models are used (docs/theory.md §8):

* **Hooke + coeff_restitution** (``pair_style granular``, docs/theory.md §8.1): a linear spring
  :math:`k_n\\delta` with the dashpot :math:`\\eta_n\\dot\\delta` chosen per pair so that the
  restitution coefficient is exactly ``e`` at every impact speed, like the Walton–Braun model
  of the paper (Eq. 57).
* **Hertz** (``pair_style gran/hertz/history``, docs/theory.md §8.2):
  :math:`F = \\sqrt{\\delta R_\\mathrm{eff}}\\,(k_n\\delta - m_\\mathrm{eff}\\gamma_n v_n)`, whose
  restitution coefficient depends on the impact speed; ``gamma_n`` is calibrated so that
  ``e`` takes the configured value at a reference speed :math:`v^*`.

All quantities here are in LAMMPS ``units lj`` with the large diameter ``d``, the large mass
``m1`` and ``g`` as units (docs/theory.md §8); :data:`LJ_TO_THEORY` converts to the theory's units
(R1, m1, g; docs/theory.md §0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = [
    "MODELS",
    "LJ_TO_THEORY",
    "PairContact",
    "check_model",
    "check_timestep",
    "effective_mass",
    "effective_radius",
    "hertz_collision",
    "hertz_contact_time",
    "hertz_gamma_n",
    "hertz_restitution",
    "hertz_stiffness_matching_hooke",
    "hooke_coefficient",
    "hooke_contact_time",
    "hooke_force_duration",
    "hooke_limited_restitution",
    "hooke_damping",
    "lj_to_theory",
    "pair_table",
    "sphere_density",
    "stiffness_from_theory",
    "timestep_from_contact_time",
]

#: The normal-force models (the ``dem.model`` enum of the config schema, docs/theory.md §8).
MODELS = ("hooke", "hertz")


def check_model(model: str) -> str:
    """Return ``model`` if it is one of :data:`MODELS`; raise ``ValueError`` naming the field.

    There is no default model: an unknown name never falls back to Hooke or Hertz.

    >>> check_model("hertz")
    'hertz'
    """
    if model not in MODELS:
        raise ValueError(
            f"model (dem.model) must be one of {', '.join(map(repr, MODELS))}, got {model!r}"
        )
    return model


#: Multiply a LAMMPS ``lj`` quantity (units d, m1, g) by this factor to get the theory's
#: dimensionless value (units R1 = d/2, m1, g; docs/theory.md §0):
#: z̄ = 2z/d, t̄ = t·√2, v̄ = v·√2, T̄ = 2T/(m1 g d), n̄ = n d³/8, p̄ = p/4, k̄ = k/2.
LJ_TO_THEORY: dict[str, float] = {
    "length": 2.0,  # z̄ = z / R1 = 2 z / d
    "time": math.sqrt(2.0),  # t̄ = t / sqrt(R1/g) = t sqrt(d/g) / sqrt(d/(2g))
    "velocity": math.sqrt(2.0),  # v̄ = v / sqrt(g R1)
    "mass": 1.0,
    "energy": 2.0,  # T̄ = T / (m1 g R1) = 2 T / (m1 g d)
    "temperature": 2.0,
    "number_density": 1.0 / 8.0,  # n̄ = n R1³ = n d³ / 8
    "stress": 1.0 / 4.0,  # p̄ = p R1² / (m1 g)
    "stiffness": 1.0 / 2.0,  # k̄ = k R1 / (m1 g), k in m1 g / d
    "hertz_stiffness": 1.0 / 4.0,  # force per area: k̄ = k R1² / (m1 g)
}


def lj_to_theory(quantity: str, value: float | np.ndarray) -> float | np.ndarray:
    """Convert a LAMMPS ``lj`` value (units d, m1, g) to the theory's units (R1, m1, g).

    .. math:: \\bar z = 2z/d,\\quad \\bar T = 2T/(m_1 g d),\\quad \\bar n = n d^3/8

    Parameters
    ----------
    quantity : str
        A key of :data:`LJ_TO_THEORY` (``"length"``, ``"temperature"``, ``"number_density"``, ...).
    value : float or numpy.ndarray
        The value in lj units.

    Returns
    -------
    float or numpy.ndarray
        The value in theory units (docs/theory.md §0, last line).

    Examples
    --------
    >>> lj_to_theory("temperature", 0.01)
    0.02
    """
    try:
        factor = LJ_TO_THEORY[quantity]
    except KeyError:
        raise KeyError(f"unknown quantity {quantity!r}; known: {sorted(LJ_TO_THEORY)}") from None
    return value * factor


def stiffness_from_theory(k_bar: float) -> float:
    """LAMMPS stiffness (m1 g / d) for a stiffness given in the theory's units (m1 g / R1).

    .. math:: k_{lj} = k\\,\\frac{d}{R_1}\\cdot\\frac{1}{1} = 2\\bar k

    The paper's :math:`k_1 = 10^4` may be per radius or per diameter (docs/theory.md §8.1,
    §10 item 7); if it is per radius, use ``stiffness_from_theory(1e4) = 2e4``.
    """
    return k_bar / LJ_TO_THEORY["stiffness"]


def sphere_density(diameter: float, mass: float) -> float:
    """Material density that gives a sphere of ``diameter`` the ``mass`` (for LAMMPS ``set``).

    .. math:: \\rho_s = \\frac{6 m}{\\pi d^3}

    With d = m1 = 1 the large species has density 6/π (docs/theory.md §8).
    """
    return 6.0 * mass / (math.pi * diameter**3)


def effective_mass(m_i: float, m_j: float | None) -> float:
    """Reduced mass of a pair; ``m_j = None`` is a frozen partner.

    .. math:: m_\\mathrm{eff} = \\frac{m_i m_j}{m_i + m_j}

    Against a ``fix freeze`` partner LAMMPS uses the mobile sphere's mass,
    :math:`m_\\mathrm{eff} = m_i` (measured, docs/theory.md §11).
    """
    if m_j is None:
        return float(m_i)
    return m_i * m_j / (m_i + m_j)


def effective_radius(r_i: float, r_j: float) -> float:
    """Reduced radius :math:`R_\\mathrm{eff} = R_iR_j/(R_i+R_j)` of Hertz (docs/theory.md §8.2)."""
    return r_i * r_j / (r_i + r_j)


def hooke_damping(k_n: float, e: float, m_eff: float) -> float:
    """Normal dashpot coefficient that LAMMPS's ``damping coeff_restitution`` uses with Hooke.

    .. math:: \\eta_n = \\sqrt{\\frac{4 m_\\mathrm{eff} k_n}{1 + (\\pi/\\ln e)^2}}

    Source: docs/theory.md §8.1 (LAMMPS ``pair_granular`` docs, normal damping models).

    Parameters
    ----------
    k_n : float
        Normal stiffness [m1 g / d].
    e : float
        Restitution coefficient [-], 0 < e < 1.
    m_eff : float
        Reduced mass of the pair [m1].

    Returns
    -------
    float
        :math:`\\eta_n` [m1 sqrt(g/d)].
    """
    _check_e(e)
    return math.sqrt(4.0 * m_eff * k_n / (1.0 + (math.pi / math.log(e)) ** 2))


def _hooke_s(e: float) -> float:
    """:math:`s = \\zeta/\\sqrt{1-\\zeta^2} = -\\ln e/\\pi` of the oscillator with restitution e."""
    return -math.log(e) / math.pi


def hooke_limited_restitution(e_coeff: float) -> float:
    """Restitution of the Hooke dashpot with ``limit_damping`` (force clipped at zero).

    With ``damping coeff_restitution`` the dashpot alone gives :math:`e_c` (the coefficient);
    the total normal force :math:`k_n\\delta + \\eta_n\\dot\\delta` turns attractive before
    the overlap vanishes, at the phase :math:`\\omega_d t^* = \\pi - 2\\arctan s`. Clipping it
    at zero (LAMMPS ``limit_damping``) ends the force there and the spheres leave at

    .. math:: e = \\exp\\bigl(-s\\,(\\pi - 2\\arctan s)\\bigr) = e_c\\,e^{2s\\arctan s},
       \\qquad s = -\\ln e_c/\\pi

    (from :math:`\\delta(t) = (v/\\omega_d)e^{-s\\omega_d t}\\sin\\omega_d t`; docs/theory.md §8.1).
    e_c = 0.7 gives e = 0.7182 (docs/theory.md §11: 0.718 measured).

    Examples
    --------
    >>> round(hooke_limited_restitution(0.7), 4)
    0.7182
    """
    _check_e(e_coeff)
    s = _hooke_s(e_coeff)
    return math.exp(-s * (math.pi - 2.0 * math.atan(s)))


def hooke_coefficient(e: float, limit_damping: bool) -> float:
    """The ``coeff_restitution`` value that realises restitution ``e``.

    Without ``limit_damping`` it is e itself; with it, the root :math:`e_c` of
    :func:`hooke_limited_restitution` :math:`(e_c) = e` (0.6792 for e = 0.7).
    """
    _check_e(e)
    if not limit_damping:
        return float(e)
    target = -math.log(e)
    # s (pi - 2 atan s) rises monotonically in s
    s = brentq(lambda x: x * (math.pi - 2.0 * math.atan(x)) - target, 0.0, 1.0e3, xtol=1e-15)
    return math.exp(-math.pi * s)


def hooke_force_duration(k_n: float, e_coeff: float, m_eff: float, limit_damping: bool) -> float:
    """Duration of the repulsive force pulse of a Hooke collision [sqrt(d/g)].

    .. math:: t^* = \\frac{\\pi - 2\\arctan s}{\\omega_d}\\ (\\text{limit\\_damping}),\\qquad
       t^* = \\frac{\\pi}{\\omega_d},\\qquad \\omega_d = \\sqrt{k_n/m_\\mathrm{eff}}/\\sqrt{1+s^2}

    with :math:`s = -\\ln e_c/\\pi` of the coefficient :math:`e_c`. This is the time the
    timestep must resolve. With ``limit_damping`` the overlap lasts longer, force-free, by
    :math:`\\sin(2\\arctan s)/\\omega_d`.
    """
    s = _hooke_s(e_coeff)
    omega_d = math.sqrt(k_n / m_eff) / math.sqrt(1.0 + s * s)
    phase = math.pi - 2.0 * math.atan(s) if limit_damping else math.pi
    return phase / omega_d


def hooke_contact_time(k_n: float, e: float, m_eff: float) -> float:
    """Duration of a linear-spring-dashpot collision with restitution ``e``.

    .. math:: t_c = \\sqrt{\\pi^2 + \\ln^2 e}\\,\\sqrt{m_\\mathrm{eff}/k_n}

    (half a period of the damped oscillator; docs/theory.md §8.1). For e = 0.7, m_eff = 1/2,
    k_n = 1e4 it is 0.0224 √(d/g).

    Examples
    --------
    >>> round(hooke_contact_time(1.0e4, 0.7, 0.5), 4)
    0.0224
    """
    _check_e(e)
    return math.sqrt(math.pi**2 + math.log(e) ** 2) * math.sqrt(m_eff / k_n)


# --- Hertz -------------------------------------------------------------------------------
# Dimensionless Hertz collision (docs/theory.md §8.2). With the scales
#   δ_s = (m_eff v*² / (k_n √R_eff))^(2/5),   τ = δ_s / v*,
# the overlap x = δ/δ_s obeys  x'' = -x^{3/2} - Γ x^{1/2} x',  x(0) = 0, x'(0) = 1,
# with Γ = √R_eff δ_s^{3/2} γ_n / v*. The collision ends when x returns to 0 (no clipping), or
# when the normal force first vanishes, x + Γ x' = 0 (``limit_damping``: the force stays zero
# and the spheres separate at constant speed).


def hertz_collision(gamma: float, limit_damping: bool = False) -> tuple[float, float]:
    """Restitution and contact duration of the dimensionless Hertz collision.

    .. math:: x'' = -x^{3/2} - \\Gamma x^{1/2} x', \\quad x(0)=0,\\ x'(0)=1

    Parameters
    ----------
    gamma : float
        Dimensionless damping [-],
        :math:`\\Gamma = \\sqrt{R_\\mathrm{eff}}\\,\\delta_s^{3/2}\\gamma_n/v^*`
        (docs/theory.md §8.2).
    limit_damping : bool
        End the contact when the normal force would become attractive (LAMMPS
        ``limit_damping``) instead of when the overlap vanishes.

    Returns
    -------
    e : float
        Restitution coefficient, :math:`-x'` at the end of the contact [-].
    s_c : float
        Contact duration in units of :math:`\\tau = \\delta_s/v^*` [-].
    """
    if gamma < 0:
        raise ValueError(f"gamma must be >= 0, got {gamma}")

    def rhs(_s: float, y: np.ndarray) -> list[float]:
        x = max(y[0], 0.0)
        return [y[1], -(x**1.5) - gamma * math.sqrt(x) * y[1]]

    def overlap_gone(_s: float, y: np.ndarray) -> float:
        return y[0]

    def force_gone(_s: float, y: np.ndarray) -> float:
        return y[0] + gamma * y[1]

    event = force_gone if limit_damping else overlap_gone
    event.terminal = True
    event.direction = -1
    # start just inside the contact (x = x'·s for a tiny s) so the event is not triggered at 0
    s0 = 1e-9
    sol = solve_ivp(
        rhs, (s0, 50.0), [s0, 1.0], events=event, rtol=1e-11, atol=1e-13, method="DOP853"
    )
    if not sol.success or len(sol.t_events[0]) == 0:
        raise RuntimeError(f"Hertz collision integration failed: {sol.message}")
    return float(-sol.y_events[0][0][1]), float(sol.t_events[0][0])


def hertz_restitution(
    k_n: float,
    gamma_n: float,
    m_eff: float,
    r_eff: float,
    v: float | np.ndarray,
    limit_damping: bool = False,
) -> float | np.ndarray:
    """Restitution coefficient of ``gran/hertz/history`` at impact speed ``v``.

    .. math:: e = e(\\Gamma),\\quad \\Gamma = \\frac{\\sqrt{R_\\mathrm{eff}}\\,\\delta_s^{3/2}
       \\gamma_n}{v} \\propto v^{1/5},\\quad
       \\delta_s = \\left(\\frac{m_\\mathrm{eff} v^2}{k_n\\sqrt{R_\\mathrm{eff}}}\\right)^{2/5}

    (docs/theory.md §8.2). Parameters in lj units: ``k_n`` [m1 g/d²], ``gamma_n``
    [sqrt(g/d)/d], ``m_eff`` [m1], ``r_eff`` [d], ``v`` [sqrt(g d)].
    """
    vs = np.atleast_1d(np.asarray(v, dtype=float))
    out = np.empty_like(vs)
    for i, vi in enumerate(vs):
        gamma = _hertz_gamma_dimless(k_n, gamma_n, m_eff, r_eff, vi)
        out[i] = hertz_collision(gamma, limit_damping)[0]
    return float(out[0]) if np.ndim(v) == 0 else out


def hertz_contact_time(
    k_n: float, gamma_n: float, m_eff: float, r_eff: float, v: float, limit_damping: bool = False
) -> float:
    """Contact duration of ``gran/hertz/history`` at impact speed ``v`` [sqrt(d/g)].

    .. math:: t_c = s_c(\\Gamma)\\,\\delta_s/v \\propto v^{-1/5}

    The fastest impact gives the shortest contact, so the timestep is checked at the
    largest expected impact speed.
    """
    delta_s = _hertz_delta_s(k_n, m_eff, r_eff, v)
    s_c = hertz_collision(_hertz_gamma_dimless(k_n, gamma_n, m_eff, r_eff, v), limit_damping)[1]
    return s_c * delta_s / v


def hertz_gamma_n(
    k_n: float,
    e: float,
    m_eff: float,
    r_eff: float,
    v_ref: float,
    limit_damping: bool = False,
) -> float:
    """``gamma_n`` of ``gran/hertz/history`` that gives restitution ``e`` at speed ``v_ref``.

    .. math:: \\gamma_n = \\frac{\\Gamma(e)\\,v^*}{\\sqrt{R_\\mathrm{eff}}\\,\\delta_s^{3/2}}

    with :math:`\\Gamma(e)` the root of :func:`hertz_collision` (Γ = 0.3181 for e = 0.7,
    0.3309 with ``limit_damping``; docs/theory.md §8.2). Choose :math:`v^* \\approx \\sqrt{3T/m}`
    from the flow's temperature. The calibration holds for one pair (``m_eff``, ``r_eff``);
    other pairs and other speeds get other restitution coefficients (docs/theory.md §11), which
    :func:`pair_table` reports.
    """
    _check_e(e)
    # e(Γ) falls monotonically from 1 at Γ = 0 to 0.02 (0.13 with limit_damping) at Γ = 3
    e_min = hertz_collision(3.0, limit_damping)[0]
    if e < e_min:
        raise ValueError(f"e = {e} is below the range calibrated here (e >= {e_min:.3f})")
    gamma = brentq(lambda g: hertz_collision(g, limit_damping)[0] - e, 1e-6, 3.0, xtol=1e-12)
    delta_s = _hertz_delta_s(k_n, m_eff, r_eff, v_ref)
    return gamma * v_ref / (math.sqrt(r_eff) * delta_s**1.5)


def hertz_stiffness_matching_hooke(k_hooke: float, r_eff: float, delta_ref: float) -> float:
    """Hertz ``Kn`` whose tangent stiffness equals a Hooke stiffness at overlap ``delta_ref``.

    .. math:: \\frac{dF}{d\\delta} = \\tfrac32 K_n\\sqrt{R_\\mathrm{eff}\\delta^*} = k_1
       \\;\\Rightarrow\\; K_n = \\frac{k_1}{1.5\\sqrt{R_\\mathrm{eff}\\delta^*}}

    (docs/theory.md §8.2).
    """
    return k_hooke / (1.5 * math.sqrt(r_eff * delta_ref))


def _hertz_delta_s(k_n: float, m_eff: float, r_eff: float, v: float) -> float:
    return (m_eff * v**2 / (k_n * math.sqrt(r_eff))) ** 0.4


def _hertz_gamma_dimless(k_n: float, gamma_n: float, m_eff: float, r_eff: float, v: float) -> float:
    return math.sqrt(r_eff) * _hertz_delta_s(k_n, m_eff, r_eff, v) ** 1.5 * gamma_n / v


def _check_e(e: float) -> None:
    if not 0.0 < e < 1.0:
        raise ValueError(f"restitution coefficient must lie in (0, 1), got {e}")


# --- pairs and timestep --------------------------------------------------------------------


@dataclass(frozen=True)
class PairContact:
    """One interacting pair of the chute, with its contact properties (lj units).

    Attributes
    ----------
    name : str
        ``"1-1"``, ``"1-2"``, ``"2-2"``, ``"1-base"``, ``"2-base"``, ``"base-base"``.
    m_eff : float
        Reduced mass [m1]; a frozen base partner counts as infinitely heavy (docs/theory.md §11).
    r_eff : float
        Reduced radius [d].
    contact_time : float
        Shortest contact duration [sqrt(d/g)] (Hertz: at the largest impact speed ``v_max``).
    restitution : float
        Restitution at the reference speed (exactly ``e`` for Hooke).
    """

    name: str
    m_eff: float
    r_eff: float
    contact_time: float
    restitution: float


def pair_table(
    model: str,
    *,
    k_n: float,
    e: float,
    diameters: tuple[float, float, float],
    masses: tuple[float, float, float],
    gamma_n: float | None = None,
    v_ref: float = 1.0,
    v_max: float = 3.0,
    include_base_base: bool = False,
    limit_damping: bool = False,
) -> list[PairContact]:
    """Contact properties of every pair of the binary chute.

    Hooke (docs/theory.md §8.1): :math:`t_c = \\sqrt{\\pi^2+\\ln^2 e}\\sqrt{m_\\mathrm{eff}/k_n}`
    (with ``limit_damping``: the shorter force pulse of :func:`hooke_force_duration` for the
    coefficient :func:`hooke_coefficient` that realises ``e``);
    Hertz (§8.2): :math:`t_c = s_c(\\Gamma)\\delta_s/v` at ``v_max`` and e(Γ) at ``v_ref``.

    Parameters
    ----------
    model : {"hooke", "hertz"}
        Normal-force model.
    k_n : float
        Normal stiffness [m1 g/d] (Hooke) or [m1 g/d²] (Hertz).
    e : float
        Configured restitution coefficient [-].
    diameters, masses : tuple of float
        Of species 1, 2 and the base beads [d], [m1]. The base mass matters only for the
        ``base-base`` pair (while the base pile settles, before it is frozen).
    gamma_n : float, optional
        Hertz damping [sqrt(g/d)/d]; required for ``"hertz"``.
    v_ref, v_max : float
        Hertz reference and largest impact speeds [sqrt(g d)].
    include_base_base : bool
        Also list the base-base pair (for the settling of the base pile).
    limit_damping : bool
        The normal force is clipped at zero (LAMMPS ``limit_damping``); ``e`` is then the
        realised restitution (Hooke) and the Hertz calibration uses the clipped collision.

    Returns
    -------
    list of PairContact
    """
    check_model(model)
    if model == "hertz" and gamma_n is None:
        raise ValueError("gamma_n is required for the Hertz model")
    d1, d2, db = diameters
    m1, m2, mb = masses
    combos = [
        ("1-1", d1, d1, m1, m1),
        ("1-2", d1, d2, m1, m2),
        ("2-2", d2, d2, m2, m2),
        ("1-base", d1, db, m1, None),
        ("2-base", d2, db, m2, None),
    ]
    if include_base_base:
        combos.append(("base-base", db, db, mb, mb))
    out = []
    for name, da, dbb, ma, mb_ in combos:
        m_eff = effective_mass(ma, mb_)
        r_eff = effective_radius(da / 2.0, dbb / 2.0)
        if model == "hooke":
            t_c = hooke_force_duration(
                k_n, hooke_coefficient(e, limit_damping), m_eff, limit_damping
            )
            e_ref = e
        else:
            t_c = hertz_contact_time(k_n, gamma_n, m_eff, r_eff, v_max, limit_damping)
            e_ref = float(hertz_restitution(k_n, gamma_n, m_eff, r_eff, v_ref, limit_damping))
        out.append(PairContact(name, m_eff, r_eff, t_c, e_ref))
    return out


def timestep_from_contact_time(contact_time: float, steps_per_contact: float = 50.0) -> float:
    """Timestep that resolves the shortest contact with ``steps_per_contact`` steps.

    .. math:: \\Delta t = t_{c,\\min}/50

    dt = t_c/50 reproduces the restitution coefficient within 0.6 % (docs/theory.md §11).
    """
    if contact_time <= 0 or steps_per_contact <= 0:
        raise ValueError("contact_time and steps_per_contact must be positive")
    return contact_time / steps_per_contact


def check_timestep(dt: float, contact_time: float, steps_per_contact: float = 50.0) -> float:
    """Raise if ``dt`` resolves the shortest contact with fewer than ``steps_per_contact`` steps.

    .. math:: \\Delta t \\le t_{c,\\min}/50

    Returns
    -------
    float
        The number of steps per shortest contact, :math:`t_{c,\\min}/\\Delta t`.

    Raises
    ------
    ValueError
        If :math:`\\Delta t > t_{c,\\min}/\\mathrm{steps\\_per\\_contact}`.
    """
    if dt <= 0:
        raise ValueError(f"timestep must be positive, got {dt}")
    limit = timestep_from_contact_time(contact_time, steps_per_contact)
    if dt > limit * (1.0 + 1e-12):
        raise ValueError(
            f"timestep {dt:.6g} is too large: the shortest contact lasts {contact_time:.6g}, "
            f"so dt must be <= t_c/{steps_per_contact:g} = {limit:.6g}"
        )
    return contact_time / dt
