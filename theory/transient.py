r"""Transient one-dimensional segregation of a binary mixture from the diffusion fluxes.

docs/theory.md §4 (KMO Sec. III.C, Eqs. 24-25, 31-53): species conservation

.. math::

    \frac{\partial n_i}{\partial t} + \frac{\partial J_i}{\partial z} = 0 ,\qquad
    J_i(0) = J_i(H) = 0 \ \text{(no-flux walls)},

on a finite-volume grid (method of lines), integrated with a stiff ``scipy`` integrator
(``solve_ivp``, BDF by default) with a banded Jacobian sparsity pattern.

**Diffusion force.** With the Eq. 27 force per particle

.. math::

    X_i = \sum_k \mu_{ik}\,\frac{\partial n_k}{\partial z} + m_i g\cos\beta
          + B_i\,\frac{\partial T}{\partial z},\qquad
    B_i = \frac{n}{n_i}\bigl(A_i + s_ik_T\bigr),

Gibbs-Duhem and :math:`A_1 + A_2 = p/(nT)` give :math:`n_1X_1 + n_2X_2 = \partial p/\partial z
+ \rho g\cos\beta \equiv F` (the mechanical imbalance), and the Eq. 25 force plus thermal
diffusion becomes exactly

.. math::

    d_1 + k_T\,\partial_z\ln T = \frac{1}{nT}\bigl(n_1X_1 - w_1F\bigr)
        = \frac{n_1n_2}{nT\rho}\bigl(m_2X_1 - m_1X_2\bigr),\qquad w_1 = \rho_1/\rho ,

so the mass flux of species 1 in the mass-averaged frame (docs/theory.md §4) is

.. math::

    j_1 = -\frac{n^2m_1m_2}{\rho}D_{12}\bigl[d_1 + k_T\,\partial_z\ln T\bigr] = -j_2 .

**Mechanical equilibrium.** docs/theory.md §4 suggests evolving the composition with p(z)
re-equilibrated hydrostatically (Eq. 23a) at each step. Here the same limit is taken in the
equivalent overdamped form: the mass-averaged velocity is slaved to the hydrostatic imbalance,

.. math::

    u = -\kappa\,\frac{D_{12}}{\Lambda}\,F ,\qquad \Lambda = \sum_{ik}n_in_k\mu_{ik}
      = n\Bigl(\frac{\partial p}{\partial n}\Bigr)_{T,f},

so that a density perturbation relaxes with the mechanical diffusivity :math:`\kappa D_{12}`,
:math:`\kappa \gg 1` times faster than the composition (default :math:`\kappa = 10^3`; the
relaxation time of the composition changes by :math:`O(1/\kappa)`, checked in the tests).
The lab-frame number fluxes are :math:`J_1 = n_1u + j_1/m_1`, :math:`J_2 = n_2u - j_1/m_2`.
At a steady state :math:`J_i \equiv 0` (1D, closed walls), hence :math:`\rho u = 0` and
:math:`j_1 = 0`, i.e. :math:`X_1 = X_2 = 0`: **the steady state is the equilibrium ODE of
§3.6 (Eqs. 27-30)**, for any :math:`\kappa`. The mass-averaged velocity is thus kept (not
neglected, cf. docs/theory.md §10 item 8); only its dynamics is the overdamped limit.

**Discretisation.** Cell averages at the centres :math:`z_k`; at a face the isothermal
gradient term is the difference :math:`T_f[\mu_i(n^{k+1})/T - \mu_i(n^k)/T]/\Delta z` (hard
spheres: :math:`\mu_i/T` depends on the densities only), the coefficients are taken at the
face state :math:`(n^k + n^{k+1})/2` and :math:`T_f = T(z_f)`. For an isothermal bed the
discrete steady state is then the exact equilibrium at the centres
(:math:`\mu_i(z_k) + m_igz_k\cos\beta` = const); with a temperature gradient the error is
:math:`O(\Delta z^2)`.

**Prescribed bed** (:func:`prescribed_bed_transient`): for simulated beds whose volume fraction
is not the theory's hydrostatic one (the frictional DEM bed), the measured :math:`\nu(z)` is held
fixed and only the composition evolves, by volume-conserving interdiffusion
(:math:`V_1J_1 + V_2J_2 = 0`, :math:`V_i = 4\pi R_i^3/3`). The flux is the (p, T, f) form of
docs/theory.md §4, :math:`j_1 = j_1^p + j_1^T + j_1^f` (:func:`theory.fluxes.flux_components`), with
the real pressure gradient hydrostatic, :math:`\partial_zp = -\rho g\cos\beta` (Eq. 23a), the
measured :math:`\partial_zT` and the evolving :math:`\partial_zf`: the bed's weight drives
pressure diffusion whether or not the theory's equation of state would hold the measured
:math:`\nu(z)` up (it does not in a frictional bed); :math:`J_1 = j_1 V_2\rho/(m_1m_2\nu)`.
Writing :math:`j_1 = j_d - C\,\partial_zf` (drift :math:`j_d = j_1^p + j_1^T`), the face flux
is central (:math:`\partial_zf = f(1-f)\,\partial_z\ln(n_1/n_2)`, face-averaged
coefficients) while the cell Péclet number :math:`Pe = |j_d|\Delta z/(Cf(1-f))` is below 2,
and blends with weight :math:`1 - 2/Pe` into the upwind form
:math:`j_d f_{don}(1-f_{rec})/(f(1-f)) - C\,\Delta f/\Delta z` (hybrid differencing,
Spalding 1972): the drift of species 1 needs species 1 in the donor cell and room (species 2)
in the receiving one, so no cell is driven past :math:`0 \le V_1n_1 \le \nu`. A frictional bed
at its measured (small) T has :math:`Pe \gg 1` on a particle-sized grid: the theory segregates
it on a length :math:`T/(|\Delta m|g\cos\beta)` below a particle radius, and the central form
then drives the bottom cell past pure species 1. The first-order upwind form keeps the drift
speed (the sedimentation time) and smears the front over a few cells; the largest
:math:`Pe` is recorded (``peclet_max``).

**Switches**, as in :func:`theory.equilibrium.chute_profile`: ``temperature_diffusion=False``
sets :math:`B_i = 0`; ``pressure_diffusion=False`` drops :math:`m_i g\cos\beta` (the ODE's
ablation, i.e. no gravity); ``closure="none"`` sets :math:`k_T = 0`. In the prescribed bed they
drop :math:`j_1^T` and :math:`j_1^p`. Ordinary diffusion is always kept: without it there is no
steady state.

**Relaxation time.** :func:`slowest_mode` linearises the right-hand side about a state
(numerically, dense Jacobian) and returns :math:`\tau_{seg} = -1/\lambda`, the smallest
nonzero eigenvalue in magnitude (the conserved inventories give exact zero eigenvalues).
:func:`granseg.stats.fit_relaxation` (the project's one fit of τ_seg) fits
:math:`g(t) = g_\infty + (g_0 - g_\infty)e^{-t/\tau}` to a gap series (simulated or predicted).

Units are the project's dimensionless ones (docs/theory.md §0: :math:`R_1 = m_1 = g = 1`, time in
:math:`\sqrt{R_1/g}`).

References
----------
.. [KMO] D. V. Khakhar, J. J. McCarthy, J. M. Ottino, Chaos 9, 594 (1999),
   doi:10.1063/1.166434. Eqs. 23a, 24-30, 31-53.
.. [HCB] J. O. Hirschfelder, C. F. Curtiss, R. B. Bird, *Molecular Theory of Gases and
   Liquids* (Wiley, 1954), §7.4.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import sparse
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

from theory import fluxes as _fluxes
from theory import ghd as _ghd
from theory import thermo
from theory import transport as _tr
from theory._inputs import NU_EOS_MAX
from theory.equilibrium import TemperatureProfile, chute_profile

__all__ = [
    "Grid",
    "TransientResult",
    "TransientBudgetExceeded",
    "uniform_grid",
    "segregation_transient",
    "prescribed_bed_transient",
    "slowest_mode",
    "equilibrium_for_inventory",
    "mean_height_gap",
]

_FOUR_PI_3 = 4.0 * math.pi / 3.0

#: Smallest volume share V_i n_i / nu at which the prescribed-bed coefficients are evaluated
#: (a vanishing species is resolved only to the round-off of nu - V1 n1) [-].
_X_FLOOR = 1e-12

#: Cell Peclet number up to which the prescribed-bed drift is central; above it the flux blends
#: into the upwind form with weight 1 - 2/Pe (hybrid differencing, Spalding 1972) [-].
_PECLET_CENTRAL = 2.0


class TransientBudgetExceeded(RuntimeError):
    """A transient solve used more right-hand-side evaluations or wall time than allowed."""


@dataclass(frozen=True)
class Grid:
    """Uniform finite-volume grid on [z_lo, z_hi].

    Attributes
    ----------
    z_lo, z_hi : float
        Walls [R1].
    cells : int
        Number of cells.
    """

    z_lo: float
    z_hi: float
    cells: int

    @property
    def dz(self) -> float:
        """Cell width [R1]."""
        return (self.z_hi - self.z_lo) / self.cells

    @property
    def centres(self) -> NDArray[np.float64]:
        """Cell centres [R1], shape (cells,)."""
        return self.z_lo + (np.arange(self.cells) + 0.5) * self.dz

    @property
    def faces(self) -> NDArray[np.float64]:
        """Interior faces [R1], shape (cells - 1,)."""
        return self.z_lo + np.arange(1, self.cells) * self.dz


def uniform_grid(z_lo: float, z_hi: float, cells: int) -> Grid:
    """A validated :class:`Grid`.

    Examples
    --------
    >>> uniform_grid(0.0, 10.0, 5).centres.tolist()
    [1.0, 3.0, 5.0, 7.0, 9.0]
    """
    if not (math.isfinite(z_lo) and math.isfinite(z_hi) and z_hi > z_lo):
        raise ValueError(f"grid walls must be finite with z_hi > z_lo; got [{z_lo}, {z_hi}]")
    if int(cells) != cells or cells < 3:
        raise ValueError(f"grid cells must be an integer >= 3; got {cells}")
    return Grid(float(z_lo), float(z_hi), int(cells))


@dataclass
class TransientResult:
    """Output of a transient solve.

    Attributes
    ----------
    t : numpy.ndarray, shape (m,)
        Output times [sqrt(R1/g)].
    z : numpy.ndarray, shape (cells,)
        Cell centres [R1].
    n : numpy.ndarray, shape (m, 2, cells)
        Number densities [R1^-3].
    gap : numpy.ndarray, shape (m,)
        Mean-height gap :math:`\\bar z_1 - \\bar z_2` [R1].
    inventory : numpy.ndarray, shape (m, 2)
        :math:`\\int n_i\\,dz` [R1^-2].
    nfev, njev : int
        Right-hand-side and Jacobian evaluations.
    wall_s : float
        Wall time of the solve [s].
    settings : dict
        The solver settings (recorded in outputs).
    """

    t: NDArray[np.float64]
    z: NDArray[np.float64]
    n: NDArray[np.float64]
    gap: NDArray[np.float64]
    inventory: NDArray[np.float64]
    nfev: int
    njev: int
    wall_s: float
    settings: dict = field(default_factory=dict)


def _check_species(radii: ArrayLike, masses: ArrayLike) -> tuple[NDArray, NDArray]:
    radii = np.asarray(radii, dtype=float)
    masses = np.asarray(masses, dtype=float)
    for name, v in (("radii", radii), ("masses", masses)):
        if v.shape != (2,) or not np.all(np.isfinite(v)) or np.any(v <= 0.0):
            raise ValueError(f"{name} must be two positive numbers; got {v.tolist()}")
    return radii, masses


def _temperature_on(temperature: TemperatureProfile | float, z: NDArray) -> tuple[NDArray, NDArray]:
    if callable(temperature):
        T, dT = temperature(z)
        T = np.asarray(T, dtype=float) * np.ones_like(z)
        dT = np.asarray(dT, dtype=float) * np.ones_like(z)
    else:
        T = np.full_like(z, float(temperature))
        dT = np.zeros_like(z)
    bad = ~(np.isfinite(T) & (T > 0.0)) | ~np.isfinite(dT)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ValueError(
            f"the temperature profile gives T = {T[k]:.6g} (dT/dz = {dT[k]:.6g}) at "
            f"z = {z[k]:.6g}; it must be positive and finite on the whole grid"
        )
    return T, dT


def mean_height_gap(z: ArrayLike, n: ArrayLike) -> NDArray[np.float64]:
    r"""Gap between the species' mean heights, :math:`\bar z_1 - \bar z_2`.

    .. math::

        \bar z_i = \frac{\sum_k z_k n_i(z_k)}{\sum_k n_i(z_k)} .

    Parameters
    ----------
    z : array_like, shape (cells,)
        Cell centres [R1].
    n : array_like, shape (..., 2, cells)
        Number densities.

    Returns
    -------
    numpy.ndarray, shape (...)
        The gap [R1]; negative when species 1 sits lower.

    Examples
    --------
    >>> float(mean_height_gap([0.5, 1.5], [[1.0, 0.0], [0.0, 1.0]]))
    -1.0
    """
    z = np.asarray(z, dtype=float)
    n = np.asarray(n, dtype=float)
    zbar = (n * z).sum(axis=-1) / n.sum(axis=-1)
    return zbar[..., 0] - zbar[..., 1]


# ---------------------------------------------------------------------------------------------
# right-hand sides
# ---------------------------------------------------------------------------------------------
class _Hydrostatic:
    """Face fluxes of the full (both species, overdamped mechanics) model."""

    def __init__(
        self,
        grid,
        radii,
        masses,
        temperature,
        beta_deg,
        gravity,
        temperature_diffusion,
        pressure_diffusion,
        closure,
        stiffness,
    ):
        self.grid = grid
        self.radii, self.masses = radii, masses
        self.Tc, _ = _temperature_on(temperature, grid.centres)
        self.Tf, self.dTf = _temperature_on(temperature, grid.faces)
        gc = float(gravity) * math.cos(math.radians(float(beta_deg)))
        self.g = masses * gc if pressure_diffusion else np.zeros(2)
        self.tdiff = bool(temperature_diffusion)
        self.closure = closure
        self.kappa = float(stiffness)

    def fluxes(self, n: NDArray) -> NDArray:
        """Number fluxes at the interior faces, shape (cells - 1, 2); n is (cells, 2)."""
        radii, masses = self.radii, self.masses
        dz = self.grid.dz
        n = np.maximum(n, 1e-300)  # a vanishing species stepped a hair below zero (see above)
        muhat = thermo.chemical_potentials(n, radii, 1.0)  # mu_i / T (T-independent)
        nf = 0.5 * (n[1:] + n[:-1])
        X = self.Tf[:, None] * (muhat[1:] - muhat[:-1]) / dz + self.g[None, :]
        tc = _tr.transport_coefficients(nf, radii, masses, self.Tf, closure=self.closure)
        if self.tdiff:
            X = X + tc.B * self.dTf[:, None]
        ntot = nf.sum(axis=1)
        rho = nf @ masses
        n1, n2 = nf[:, 0], nf[:, 1]
        m1, m2 = masses
        F = n1 * X[:, 0] + n2 * X[:, 1]
        j1 = (
            -(ntot * m1 * m2 * tc.D12 / rho)
            * (n1 * n2 / (self.Tf * rho))
            * (m2 * X[:, 0] - m1 * X[:, 1])
        )
        jac = thermo.chemical_potential_jacobian(nf, radii, self.Tf)
        lam = np.einsum("fi,fik,fk->f", nf, jac, nf)
        u = -self.kappa * tc.D12 * F / lam
        return np.stack([n1 * u + j1 / m1, n2 * u - j1 / m2], axis=1)

    def rhs(self, _t: float, y: NDArray) -> NDArray:
        n = y.reshape(-1, 2)
        J = self.fluxes(n)
        div = np.zeros_like(n)
        div[:-1] += J
        div[1:] -= J
        return (-div / self.grid.dz).ravel()

    def sparsity(self) -> sparse.csr_matrix:
        m = 2 * self.grid.cells
        return sparse.diags(
            [np.ones(m - abs(k)) for k in range(-5, 6)], list(range(-5, 6)), format="csr"
        )


class _PrescribedBed:
    """Composition-only model at a fixed volume fraction nu(z) (volume-conserving)."""

    def __init__(
        self,
        grid,
        nu,
        radii,
        masses,
        temperature,
        beta_deg,
        gravity,
        temperature_diffusion,
        pressure_diffusion,
        closure,
        restitution=None,
    ):
        self.grid = grid
        self.radii, self.masses = radii, masses
        self.restitution = restitution
        self.vol = _FOUR_PI_3 * radii**3
        self.nu = nu
        self.Tf, self.dTf = _temperature_on(temperature, grid.faces)
        self.gc = float(gravity) * math.cos(math.radians(float(beta_deg)))
        self.pdiff = bool(pressure_diffusion)
        self.tdiff = bool(temperature_diffusion)
        self.closure = closure
        # the physical segment of the composition at the prescribed nu (both species present)
        self.n1_lo = _X_FLOOR * nu / self.vol[0]
        self.n1_hi = (1.0 - _X_FLOOR) * nu / self.vol[0]
        self.peclet_max = 0.0

    def densities(self, n1: NDArray) -> NDArray:
        return np.stack([n1, (self.nu - self.vol[0] * n1) / self.vol[1]], axis=1)

    def fluxes(self, n1: NDArray) -> NDArray:
        radii, masses = self.radii, self.masses
        dz = self.grid.dz
        # a trial state of the stiff integrator (a Newton iterate) may put a vanishing species
        # below zero; the coefficients are then evaluated at the nearest physical composition at
        # the same nu (flooring only the negative species would raise the nu they see)
        n = self.densities(np.clip(n1, self.n1_lo, self.n1_hi))
        f = n[:, 0] / n.sum(axis=1)
        logit = np.log(n[:, 0] / n[:, 1])
        nf = 0.5 * (n[1:] + n[:-1])
        ff = nf[:, 0] / nf.sum(axis=1)
        mob = ff * (1.0 - ff)
        rho = nf @ masses
        gp = -rho * self.gc if self.pdiff else 0.0
        gT = self.dTf if self.tdiff else 0.0
        # fluxes are linear in grad f: jfu is the ordinary-diffusion flux per unit grad f (< 0)
        jp, jT, jfu = _fluxes.flux_components(
            nf, radii, masses, self.Tf, gp, gT, 1.0, closure=self.closure
        )
        if self.restitution is not None:
            # the GHD mutual diffusion: every flux component scales with D12
            # (theory.ghd.binary_diffusivity / [D12]_2; T-independent ratio)
            scale = _ghd.binary_diffusivity(
                nf, radii, masses, self.restitution
            ) / _tr.binary_diffusivity(nf, radii, masses, 1.0)
            jp, jT, jfu = jp * scale, jT * scale, jfu * scale
        jd = jp + jT
        # central: grad f = f (1 - f) grad ln(n1/n2), exact where one species vanishes
        j_central = jd + jfu * mob * (logit[1:] - logit[:-1]) / dz
        # cell Peclet number of the drift, |jd| dz / (D f(1-f)) in the logit form
        pe = np.abs(jd) * dz / np.maximum(-jfu * mob, 1e-300)
        self.peclet_max = max(self.peclet_max, float(np.max(pe)))
        # upwind (positivity-preserving): the drift of species 1 needs species 1 in the donor
        # cell and species 2 (room) in the receiving one
        down = jd < 0.0
        donor = np.where(down, f[1:], f[:-1])
        receiver = np.where(down, f[:-1], f[1:])
        j_upwind = (
            jd * donor * (1.0 - receiver) / np.maximum(mob, 1e-300) + jfu * (f[1:] - f[:-1]) / dz
        )
        theta = np.clip(1.0 - _PECLET_CENTRAL / np.maximum(pe, 1e-300), 0.0, 1.0)
        j1 = (1.0 - theta) * j_central + theta * j_upwind
        nuf = nf @ self.vol
        return j1 * self.vol[1] * rho / (masses[0] * masses[1] * nuf)

    def rhs(self, _t: float, y: NDArray) -> NDArray:
        J = self.fluxes(y)
        div = np.zeros_like(y)
        div[:-1] += J
        div[1:] -= J
        return -div / self.grid.dz

    def sparsity(self) -> sparse.csr_matrix:
        m = self.grid.cells
        return sparse.diags([np.ones(m - 1), np.ones(m), np.ones(m - 1)], [-1, 0, 1], format="csr")


def _bounded(rhs: Callable, max_rhs_evaluations: int, max_wall_s: float) -> tuple[Callable, dict]:
    state = {"nfev": 0, "start": time.perf_counter()}

    def wrapped(t: float, y: NDArray) -> NDArray:
        state["nfev"] += 1
        if state["nfev"] > max_rhs_evaluations:
            raise TransientBudgetExceeded(
                f"transient solve stopped after {max_rhs_evaluations} right-hand-side evaluations "
                f"at t = {t:.6g}; raise dynamics.max_rhs_evaluations or shorten t_end"
            )
        if time.perf_counter() - state["start"] > max_wall_s:
            raise TransientBudgetExceeded(
                f"transient solve stopped after {max_wall_s:g} s of wall time at t = {t:.6g}; "
                "raise dynamics.max_wall_s, coarsen the grid or shorten t_end"
            )
        return rhs(t, y)

    return wrapped, state


def _check_solver_args(t_end, rtol, atol, method, closure):
    if not (math.isfinite(t_end) and t_end > 0.0):
        raise ValueError(f"t_end must be positive and finite; got {t_end}")
    if not (0.0 < rtol < 1.0 and atol > 0.0):
        raise ValueError(f"tolerances must satisfy 0 < rtol < 1, atol > 0; got {rtol}, {atol}")
    if method not in ("BDF", "Radau", "LSODA"):
        raise ValueError(f"method must be 'BDF', 'Radau' or 'LSODA'; got {method!r}")
    _tr._check_closure(closure)


def _run(model, y0, t_end, t_eval, rtol, atol, method, max_rhs_evaluations, max_wall_s):
    rhs, state = _bounded(model.rhs, int(max_rhs_evaluations), float(max_wall_s))
    if t_eval is None:
        t_eval = np.concatenate([[0.0], np.geomspace(1e-3 * t_end, t_end, 60)])
    t_eval = np.asarray(t_eval, dtype=float)
    kw = {"jac_sparsity": model.sparsity()} if method in ("BDF", "Radau") else {}
    start = time.perf_counter()
    sol = solve_ivp(
        rhs, (0.0, float(t_end)), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol, **kw
    )
    wall = time.perf_counter() - start
    if not sol.success:
        raise RuntimeError(f"transient solve failed at t = {sol.t[-1]:.6g}: {sol.message}")
    return sol, wall, state["nfev"]


def segregation_transient(
    grid: Grid,
    n_initial: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    temperature: TemperatureProfile | float,
    *,
    t_end: float,
    t_eval: ArrayLike | None = None,
    beta_deg: float = 0.0,
    gravity: float = 1.0,
    temperature_diffusion: bool = True,
    pressure_diffusion: bool = True,
    closure: str = "enskog",
    mechanical_stiffness: float = 1.0e3,
    rtol: float = 1e-8,
    atol: float = 1e-14,
    method: str = "BDF",
    max_rhs_evaluations: int = 200_000,
    max_wall_s: float = 120.0,
) -> TransientResult:
    r"""Evolve both number densities from ``n_initial`` (full model, module docstring).

    .. math::

        \partial_t n_i + \partial_z J_i = 0,\quad J_1 = n_1u + j_1/m_1,\ J_2 = n_2u - j_1/m_2,

        j_1 = -\frac{n m_1m_2D_{12}}{\rho}\frac{n_1n_2}{T\rho}(m_2X_1 - m_1X_2),\qquad
        u = -\kappa\frac{D_{12}}{\Lambda}(n_1X_1 + n_2X_2),

    with :math:`X_i` the Eq. 27 force (docs/theory.md §3.6, §4). The steady state is the §3.6
    equilibrium profile with the same inventories (:func:`equilibrium_for_inventory`).

    Parameters
    ----------
    grid : Grid
        Finite-volume grid between the floor and the lid [R1].
    n_initial : array_like, shape (2, cells)
        Initial cell densities [R1^-3], positive.
    radii, masses : array_like, shape (2,)
        Radii [R1] and masses [m1].
    temperature : TemperatureProfile or float
        ``z -> (T, dT/dz)`` (:mod:`theory.fits`) or a constant [m1 g R1].
    t_end : float
        End time [sqrt(R1/g)].
    t_eval : array_like, optional
        Output times (default 0 and 60 log-spaced times up to ``t_end``).
    beta_deg, gravity : float
        Chute angle [deg] and gravity [g]; the normal component is ``gravity * cos(beta)``.
    temperature_diffusion, pressure_diffusion : bool
        Keep the :math:`B_i\partial_zT` and the :math:`m_ig\cos\beta` terms (ablations of §3.6).
    closure : str
        Thermal-diffusion closure with a kernel code (:data:`theory.closures.CLOSURES`).
    mechanical_stiffness : float
        :math:`\kappa`, ratio of the mechanical to the interdiffusion relaxation rate.
    rtol, atol : float
        Integrator tolerances (atol on the densities).
    method : {"BDF", "Radau", "LSODA"}
        ``solve_ivp`` method.
    max_rhs_evaluations : int
        Bound on the right-hand-side evaluations (:class:`TransientBudgetExceeded`).
    max_wall_s : float
        Bound on the wall time [s].

    Returns
    -------
    TransientResult

    Examples
    --------
    >>> g = uniform_grid(0.0, 6.0, 12)
    >>> n0 = np.full((2, 12), 0.01)
    >>> r = segregation_transient(g, n0, [1.0, 1.0], [1.0, 0.5], 1.0, t_end=5.0)
    >>> bool(r.gap[-1] < r.gap[0] == 0.0)  # the heavy species sinks
    True
    """
    radii, masses = _check_species(radii, masses)
    _check_solver_args(t_end, rtol, atol, method, closure)
    if not mechanical_stiffness > 1.0:
        raise ValueError(f"mechanical_stiffness must exceed 1; got {mechanical_stiffness}")
    n0 = np.asarray(n_initial, dtype=float)
    if n0.shape != (2, grid.cells) or not np.all(np.isfinite(n0)) or np.any(n0 <= 0.0):
        raise ValueError(f"n_initial must be positive with shape (2, {grid.cells}); got {n0.shape}")
    thermo.volume_fraction(n0.T, radii)
    model = _Hydrostatic(
        grid,
        radii,
        masses,
        temperature,
        beta_deg,
        gravity,
        temperature_diffusion,
        pressure_diffusion,
        closure,
        mechanical_stiffness,
    )
    sol, wall, nfev = _run(
        model, n0.T.ravel(), t_end, t_eval, rtol, atol, method, max_rhs_evaluations, max_wall_s
    )
    n = sol.y.T.reshape(sol.t.size, grid.cells, 2).transpose(0, 2, 1)
    settings = dict(
        model="hydrostatic",
        cells=grid.cells,
        z_lo=grid.z_lo,
        z_hi=grid.z_hi,
        beta_deg=beta_deg,
        gravity=gravity,
        temperature_diffusion=temperature_diffusion,
        pressure_diffusion=pressure_diffusion,
        closure=closure,
        mechanical_stiffness=mechanical_stiffness,
        rtol=rtol,
        atol=atol,
        method=method,
    )
    return TransientResult(
        sol.t,
        grid.centres,
        n,
        mean_height_gap(grid.centres, n),
        n.sum(axis=-1) * grid.dz,
        nfev,
        int(sol.njev),
        wall,
        settings,
    )


def prescribed_bed_transient(
    grid: Grid,
    nu: ArrayLike,
    n1_initial: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    temperature: TemperatureProfile | float,
    *,
    t_end: float,
    t_eval: ArrayLike | None = None,
    beta_deg: float = 0.0,
    gravity: float = 1.0,
    temperature_diffusion: bool = True,
    pressure_diffusion: bool = True,
    closure: str = "enskog",
    restitution: ArrayLike | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-14,
    method: str = "BDF",
    max_rhs_evaluations: int = 200_000,
    max_wall_s: float = 120.0,
) -> TransientResult:
    r"""Evolve the composition at a prescribed volume fraction :math:`\nu(z)` (module docstring).

    .. math::

        \partial_t n_1 + \partial_z J_1 = 0,\qquad
        J_1 = \frac{V_2\rho}{m_1m_2\nu}\,j_1,\qquad
        j_1 = j_1^p + j_1^T + j_1^f\ \text{(docs/theory.md §4)},\qquad
        \partial_zp = -\rho g\cos\beta,\qquad n_2 = (\nu - V_1n_1)/V_2,

    with volume-conserving interdiffusion (:math:`V_1J_1 + V_2J_2 = 0`, so :math:`\nu` stays as
    given). At the theory's own hydrostatic :math:`\nu(z)` the steady state is the §3.6 profile.

    Parameters
    ----------
    grid : Grid
        Finite-volume grid [R1].
    nu : array_like, shape (cells,)
        Volume fraction at the cell centres [-], in (0, 0.64] (random close packing, where the
        fluid branch of BMCSL ends; docs/theory.md §1).
    n1_initial : array_like, shape (cells,)
        Initial density of species 1 [R1^-3]; ``V1 n1 < nu`` everywhere.
    radii, masses, temperature, t_end, t_eval, beta_deg, gravity, temperature_diffusion, \
