r"""Homogeneous cooling state (HCS) of a binary mixture of inelastic hard spheres, by EDMD.

A fully periodic box without gravity (:class:`hardspheres.edmd.EDMDSystem`) cools freely. After
a transient of a few collision times the velocity distribution of each species is a fixed
function of :math:`\mathbf v/\sqrt{T(t)}`: the partial temperatures
:math:`T_i = m_i\langle|\mathbf v-\mathbf u|^2\rangle_i/3` both decay while their ratio
:math:`T_1/T_2` stays constant, and the mixture temperature
:math:`T = x_1 T_1 + x_2 T_2` (:math:`x_i = N_i/N`) follows

.. math::

    \frac{dT}{dt} = -\zeta\,T, \qquad \zeta = \zeta^{*}\sqrt{T},

with :math:`\zeta^{*}` a constant of the state (hard spheres have no energy scale, so
:math:`\zeta\propto\sqrt T`; Haff, J. Fluid Mech. 134, 401 (1983)). Integrated,
:math:`T^{-1/2}(t) = T^{-1/2}(t_0) + \zeta^{*}(t-t_0)/2`: the reduced cooling rate is twice the
slope of :math:`T^{-1/2}` against t. The same state in collision units: with
:math:`c(t)` the collisions per particle (each pair collision counts for both partners) and
:math:`\omega = dc/dt = \omega^{*}\sqrt T` the collision frequency,
:math:`d\ln T/dc = -\zeta/\omega`, a constant; for a Maxwellian monodisperse gas
:math:`\zeta/\omega = (1-e^2)/3` (the rate of :func:`hardspheres.edmd.haff_temperature`).

The theory these measurements test is the Enskog equation in the Maxwellian (leading Sonine)
approximation of Garzó & Dufty, Phys. Rev. E 60, 5706 (1999): :math:`\zeta^{*}` is
:math:`\zeta_0` at T = 1, and :math:`T_1/T_2` follows from :math:`\zeta_1 = \zeta_2`. It lives
in ``theory``, which an engine package must not import (docs/architecture.md): the comparison
is made by the caller, who passes the theory function to :func:`temperature_ratio_table`
(the tests in tests/hardspheres/test_hcs.py and the command in docs/hcs.md do).

Estimator
---------
Several short runs from independent seeds (:func:`cooling_ensemble`), each started from an
elastic equilibrium fluid (:func:`binary_periodic_system`), each giving one estimate of
:math:`T_1/T_2`, :math:`\zeta^{*}` and :math:`\zeta/\omega` from its post-transient part
(:func:`measure_cooling`); the standard error is that of the mean of the run estimates. The
runs are independent by construction, so no correlation time has to be estimated (the heavy
species of a mass-disparate mixture exchanges energy slowly: :math:`T_1/T` is correlated over
5-10 collisions per particle, and a single run of 80 collisions holds only a handful of
independent blocks), and every run is short, so the long-wavelength shear fluctuations, which
grow in the HCS (Goldhirsch & Zanetti, Phys. Rev. Lett. 70, 1619 (1993); McNamara & Young,
Phys. Rev. E 53, 5089 (1996)), stay near their small-box level. A single run also reports a
block error (blocks of at least five integrated autocorrelation times of :math:`T_1/T`), a
check of the ensemble error.

Temperatures about the local flow
---------------------------------
Kinetic theory defines :math:`T_i` about the local flow velocity :math:`\mathbf u(\mathbf r)`.
In a periodic box the HCS carries collective flow fluctuations enhanced by inelasticity
(van Noije, Ernst, Brito & Orza, Phys. Rev. Lett. 79, 411 (1997)), growing with the box size
towards the critical size of the shearing instability. A flow common to both species adds
:math:`m_i\langle u^2\rangle/3` to a temperature taken about the global mean velocity: more to
the heavier species, so that :math:`T_1/T_2` about the mean velocity drifts away from 1 with
N (e = 0.7, m1/m2 = 2.9, ν = 0.1: 1.188, 1.195, 1.225, 1.276 at N = 250, 500, 1000, 2000;
docs/hcs.md). The flow is measured on a grid of cells (about 20 particles each): the kinetic
energy of the cell centre-of-mass motions, :math:`E_{\rm flow} = \sum_c|\mathbf P_c|^2/(2M_c)`,
minus its value for independent Maxwellian velocities,
:math:`\langle E_{\rm flow}\rangle_0 = \tfrac32(n_c-1)\,\bar T_m` (:math:`n_c` occupied cells,
:math:`\bar T_m = \sum_i N_i m_i T_i/\sum_i N_i m_i`), gives the mean square collective flow
:math:`\langle u^2\rangle = 2(E_{\rm flow}-\langle E_{\rm flow}\rangle_0)/M` (M the total
mass), and the local temperatures are

.. math::

    T_i^{\rm loc} = T_i - \frac{m_i\langle u^2\rangle}{3},\qquad
    T^{\rm loc} = x_1T_1^{\rm loc} + x_2T_2^{\rm loc}.

With them the ratio drifts far less (1.181, 1.177, 1.193, 1.208 in the example: flat within
the error bars up to N = 500, where the collective flow holds under 3 % of the kinetic
energy): the estimates (``ratio``, ``cooling_rate``, ...) use them; the values about the global
mean velocity are kept (``ratio_global``, ``cooling_rate_global``). The cells miss the flow on
scales below their size, so the correction is a lower bound, and boxes must stay small enough
that it remains a small correction; ``flow_fraction``
(:math:`M\langle u^2\rangle/(3NT)`, the collective share of the kinetic energy) and
``flow_excess`` (:math:`E_{\rm flow}/\langle E_{\rm flow}\rangle_0`, about 1 in a homogeneous
state, growing without bound once vortices form) say how homogeneous the state stayed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from granseg.stats import integrated_autocorrelation_time
from hardspheres.edmd import EDMDSystem

__all__ = [
    "HCSState",
    "CoolingRun",
    "CoolingEnsemble",
    "binary_periodic_system",
    "measure_cooling",
    "cooling_ensemble",
    "temperature_ratio_table",
    "table_markdown",
    "DEFAULT_STATES",
    "PRECISE_SETTINGS",
]


# --------------------------------------------------------------------------- the start
def _box_length(n_i: np.ndarray, radii: np.ndarray, volume_fraction: float) -> float:
    solid = 4.0 / 3.0 * math.pi * float(np.sum(n_i * radii**3))
    return (solid / volume_fraction) ** (1.0 / 3.0)


def _random_sequential_insertion(
    rad: np.ndarray, L: float, rng: np.random.Generator, max_tries: int = 10_000
) -> np.ndarray:
    """Non-overlapping centres in a periodic cube, largest spheres first (minimum image)."""
    n = rad.size
    pos = np.empty((n, 3))
    order = np.argsort(-rad, kind="stable")
    placed = np.zeros(0, dtype=np.int64)
    for i in order:
        for _ in range(max_tries):
            p = rng.uniform(0.0, L, 3)
            if placed.size:
                d = pos[placed] - p
                d -= L * np.round(d / L)
                if np.any(np.einsum("ij,ij->i", d, d) < (rad[placed] + rad[i]) ** 2):
                    continue
            pos[i] = p
            placed = np.append(placed, i)
            break
        else:
            raise RuntimeError(
                f"random sequential insertion failed after {max_tries} tries "
                f"({placed.size} of {n} placed): volume fraction too high"
            )
    return pos


def binary_periodic_system(
    n_particles: int,
    x1: float,
    volume_fraction: float,
    radii: Sequence[float],
    masses: Sequence[float],
    restitution: float | Sequence[Sequence[float]],
    seed: int,
    temperature: float = 1.0,
    *,
    melt: float = 10.0,
) -> EDMDSystem:
    r"""A binary hard-sphere fluid in a periodic cube without gravity, ready to cool.

    The centres are placed by random sequential insertion (the larger species first) in a cube of
    side :math:`L = [\tfrac43\pi\sum_i N_i R_i^3/\nu]^{1/3}`; the velocities are drawn from a
    Maxwellian, shifted to zero momentum per species and scaled so that each species has exactly
    :math:`T_i` = ``temperature``. An insertion start has no pairs near contact, so its
    collision rate lags the equilibrium (Enskog) value; the fluid is therefore first run
    elastically for ``melt`` collisions per particle (energy conserved, so T stays
    ``temperature``; the species temperatures then fluctuate about it by
    :math:`\sim\sqrt{2/(3N_i)}`), and the restitution switched on afterwards.

    Parameters
    ----------
    n_particles : int
        N = N1 + N2.
    x1 : float
        Number fraction of species 1; N1 = round(x1 N). Either species may be absent; one
        that is present needs at least 2 particles (zero momentum per species).
    volume_fraction : float
        Solid volume fraction ν [-] (≤ 0.3: the insertion start saturates near 0.38).
    radii, masses : sequence of 2 floats
        Radius [R1] and mass [m1] of species 1 and 2 (species 1: 1 and 1 in the project's units).
    restitution : float or 2x2 array
        Coefficients of normal restitution e_ij [-].
    seed : int
        Seed of :func:`numpy.random.default_rng` (positions, then velocities).
    temperature : float
        Initial T of both species [m1 g R1].
    melt : float
        Elastic collisions per particle run before the restitution is switched on (0: none).

    Returns
    -------
    hardspheres.edmd.EDMDSystem
        Particles 0..N1-1 are species 1 (index 0), the rest species 2 (index 1); statistics
        reset, clock at the end of the melt.

    Examples
    --------
    >>> s = binary_periodic_system(60, 0.5, 0.1, (1.0, 0.5), (1.0, 0.125), 0.9, seed=1)
    >>> s.n, int(s.species.sum()), round(s.temperature(), 9)
    (60, 30, 1.0)
    """
    n = int(n_particles)
    if n < 2:
        raise ValueError("n_particles must be at least 2")
    if not 0.0 <= x1 <= 1.0:
        raise ValueError("x1 must lie in [0, 1]")
    if not 0.0 < volume_fraction < 0.35:
        raise ValueError("volume_fraction must lie in (0, 0.35) for the insertion start")
    if temperature <= 0.0:
        raise ValueError("temperature must be positive")
    radii_a = np.asarray(radii, dtype=np.float64)
    masses_a = np.asarray(masses, dtype=np.float64)
    if radii_a.shape != (2,) or masses_a.shape != (2,):
        raise ValueError("radii and masses need 2 values each")
    n1 = int(round(x1 * n))
    n_i = np.array([n1, n - n1])
    if np.any(n_i == 1):
        raise ValueError("a species present needs at least 2 particles")
    species = np.repeat(np.array([0, 1], dtype=np.int64), n_i)
    rad = radii_a[species]
    mass = masses_a[species]
    L = _box_length(n_i, radii_a, volume_fraction)
    rng = np.random.default_rng(seed)
    pos = _random_sequential_insertion(rad, L, rng)
    vel = rng.normal(size=(n, 3)) * np.sqrt(temperature / mass)[:, None]
    for s in (0, 1):
        sel = species == s
        if sel.any():
            vel[sel] -= vel[sel].mean(axis=0)
            t_s = np.sum(mass[sel, None] * vel[sel] ** 2) / (3.0 * sel.sum())
            vel[sel] *= math.sqrt(temperature / t_s)
    system = EDMDSystem(
        pos,
        vel,
        rad,
        mass,
        species,
        np.array([[0.0, L]] * 3),
        periodic=(True, True, True),
        restitution=restitution,
    )
    if melt > 0:
        e = system.epp.copy()
        system.set_restitution(1.0)
        system.run(n_events=max(1, int(round(melt * n / 2))))
        system.set_restitution(e)
    system.reset_stats()
    return system


# --------------------------------------------------------------------------- one run
def _species_temperatures(system: EDMDSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T1, T2) about the mass-averaged velocity (NaN for an absent species), positions, c."""
    pos, v = system.state_at_time()
    m = system.mass
    u = np.sum(m[:, None] * v, axis=0) / m.sum()
    c = v - u
    e2 = m * np.einsum("ij,ij->i", c, c)
    n_s = np.bincount(system.species, minlength=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_s = np.bincount(system.species, weights=e2, minlength=2) / (3.0 * n_s)
    return t_s, pos, c


def _flow_excess(
    system: EDMDSystem, pos: np.ndarray, c: np.ndarray, t_s: np.ndarray, m_c: int
) -> tuple[float, float]:
    """Cell centre-of-mass flow: (E_flow / E_flow0, 2 (E_flow - E_flow0) / M) (module docstring).

    The second value estimates the mean square :math:`\\langle u^2\\rangle` of a collective
    flow field resolved by the cells, per unit mass.
    """
    lo = system.box[:, 0]
    L = system.box[:, 1] - system.box[:, 0]
    ijk = np.clip(np.floor((pos - lo) / L * m_c).astype(np.int64), 0, m_c - 1)
    cell = (ijk[:, 0] * m_c + ijk[:, 1]) * m_c + ijk[:, 2]
    m = system.mass
    n_cells = m_c**3
    mass_c = np.bincount(cell, weights=m, minlength=n_cells)
    p_c = np.stack([np.bincount(cell, weights=m * c[:, d], minlength=n_cells) for d in range(3)])
    occ = mass_c > 0
    e_flow = 0.5 * np.sum(np.sum(p_c[:, occ] ** 2, axis=0) / mass_c[occ])
    n_s = np.bincount(system.species, minlength=2)
    m_s = np.bincount(system.species, weights=m, minlength=2)  # N_i m_i
    present = n_s > 0
    t_mass = np.sum(m_s[present] * t_s[present]) / np.sum(m_s[present])
    e_flow0 = 1.5 * (int(occ.sum()) - 1) * t_mass
    if not e_flow0 > 0:
        return float("nan"), float("nan")
    return float(e_flow / e_flow0), float(2.0 * (e_flow - e_flow0) / m.sum())


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of y on x."""
    xm = x - x.mean()
    return float(np.sum(xm * (y - y.mean())) / np.sum(xm * xm))


@dataclass(frozen=True)
class CoolingRun:
    r"""Time series and estimates of one free-cooling run (:func:`measure_cooling`).

    Temperatures are about the global mean velocity; the estimates use the local ones,
    :math:`T_i - m_i\langle u^2\rangle/3` (module docstring), except the ``*_global`` ones.

    Attributes
    ----------
    seed : int or None
        Seed the system was built with (as passed to :func:`measure_cooling`).
    n_particles : tuple of int
        (N1, N2).
    volume_fraction : float
        ν of the box [-].
    number_densities : tuple of float
        (n1, n2) = N_i/V [R1^-3].
    time : numpy.ndarray, shape (S+1,)
        Sample times, counted from the start of the measurement [√(R1/g)].
    collisions : numpy.ndarray, shape (S+1,)
        Collisions per particle c since the start (a pair collision counts for both partners).
    species_collisions : numpy.ndarray, shape (S+1, 2)
        Collisions per particle of each species since the start (NaN for an absent species).
    temperature : numpy.ndarray, shape (S+1,)
        Mixture temperature T = x1 T1 + x2 T2 about the mean velocity [m1 g R1].
    temperatures : numpy.ndarray, shape (S+1, 2)
        T1, T2 about the mean velocity [m1 g R1].
    flow_u2 : numpy.ndarray, shape (S+1,)
        :math:`\langle u^2\rangle`, the mean square collective flow resolved by the cells
        (thermal noise subtracted, so it can be slightly negative) [g R1].
    flow_fraction : numpy.ndarray, shape (S+1,)
        :math:`M\langle u^2\rangle/(3NT)`, the share of the kinetic energy in that flow.
    flow_excess : numpy.ndarray, shape (S+1,)
        :math:`E_{\rm flow}/\langle E_{\rm flow}\rangle_0`; about 1 while the state is
        homogeneous.
    first_sample : int
        Index of the first post-transient sample used by the estimates.
    ratio, ratio_se : float
        :math:`T_1/T_2 = \langle T_1^{\rm loc}/T^{\rm loc}\rangle/
        \langle T_2^{\rm loc}/T^{\rm loc}\rangle` over the post-transient samples, and its
        block standard error (NaN with fewer than 2 blocks or one species).
    ratio_global : float
        The same with the temperatures about the global mean velocity.
    ratio_flow_shift : float
        ``ratio_global - ratio``.
    cooling_rate, cooling_rate_se : float
        :math:`\zeta^{*} = \zeta/\sqrt T`: twice the least-squares slope of
        :math:`(T^{\rm loc})^{-1/2}` against t, and its block standard error
        [(g/R1)^{1/2} (m1 g R1)^{-1/2}].
    cooling_rate_global : float
        The same from T.
    cooling_per_collision : float
        :math:`\zeta/\omega = -d\ln T^{\rm loc}/dc` (least-squares slope) [-].
    collision_rate : float
        :math:`\omega^{*} = \omega/\sqrt T = \Delta c/\int\sqrt{T^{\rm loc}}\,dt` over the
        post-transient part (trapezoidal integral over the samples).
    ratio_tau : float
        Integrated autocorrelation time of :math:`T_1^{\rm loc}/T^{\rm loc}` in samples
        (statistical inefficiency, :func:`granseg.stats.integrated_autocorrelation_time`); NaN
        for a single species.
    n_blocks : int
        Blocks of the block errors (each at least 5 ``ratio_tau`` samples long).
    """

    seed: int | None
    n_particles: tuple[int, int]
    volume_fraction: float
    number_densities: tuple[float, float]
    time: np.ndarray
    collisions: np.ndarray
    species_collisions: np.ndarray
    temperature: np.ndarray
    temperatures: np.ndarray
    flow_u2: np.ndarray
    flow_fraction: np.ndarray
    flow_excess: np.ndarray
    first_sample: int
    ratio: float
    ratio_se: float
    ratio_global: float
    ratio_flow_shift: float
    cooling_rate: float
    cooling_rate_se: float
    cooling_rate_global: float
    cooling_per_collision: float
    collision_rate: float
    ratio_tau: float
    n_blocks: int


def measure_cooling(
    system: EDMDSystem,
    collisions_per_particle: float,
    samples: int,
    discard_fraction: float = 0.25,
    *,
    seed: int | None = None,
    cells_per_axis: int | None = None,
) -> CoolingRun:
    r"""Let ``system`` cool freely and measure :math:`T_1/T_2` and the cooling rate.

    The system is advanced by ``collisions_per_particle`` collisions per particle in
    ``samples`` equal steps of :math:`cN/(2S)` pair collisions each; T1, T2, T, the collision
    counts and the cell flow are sampled at the start and after every step. The first
    ``discard_fraction`` of the samples (the relaxation from the elastic start: a few collision
    times for :math:`T_1/T_2` of similar species, 10-15 collisions per particle at
    m1/m2 = 8) is left out of the estimates (with :math:`T_i`, T the local temperatures of the
    module docstring):

    .. math::

        \frac{T_1}{T_2} = \frac{\langle T_1/T\rangle}{\langle T_2/T\rangle},\qquad
        \zeta^{*} = 2\,\frac{d\,T^{-1/2}}{dt},\qquad
        \frac{\zeta}{\omega} = -\frac{d\ln T}{dc},\qquad
        \omega^{*} = \frac{\Delta c}{\int\sqrt T\,dt}.

    The ratio of the means of the scaled temperatures :math:`T_i/T` (bounded and stationary in
    the HCS) has a bias of order 1/(N × independent samples); the mean of the instantaneous
    ratio :math:`T_1/T_2` would carry a bias :math:`\approx 2/(3N_2)` from the fluctuations of
    :math:`T_2`, comparable to the error bar. Block errors use
    :math:`n_b = \min(32, \lfloor n/(5\tau)\rfloor)` contiguous blocks of the n post-transient
    samples, τ the integrated autocorrelation time of :math:`T_1/T` (each block's
    :math:`\zeta^{*}` is the slope within the block).

    Parameters
    ----------
    system : hardspheres.edmd.EDMDSystem
        A periodic system without gravity (e.g. from :func:`binary_periodic_system`); it is
        advanced in place.
    collisions_per_particle : float
        Length of the run in collisions per particle.
    samples : int
        Number of sampling steps S (S + 1 samples with the start), at least 8.
    discard_fraction : float
        Fraction of the samples discarded as transient, in [0, 1).
    seed : int, optional
        The seed the system was built with, recorded in the result.
    cells_per_axis : int, optional
        Cells per axis of the flow grid; default: about 20 particles per cell, at least 2 per
        axis.

    Returns
    -------
    CoolingRun
        The time series and the estimates.

    Examples
    --------
    >>> s = binary_periodic_system(200, 0.5, 0.1, (1.0, 1.0), (1.0, 0.5), 0.8, seed=3)
    >>> r = measure_cooling(s, 20, 40, seed=3)
    >>> r.seed, r.temperature.shape, bool(r.temperature[-1] < 0.2 * r.temperature[0])
    (3, (41,), True)
    """
    if not all(system.periodic) or np.any(system.gravity != 0.0):
        raise ValueError("the HCS needs a fully periodic box without gravity")
    if samples < 8:
        raise ValueError("samples must be at least 8")
    if not 0.0 <= discard_fraction < 1.0:
        raise ValueError("discard_fraction must lie in [0, 1)")
    n = system.n
    per_step = max(1, int(round(collisions_per_particle * n / (2.0 * samples))))
    m_c = (
        max(2, int(round((n / 20.0) ** (1.0 / 3.0))))
        if cells_per_axis is None
        else int(cells_per_axis)
    )
    n_s = np.bincount(system.species, minlength=2)
    two = bool(np.all(n_s > 0))
    x = n_s / n
    masses = np.array([system.mass[system.species == s][0] if n_s[s] else 0.0 for s in (0, 1)])
    volume = system.volume()
    cnt0 = system.cnt.copy()
    t0 = system.time
    rows_t, rows_c, rows_cs, rows_ts, rows_flow = [], [], [], [], []
    for k in range(samples + 1):
        if k:
            system.run(n_events=per_step)
        t_s, pos, c = _species_temperatures(system)
        dc = system.cnt - cnt0
        with np.errstate(invalid="ignore", divide="ignore"):
            cs = np.bincount(system.species, weights=dc, minlength=2) / n_s
        rows_t.append(system.time - t0)
        rows_c.append(dc.sum() / n)
        rows_cs.append(cs)
        rows_ts.append(t_s)
        rows_flow.append(_flow_excess(system, pos, c, t_s, m_c))
    time = np.array(rows_t)
    coll = np.array(rows_c)
    temps = np.array(rows_ts)
    flow = np.array(rows_flow)
    temp = np.nansum(temps * x, axis=1)
    u2 = flow[:, 1]
    temps_loc = temps - masses * u2[:, None] / 3.0
    temp_loc = np.nansum(temps_loc * x, axis=1)
    k0 = min(int(math.ceil(discard_fraction * (samples + 1))), samples - 7)
    post = slice(k0, None)
    th = temps_loc[post] / temp_loc[post, None]  # T_i / T, local
    th_g = temps[post] / temp[post, None]
    ratio = float(np.mean(th[:, 0]) / np.mean(th[:, 1])) if two else 1.0
    ratio_g = float(np.mean(th_g[:, 0]) / np.mean(th_g[:, 1])) if two else 1.0
    tp, Tp, cp = time[post], temp_loc[post], coll[post]
    zeta = 2.0 * _slope(tp, Tp**-0.5)
    per_coll = -_slope(cp, np.log(Tp))
    sqrt_int = float(np.sum(0.5 * (np.sqrt(Tp[1:]) + np.sqrt(Tp[:-1])) * np.diff(tp)))
    omega = float((cp[-1] - cp[0]) / sqrt_int)
    n_post = len(tp)
    tau = integrated_autocorrelation_time(th[:, 0])[0] if two else float("nan")
    tau_b = max(1.0, tau) if math.isfinite(tau) else 1.0
    n_blocks = int(min(32, n_post // (5.0 * tau_b)))
    ratio_se = zeta_se = float("nan")
    if n_blocks >= 2:
        idx = np.array_split(np.arange(n_post), n_blocks)
        if two:
            rb = np.array([th[i, 0].mean() / th[i, 1].mean() for i in idx])
            ratio_se = float(np.std(rb, ddof=1) / math.sqrt(n_blocks))
        zb = np.array([2.0 * _slope(tp[i], Tp[i] ** -0.5) for i in idx if len(i) > 1])
        if zb.size >= 2:
            zeta_se = float(np.std(zb, ddof=1) / math.sqrt(zb.size))
    return CoolingRun(
        seed=seed,
        n_particles=(int(n_s[0]), int(n_s[1])),
        volume_fraction=float(4.0 / 3.0 * math.pi * np.sum(system.radius**3) / volume),
        number_densities=(float(n_s[0] / volume), float(n_s[1] / volume)),
        time=time,
        collisions=coll,
        species_collisions=np.array(rows_cs),
        temperature=temp,
        temperatures=temps,
        flow_u2=u2,
        flow_fraction=system.mass.sum() * u2 / (3.0 * n * temp),
        flow_excess=flow[:, 0],
        first_sample=k0,
        ratio=ratio,
        ratio_se=ratio_se,
        ratio_global=ratio_g,
        ratio_flow_shift=ratio_g - ratio,
        cooling_rate=zeta,
        cooling_rate_se=zeta_se,
        cooling_rate_global=2.0 * _slope(tp, temp[post] ** -0.5),
        cooling_per_collision=per_coll,
        collision_rate=omega,
        ratio_tau=float(tau),
        n_blocks=n_blocks,
    )


# --------------------------------------------------------------------------- independent runs
def _mean_se(x: Sequence[float]) -> tuple[float, float]:
    a = np.asarray(x, dtype=float)
    se = float(np.std(a, ddof=1) / math.sqrt(a.size)) if a.size > 1 else float("nan")
    return float(np.mean(a)), se


@dataclass(frozen=True)
class CoolingEnsemble:
    r"""Independent free-cooling runs of one state and their combined estimates.

    Every estimate is the mean over the R runs of the run estimates of :class:`CoolingRun`,
    with the standard error :math:`s/\sqrt R` of independent runs (s the sample standard
    deviation, ddof=1).

    Attributes
    ----------
    seeds : tuple of int
        Seeds of the runs, in order.
    runs : tuple of CoolingRun
        The runs.
    ratio, ratio_se : float
        :math:`T_1/T_2` (local temperatures) and its standard error.
    ratio_block_se : float
        The same error from the runs' block errors, :math:`\sqrt{\sum_r SE_r^2}/R` (NaN when a
        run had fewer than 2 blocks): a check of the block estimate against the ensemble one.
    ratio_global, ratio_global_se : float
        :math:`T_1/T_2` about the global mean velocity and its standard error.
    cooling_rate, cooling_rate_se : float
        :math:`\zeta^{*} = \zeta/\sqrt T` and its standard error.
    cooling_rate_global, cooling_rate_global_se : float
        The same from T about the global mean velocity.
    cooling_per_collision, cooling_per_collision_se : float
        :math:`\zeta/\omega` and its standard error.
    collision_rate, collision_rate_se : float
        :math:`\omega^{*} = \omega/\sqrt T` and its standard error.
    flow_fraction : float
        Largest over the runs of the post-transient mean of :attr:`CoolingRun.flow_fraction`.
    flow_excess : float
        Largest over the runs of the post-transient mean of :attr:`CoolingRun.flow_excess`.
    """

    seeds: tuple[int, ...]
    runs: tuple[CoolingRun, ...]
    ratio: float
    ratio_se: float
    ratio_block_se: float
    ratio_global: float
    ratio_global_se: float
    cooling_rate: float
    cooling_rate_se: float
    cooling_rate_global: float
    cooling_rate_global_se: float
    cooling_per_collision: float
    cooling_per_collision_se: float
    collision_rate: float
    collision_rate_se: float
    flow_fraction: float
    flow_excess: float


def cooling_ensemble(
    n_particles: int,
    x1: float,
    volume_fraction: float,
    radii: Sequence[float],
    masses: Sequence[float],
    restitution: float | Sequence[Sequence[float]],
    seeds: Sequence[int],
    collisions_per_particle: float = 80.0,
    samples: int = 160,
    discard_fraction: float = 0.25,
    *,
    melt: float = 10.0,
    temperature: float = 1.0,
    cells_per_axis: int | None = None,
) -> CoolingEnsemble:
    """Independent HCS runs, one per seed (:func:`binary_periodic_system`, then
    :func:`measure_cooling`), and their combined estimates.

    Parameters
    ----------
    n_particles, x1, volume_fraction, radii, masses, restitution, temperature, melt
        The system, as in :func:`binary_periodic_system`.
    seeds : sequence of int
        One run per seed (at least 2 for an error bar).
    collisions_per_particle, samples, discard_fraction, cells_per_axis
        Each run's measurement, as in :func:`measure_cooling`.

    Returns
    -------
    CoolingEnsemble
    """
    runs = []
    for seed in seeds:
        system = binary_periodic_system(
            n_particles,
            x1,
            volume_fraction,
            radii,
            masses,
            restitution,
            int(seed),
            temperature,
            melt=melt,
        )
        runs.append(
            measure_cooling(
                system,
                collisions_per_particle,
                samples,
                discard_fraction,
                seed=int(seed),
                cells_per_axis=cells_per_axis,
            )
        )

    def est(name: str) -> tuple[float, float]:
        return _mean_se([getattr(r, name) for r in runs])

    def worst(name: str) -> float:
        return float(max(np.mean(getattr(r, name)[r.first_sample :]) for r in runs))

    block = np.array([r.ratio_se for r in runs])
    return CoolingEnsemble(
        seeds=tuple(int(s) for s in seeds),
        runs=tuple(runs),
        ratio=est("ratio")[0],
        ratio_se=est("ratio")[1],
        ratio_block_se=float(np.sqrt(np.sum(block**2)) / len(runs)),
        ratio_global=est("ratio_global")[0],
        ratio_global_se=est("ratio_global")[1],
        cooling_rate=est("cooling_rate")[0],
        cooling_rate_se=est("cooling_rate")[1],
        cooling_rate_global=est("cooling_rate_global")[0],
        cooling_rate_global_se=est("cooling_rate_global")[1],
        cooling_per_collision=est("cooling_per_collision")[0],
        cooling_per_collision_se=est("cooling_per_collision")[1],
        collision_rate=est("collision_rate")[0],
        collision_rate_se=est("collision_rate")[1],
        flow_fraction=worst("flow_fraction"),
        flow_excess=worst("flow_excess"),
    )


# --------------------------------------------------------------------------- states and table
@dataclass(frozen=True)
class HCSState:
    r"""A binary HCS state in the project's units (species 1: radius 1, mass 1).

    Attributes
    ----------
    name : str
        Label of the state.
    restitution : float
        e, the same for all pairs [-].
    mass_ratio : float
        :math:`m_1/m_2` [-].
    size_ratio : float
        :math:`\sigma_1/\sigma_2` [-].
    volume_fraction : float
        ν [-].
    x1 : float
        Number fraction of species 1 [-].
    n_particles : int
        N.
    """

    name: str
    restitution: float
    mass_ratio: float
    size_ratio: float
    volume_fraction: float
    x1: float = 0.5
    n_particles: int = 1000

    @property
    def radii(self) -> tuple[float, float]:
        """(R1, R2) = (1, 1/size_ratio) [R1]."""
        return 1.0, 1.0 / self.size_ratio

    @property
    def masses(self) -> tuple[float, float]:
        """(m1, m2) = (1, 1/mass_ratio) [m1]."""
        return 1.0, 1.0 / self.mass_ratio

    def number_densities(self) -> tuple[float, float]:
        """(n1, n2) of the box :func:`binary_periodic_system` builds [R1^-3].

        Examples
        --------
        >>> s = HCSState("x", 0.9, 1.0, 1.0, 0.1)
        >>> n1, n2 = s.number_densities()
        >>> round(4 / 3 * math.pi * (n1 + n2), 12)
        0.1
        """
        n1 = int(round(self.x1 * self.n_particles))
        n_i = np.array([n1, self.n_particles - n1])
        volume = _box_length(n_i, np.array(self.radii), self.volume_fraction) ** 3
        return float(n_i[0] / volume), float(n_i[1] / volume)

    def ensemble(self, seeds: Sequence[int], **settings: Any) -> CoolingEnsemble:
        """:func:`cooling_ensemble` of this state (``settings``: its keyword arguments)."""
        return cooling_ensemble(
            self.n_particles,
            self.x1,
            self.volume_fraction,
            self.radii,
            self.masses,
            self.restitution,
            seeds,
            **settings,
        )


#: The states of tests/hardspheres/test_hcs.py and docs/hcs.md: both species identical
#: (Haff's cooling rate, T1/T2 = 1) and three binary states with T1/T2 well away from 1. N and
#: ν keep each box well below the size at which the shearing instability sets in.
DEFAULT_STATES: tuple[HCSState, ...] = (
    HCSState("identical e=0.9", 0.9, 1.0, 1.0, 0.1, 0.5, 1000),
    HCSState("heavy-large e=0.9", 0.9, 8.0, 2.0, 0.15, 0.5, 1000),
    HCSState("equal-size e=0.8", 0.8, 0.5, 1.0, 0.1, 0.5, 1000),
    HCSState("same-material e=0.7", 0.7, 2.9, 1.43, 0.1, 0.5, 500),
)

#: Settings of the precise table of docs/hcs.md (arguments of :func:`temperature_ratio_table`).
PRECISE_SETTINGS: dict[str, Any] = dict(
    n_runs=50, collisions_per_particle=80.0, samples=160, discard_fraction=0.25, melt=10.0
)


def temperature_ratio_table(
    states: Sequence[HCSState],
    seed: int,
    *,
    n_runs: int = 10,
    collisions_per_particle: float = 80.0,
    samples: int = 160,
    discard_fraction: float = 0.25,
    melt: float = 10.0,
    theory: Callable[..., Any] | None = None,
) -> pd.DataFrame:
    r"""Measured HCS temperature ratio and cooling rate of several states, beside a theory.

    Each state gets ``n_runs`` independent runs with seeds ``seed, seed + 1, ...``
    (:func:`cooling_ensemble`).

    Parameters
    ----------
    states : sequence of HCSState
        The states (e.g. :data:`DEFAULT_STATES`).
    seed : int
        First seed of every state.
    n_runs, collisions_per_particle, samples, discard_fraction, melt
        As in :func:`cooling_ensemble`.
    theory : callable, optional
        ``theory(n, radii, masses, restitution, T=1.0)`` returning an object with ``.ratio``
        (:math:`T_1/T_2`) and ``.cooling_rate`` (:math:`\zeta_0` at T), e.g.
        ``theory.ghd.homogeneous_cooling_state``; it is called with the number densities of the
        simulated box and T = 1, so that its cooling rate is :math:`\zeta^{*}`. Without it the
        predicted columns are NaN. (Passed in because an engine package does not import
        ``theory``, docs/architecture.md.)

    Returns
    -------
    pandas.DataFrame
        One row per state: ``state``, ``e``, ``m1/m2``, ``sigma1/sigma2``, ``x1``, ``nu``,
        ``N``, ``runs``, ``collisions_per_particle``, ``seeds`` (first-last); ``ratio``,
        ``ratio_se``, ``ratio_block_se``, ``ratio_pred``, ``ratio_dev`` (measured/predicted
        − 1), ``ratio_global``, ``ratio_global_se``; ``zeta`` (:math:`\zeta^{*}`), ``zeta_se``,
        ``zeta_pred``, ``zeta_dev``, ``zeta_global``, ``zeta_global_se``;
        ``zeta_per_collision``, ``zeta_per_collision_se``, ``omega`` (:math:`\omega^{*}`),
        ``omega_se``; ``flow_fraction``, ``flow_excess``.
    """
    rows = []
    seeds = list(range(int(seed), int(seed) + int(n_runs)))
    for st in states:
        ens = st.ensemble(
            seeds,
            collisions_per_particle=collisions_per_particle,
            samples=samples,
            discard_fraction=discard_fraction,
            melt=melt,
        )
        ratio_pred = zeta_pred = float("nan")
        if theory is not None:
            pred = theory(
                np.array(st.number_densities()),
                np.array(st.radii),
                np.array(st.masses),
                st.restitution,
                T=1.0,
            )
            ratio_pred = float(np.asarray(pred.ratio))
            zeta_pred = float(np.asarray(pred.cooling_rate))
        rows.append(
            {
                "state": st.name,
                "e": st.restitution,
                "m1/m2": st.mass_ratio,
                "sigma1/sigma2": st.size_ratio,
                "x1": st.x1,
                "nu": st.volume_fraction,
                "N": st.n_particles,
                "runs": len(seeds),
                "collisions_per_particle": collisions_per_particle,
                "seeds": f"{seeds[0]}-{seeds[-1]}",
                "ratio": ens.ratio,
                "ratio_se": ens.ratio_se,
                "ratio_block_se": ens.ratio_block_se,
                "ratio_pred": ratio_pred,
                "ratio_dev": ens.ratio / ratio_pred - 1.0,
                "ratio_global": ens.ratio_global,
                "ratio_global_se": ens.ratio_global_se,
                "zeta": ens.cooling_rate,
                "zeta_se": ens.cooling_rate_se,
                "zeta_pred": zeta_pred,
                "zeta_dev": ens.cooling_rate / zeta_pred - 1.0,
                "zeta_global": ens.cooling_rate_global,
                "zeta_global_se": ens.cooling_rate_global_se,
                "zeta_per_collision": ens.cooling_per_collision,
                "zeta_per_collision_se": ens.cooling_per_collision_se,
                "omega": ens.collision_rate,
                "omega_se": ens.collision_rate_se,
                "flow_fraction": ens.flow_fraction,
                "flow_excess": ens.flow_excess,
            }
        )
    return pd.DataFrame(rows)


def table_markdown(table: pd.DataFrame) -> str:
    """The main columns of :func:`temperature_ratio_table` as a Markdown table.

    Parameters
    ----------
    table : pandas.DataFrame
        Output of :func:`temperature_ratio_table`.

    Returns
    -------
    str
        Markdown: state, e, m1/m2, σ1/σ2, ν, N, runs × collisions, seeds; T1/T2 (local)
        measured ± SE, predicted, deviation, T1/T2 about the mean velocity; ζ* measured ± SE,
        predicted, deviation; ζ/ω; the largest mean collective-flow share of the energy.
    """
    cols = (
        "state | e | m1/m2 | σ1/σ2 | ν | N | runs × coll./particle | seeds "
        "| T1/T2 measured | T1/T2 predicted | dev. | T1/T2 about mean velocity "
        "| ζ* measured | ζ* predicted | dev. | ζ/ω measured | flow share"
    )
    lines = ["| " + cols + " |", "|" + "---|" * (cols.count("|") + 1)]
    for d in table.to_dict("records"):
        lines.append(
            f"| {d['state']} | {d['e']:g} | {d['m1/m2']:g} | {d['sigma1/sigma2']:g} "
            f"| {d['nu']:g} | {d['N']} | {d['runs']} × {d['collisions_per_particle']:g} "
            f"| {d['seeds']} | {d['ratio']:.4f} ± {d['ratio_se']:.4f} | {d['ratio_pred']:.4f} "
            f"| {100 * d['ratio_dev']:+.1f} % "
            f"| {d['ratio_global']:.4f} ± {d['ratio_global_se']:.4f} "
            f"| {d['zeta']:.5f} ± {d['zeta_se']:.5f} | {d['zeta_pred']:.5f} "
            f"| {100 * d['zeta_dev']:+.1f} % "
            f"| {d['zeta_per_collision']:.5f} ± {d['zeta_per_collision_se']:.5f} "
            f"| {100 * d['flow_fraction']:.1f} % |"
        )
    return "\n".join(lines) + "\n"