pressure_diffusion, closure, rtol, atol, method, max_rhs_evaluations, max_wall_s
        As in :func:`segregation_transient`.
    restitution : float or array_like, shape (2, 2), optional
        With it, the mutual diffusion is GHD's at this restitution: every flux component is
        scaled by :math:`D_{12}^{GHD}/[D_{12}]_2` (:func:`theory.ghd.binary_diffusivity`), so
        the steady state is unchanged and the rate is the inelastic theory's
        (docs/theory.md §12.6). Default None: the elastic :math:`[D_{12}]_2`.

    Returns
    -------
    TransientResult

    Examples
    --------
    >>> g = uniform_grid(0.0, 6.0, 12)
    >>> nu = np.full(12, 0.3)
    >>> n1 = 0.5 * nu / (4 * np.pi / 3)
    >>> r = prescribed_bed_transient(g, nu, n1, [1.0, 1.0], [1.0, 0.5], 1.0, t_end=5.0)
    >>> bool(r.gap[-1] < 0.0)
    True
    """
    radii, masses = _check_species(radii, masses)
    _check_solver_args(t_end, rtol, atol, method, closure)
    nu = np.asarray(nu, dtype=float)
    n1 = np.asarray(n1_initial, dtype=float)
    if (
        nu.shape != (grid.cells,)
        or np.any(~np.isfinite(nu))
        or np.any(nu <= 0)
        or np.any(nu > NU_EOS_MAX)
    ):
        raise ValueError(
            f"nu must have shape ({grid.cells},) with values in (0, {NU_EOS_MAX}] (the fluid "
            "branch of the BMCSL equation of state ends at random close packing)"
        )
    model = _PrescribedBed(
        grid,
        nu,
        radii,
        masses,
        temperature,
        beta_deg,
        gravity,
        temperature_diffusion,
        pressure_diffusion,
        closure,
        None if restitution is None else _ghd.restitution_matrix(restitution),
    )
    if n1.shape != (grid.cells,) or np.any(n1 <= 0.0) or np.any(model.densities(n1)[:, 1] <= 0.0):
        raise ValueError("n1_initial must be positive with V1 n1 < nu in every cell")
    sol, wall, nfev = _run(
        model, n1, t_end, t_eval, rtol, atol, method, max_rhs_evaluations, max_wall_s
    )
    model.peclet_max = 0.0
    model.fluxes(sol.y[:, 0])
    model.fluxes(sol.y[:, -1])
    n = np.stack([model.densities(y).T for y in sol.y.T])
    settings = dict(
        model="prescribed_bed",
        peclet_max=model.peclet_max,
        nu_max=float(nu.max()),
        cells=grid.cells,
        z_lo=grid.z_lo,
        z_hi=grid.z_hi,
        beta_deg=beta_deg,
        gravity=gravity,
        temperature_diffusion=temperature_diffusion,
        pressure_diffusion=pressure_diffusion,
        closure=closure,
        restitution=None if model.restitution is None else model.restitution.tolist(),
        rtol=rtol,
        atol=atol,
        method=method,
    )
    res = TransientResult(
        sol.t,
        grid.centres,
        n,
        mean_height_gap(grid.centres, n),
        n.sum(axis=-1) * grid.dz,
        nfev,
        int(sol.njev),
        wall,
        settings,
    )
    res.model = model  # type: ignore[attr-defined]
    return res


# ---------------------------------------------------------------------------------------------
# relaxation time and equilibrium
# ---------------------------------------------------------------------------------------------
def slowest_mode(
    result: TransientResult,
    radii: ArrayLike,
    masses: ArrayLike,
    temperature: TemperatureProfile | float,
    nu: ArrayLike | None = None,
    rel_step: float = 1e-7,
) -> tuple[float, NDArray[np.float64]]:
    r"""Relaxation time of the slowest mode of the linearised operator about the final state.

    .. math::

        \frac{d\,\delta y}{dt} = \mathsf J\,\delta y,\qquad
        \tau_{seg} = -1/\lambda_{\min},

    where :math:`\lambda_{\min}` is the eigenvalue of the (central-difference) Jacobian
    :math:`\mathsf J` of smallest magnitude after the exact zero eigenvalues of the conserved
    inventories (two for the full model, one for the prescribed bed) are removed.

    Parameters
    ----------
    result : TransientResult
        A solve whose last state is (close to) steady; its ``settings`` rebuild the model.
    radii, masses, temperature
        As passed to the solve.
    nu : array_like, optional
        The prescribed volume fraction (prescribed-bed solves only).
    rel_step : float
        Relative step of the central differences.

    Returns
    -------
    tau : float
        :math:`\tau_{seg}` [sqrt(R1/g)].
    eigenvalues : numpy.ndarray
        All eigenvalues, sorted by magnitude [1/sqrt(R1/g)].
    """
    radii, masses = _check_species(radii, masses)
    s = result.settings
    grid = uniform_grid(s["z_lo"], s["z_hi"], s["cells"])
    if s["model"] == "hydrostatic":
        model = _Hydrostatic(
            grid,
            radii,
            masses,
            temperature,
            s["beta_deg"],
            s["gravity"],
            s["temperature_diffusion"],
            s["pressure_diffusion"],
            s["closure"],
            s["mechanical_stiffness"],
        )
        y = result.n[-1].T.ravel()
        zeros = 2
    else:
        if nu is None:
            raise ValueError("slowest_mode: a prescribed-bed result needs its nu")
        model = _PrescribedBed(
            grid,
            np.asarray(nu, dtype=float),
            radii,
            masses,
            temperature,
            s["beta_deg"],
            s["gravity"],
            s["temperature_diffusion"],
            s["pressure_diffusion"],
            s["closure"],
            None if s.get("restitution") is None else np.asarray(s["restitution"]),
        )
        y = result.n[-1, 0].copy()
        zeros = 1
    jac = np.empty((y.size, y.size))
    for k in range(y.size):
        h = rel_step * y[k]
        yp, ym = y.copy(), y.copy()
        yp[k] += h
        ym[k] -= h
        jac[:, k] = (model.rhs(0.0, yp) - model.rhs(0.0, ym)) / (2.0 * h)
    ev = np.linalg.eigvals(jac)
    ev = ev[np.argsort(np.abs(ev))]
    slow = ev[zeros]
    if abs(slow) < 1e-9 * abs(ev[-1]):
        raise RuntimeError(
            "slowest_mode: the linearised operator has more zero modes than the conserved "
            f"inventories ({zeros}); cells holding a single species (a fully segregated state) "
            "have no linear dynamics, so there is no mode time"
        )
    if abs(ev[zeros - 1]) > 1e-6 * abs(slow):
        raise RuntimeError(
            f"slowest_mode: expected {zeros} zero eigenvalue(s) from conservation, got "
            f"{ev[: zeros + 1].tolist()}"
        )
    return float(-1.0 / slow.real), ev


def equilibrium_for_inventory(
    grid: Grid,
    inventory: ArrayLike,
    radii: ArrayLike,
    masses: ArrayLike,
    temperature: TemperatureProfile | float,
    *,
    beta_deg: float = 0.0,
    temperature_diffusion: bool = True,
    pressure_diffusion: bool = True,
    closure: str = "enskog",
    z0: float | None = None,
    rtol: float = 1e-12,
) -> NDArray[np.float64]:
    r"""The §3.6 equilibrium ODE profile holding the given inventories, at the cell centres.

    Solves :func:`theory.equilibrium.chute_profile` (Eqs. 27-30, IC :math:`n_i(z_0) = n_{i0}`)
    and adjusts :math:`\ln n_{i0}` (least squares, two unknowns) until the discrete inventories
    :math:`\sum_k n_i(z_k)\Delta z` match ``inventory``.

    Parameters
    ----------
    grid : Grid
        Grid [R1].
    inventory : array_like, shape (2,)
        :math:`\int n_i\,dz` [R1^-2].
    radii, masses, temperature, beta_deg, temperature_diffusion, pressure_diffusion, closure
        As in :func:`theory.equilibrium.chute_profile`.
    z0 : float, optional
        Boundary height (default the middle of the grid).
    rtol : float
        Relative tolerance on the inventories.

    Returns
    -------
    numpy.ndarray, shape (2, cells)
    """
    radii, masses = _check_species(radii, masses)
    inv = np.asarray(inventory, dtype=float)
    z = grid.centres
    z0 = float(np.median(z)) if z0 is None else float(z0)
    H = grid.z_hi - grid.z_lo

    def profile(logn0):
        return chute_profile(
            z,
            z0,
            np.exp(logn0),
            radii,
            masses,
            temperature,
            beta_deg=beta_deg,
            temperature_diffusion=temperature_diffusion,
            pressure_diffusion=pressure_diffusion,
            closure=closure,
            rtol=1e-12,
            atol=1e-14,
        )

    def resid(logn0):
        return np.log(profile(logn0).sum(axis=1) * grid.dz / inv)

    sol = least_squares(resid, np.log(inv / H), xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=200)
    if np.max(np.abs(sol.fun)) > rtol:
        raise RuntimeError(
            f"equilibrium_for_inventory: inventories matched only to {np.max(np.abs(sol.fun)):.3g}"
        )
    return profile(sol.x)
