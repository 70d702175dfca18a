"""Event-driven molecular dynamics (EDMD) of inelastic, frictionless hard spheres.

The middle level of realism of Khakhar, McCarthy & Ottino (1999), Sec. IV.B.1 (docs/theory.md §7,
"EDMD, inelastic frictionless"): binary spheres flowing down a rough inclined chute, plus a
periodic box without gravity for validation. Dimensionless units R1 = m1 = g = 1: species 1
has radius 1 and mass 1, species 2 radius R̄ and mass m̄ = ρ̄ R̄³; time in √(R1/g).

Geometry (chute frame)
----------------------
x points down-slope, z is normal to the base, and gravity is
:math:`\\mathbf g = (\\sin\\beta, 0, -\\cos\\beta)`. x and y are periodic with period
``box_width`` (square cross-section; the paper's 15 large diameters = 30 R1). The base is a
monolayer of fixed beads of radius ``base_bead_radius`` (0.5 R1 by default) with centres near
z = 0, on top of a flat hard floor at :math:`z_f = \\min_b z_b - r_b` (the plane touching the
lowest bead bottom; a particle can meet it only through a hole of the layer, so nothing ever
falls through the base). Layouts (:func:`make_base`):

* ``"square"``: square lattice, centre spacing ``base_spacing`` bead diameters (1 = touching;
  the hole between four touching beads passes a sphere of diameter only 0.41 of a bead's);
* ``"hex"``: triangular lattice, same spacing meaning (densest, smoothest base);
* ``"random"``: random sequential addition of non-overlapping disks of diameter
  ``base_spacing`` bead diameters to saturation (area fraction ≈ 0.55: a dense random layer
  with pockets, rougher than the lattices).

``base_jitter`` displaces every bead vertically by a uniform random amount in
:math:`[-j r_b, j r_b]`: the roughness knob (docs/theory.md §11: roughness decides whether a
frictionless flow reaches a steady state at all). The bead positions go into the metadata.
A hard lid at ``lid_height`` or none (``lid_height=None``).

Collisions
----------
Instantaneous, frictionless binary collisions: with the unit normal :math:`\\hat n` from j to
i at contact and :math:`v_n = (\\mathbf v_i-\\mathbf v_j)\\cdot\\hat n < 0`,

.. math::

    \\mathbf v_i' = \\mathbf v_i - (1+e)\\,\\frac{m_j}{m_i+m_j}\\,v_n\\hat n,\\qquad
    \\mathbf v_j' = \\mathbf v_j + (1+e)\\,\\frac{m_i}{m_i+m_j}\\,v_n\\hat n,

so :math:`v_n' = -e v_n`, the tangential relative velocity is unchanged and momentum is
conserved (docs/theory.md §7). A fixed bead has infinite mass; floor and lid reverse
:math:`v_z` times e. e is given per species pair (``restitution``), per species against the
base (``restitution_base``, also the floor) and against the lid (elastic by default).
Inelastic collapse is prevented by the TC model (Luding & McNamara 1998): a collision is
elastic when either partner collided less than ``t_c`` ago; the triggers are counted.
Event prediction and scheduling are described in :mod:`hardspheres._edmd_kernels`.

Output (:func:`run_edmd`)
-------------------------
Frames every ``frame_interval`` time units of the production period, in LAMMPS
``dump custom`` text via :func:`granseg.frames.write_frame` (ids 1..N, types 1/2, radius,
position, velocity in the chute frame; ``step`` is the number of collisions executed since
the start; the frame times are in the metadata). Base beads are not in the frames (their
number differs from N): their positions and radius are in the metadata under
``"base_beads"``. A JSON metadata file holds every parameter, the seed, versions, event
counts by type, TC triggers, overlap checks, a per-frame-interval time series of kinetic
energy, mean velocity and centre-of-mass height over the whole run, and a stationarity
diagnostic.

Kill and resume
---------------
Frames go to ``<frames_path>.partial`` and are moved into place at the end
(:func:`granseg.io.atomic_move`). At every frame time all particles are brought to that time
and every event is predicted afresh (cheap: N scans), so the state at a frame time is fully
described by positions, velocities, last-collision times, collision counters and partners. Every
``checkpoint_interval`` time units that state, the byte length of the partial file and the
statistics are saved atomically (:mod:`hardspheres.checkpoint`); a rerun with the same
arguments resumes from it and writes frames byte-identical to an uninterrupted run. A
checkpoint written with other arguments is ignored with a RuntimeWarning.

Engine
------
:class:`EDMDEngine` is the same run behind the engine contract of :mod:`granseg.engine`
(resumable ``advance(until)``, frames from the end of the kick, i.e. from the mixed start of
the flow at ``beta_deg``), which the workflow runs until converged (:mod:`granseg.converge`);
there ``equilibration_time`` is only the minimum discard (``analysis_start``). Settings that
only say how long to run (``production_time``, ``checkpoint_interval``,
``equilibration_time``) never invalidate a checkpoint, so a larger budget continues the run.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from granseg import cells as C
from granseg.eos import carnahan_starling_contact_value
from granseg.frames import Frame, write_frame
from hardspheres import _edmd_kernels as K
from hardspheres._run import ChunkedRun, legacy_record, run_paths, versions
from hardspheres.mc import check_initial_order, order_species
from hardspheres.packing import chute_lattice_top

__all__ = [
    "EDMDSystem",
    "make_base",
    "chute_system",
    "run_edmd",
    "run_regime_point",
    "EDMDEngine",
    "check_settings",
    "kolafa_z",
    "enskog_collision_rate",
    "haff_temperature",
    "BASE_LAYOUTS",
    "ChuteStopped",
]

BASE_LAYOUTS = ("square", "hex", "random")


class ChuteStopped(RuntimeError):
    """The chute flow stopped: the bed came to rest (jammed) or collapsed inelastically.

    Raised by :func:`run_edmd` as soon as it is detected, so a run on a base or at an angle
    where no flow exists ends in seconds instead of crawling. The checkpoint and partial
    frames are kept. Attributes: ``time`` (simulated time of detection) and ``reason``.
    """

    def __init__(self, message: str, *, time: float, reason: str) -> None:
        super().__init__(message)
        self.time = time
        self.reason = reason


_CKPT_VERSION = 3
_STAT_NAMES = (
    "pair",
    "bead",
    "floor",
    "lid",
    "cell_crossing",
    "stale",
    "tc_elastic",
    "overlap_executions",
    "receding_at_execution",
)


# --------------------------------------------------------------------------- theory helpers
def kolafa_z(nu: float) -> float:
    r"""Compressibility factor of hard spheres with Kolafa's correction to Carnahan–Starling.

    .. math:: Z = \frac{1+\nu+\nu^2-\tfrac23\nu^3(1+\nu)}{(1-\nu)^3}

    (Boublík & Nezbeda, Collect. Czech. Chem. Commun. 51, 2301 (1986)); it follows the
    simulated fluid to about 0.01 % up to freezing, where Carnahan–Starling reads 0.2–0.3 %
    low at ν = 0.26–0.39 (Kolafa, Labík & Malijevský, PCCP 6, 2335 (2004)).

    Parameters
    ----------
    nu : float
        Solids volume fraction [-].

    Examples
    --------
    >>> round(kolafa_z(0.0), 12)
    1.0
    """
    return (1.0 + nu + nu * nu - 2.0 / 3.0 * nu**3 * (1.0 + nu)) / (1.0 - nu) ** 3


def enskog_collision_rate(
    n: float, sigma: float, temperature: float, mass: float = 1.0, nu: float | None = None
) -> float:
    """Enskog collision frequency of one particle in a monodisperse hard-sphere fluid.

    .. math:: \\omega_E = 4 n \\sigma^2 g(\\sigma) \\sqrt{\\pi T/m},\\qquad
              g(\\sigma) = \\frac{1-\\nu/2}{(1-\\nu)^3}

    (Chapman & Cowling; g from Carnahan–Starling, docs/theory.md §1).

    Parameters
    ----------
    n : float
        Number density [R1^-3].
    sigma : float
        Diameter [R1].
    temperature : float
        Granular temperature T [m1 g R1].
    mass : float
        Particle mass [m1].
    nu : float, optional
        Volume fraction [-]; computed from n and sigma when omitted.

    Examples
    --------
    >>> w = enskog_collision_rate(1e-8, 2.0, 1.0)   # dilute: 4 n sigma^2 sqrt(pi T/m)
    >>> abs(w / (4e-8 * 4.0 * math.sqrt(math.pi)) - 1.0) < 1e-6
    True
    """
    if nu is None:
        nu = math.pi / 6.0 * n * sigma**3
    g = carnahan_starling_contact_value(nu)
    return 4.0 * n * sigma**2 * g * math.sqrt(math.pi * temperature / mass)


def haff_temperature(
    t: np.ndarray | float, t0: float, omega0: float, restitution: float
) -> np.ndarray | float:
    """Haff's law for a homogeneously cooling gas of inelastic hard spheres.

    .. math:: T(t) = \\frac{T_0}{(1+t/\\tau)^2},\\qquad
              \\frac{1}{\\tau} = \\frac{(1-e^2)\\,\\omega_E(T_0)}{6}

    from :math:`dT/dt = -(1-e^2)\\,\\omega_E T/3` with :math:`\\omega_E\\propto\\sqrt T`
    (Haff, J. Fluid Mech. 134, 401 (1983); each collision dissipates :math:`(1-e^2)T` on
    average for a Maxwellian).

    Parameters
    ----------
    t : float or ndarray
        Time [√(R1/g)].
    t0 : float
        Initial temperature T0 [m1 g R1].
    omega0 : float
        Collision frequency per particle at T0 [1/time] (:func:`enskog_collision_rate`).
    restitution : float
        Coefficient of restitution e [-].

    Examples
    --------
    >>> float(haff_temperature(0.0, 2.0, 1.0, 0.9))
    2.0
    """
    return t0 / (1.0 + np.asarray(t) * (1.0 - restitution**2) * omega0 / 6.0) ** 2


# --------------------------------------------------------------------------- the system
def _as_pair_matrix(e, name: str) -> np.ndarray:
    a = np.asarray(e, dtype=np.float64)
    if a.ndim == 0:
        a = np.full((2, 2), float(a))
    if a.shape != (2, 2) or not np.allclose(a, a.T):
        raise ValueError(f"{name} must be a number or a symmetric 2x2 matrix")
    if np.any(a < 0.0) or np.any(a > 1.0):
        raise ValueError(f"{name} must lie in [0, 1]")
    return np.ascontiguousarray(a)


def _as_species_vector(e, name: str) -> np.ndarray:
    a = np.asarray(e, dtype=np.float64)
    if a.ndim == 0:
        a = np.full(2, float(a))
    if a.shape != (2,) or np.any(a < 0.0) or np.any(a > 1.0):
        raise ValueError(f"{name} must be a number or 2 numbers in [0, 1]")
    return np.ascontiguousarray(a)


class EDMDSystem:
    """A hard-sphere system advanced event by event (numba kernels underneath).

    Parameters
    ----------
    pos, vel : numpy.ndarray
        Positions [R1] and velocities [√(g R1)], shape (N, 3), at time ``time``.
    radius, mass : numpy.ndarray
        Radii [R1] and masses [m1], shape (N,).
    species : numpy.ndarray
        Species index 0 (type 1) or 1 (type 2), shape (N,).
    box : array_like
        Box bounds, shape (3, 2) [R1]. Periodic axes repeat with period hi − lo. Along a
        non-periodic z the bounds only lay out the cell grid (the top cell is unbounded).
    periodic : tuple of bool
        Periodicity of x, y, z; x and y must be periodic.
    gravity : array_like
        Acceleration, shape (3,), same for every particle [g]; y-component must be 0.
    restitution : float or 2x2 array
        e for species pairs [-].
    restitution_base, restitution_lid : float or 2 numbers
        e per species against beads/floor and against the lid [-].
    floor_z, lid_z : float or None
        Hard planes bounding particle centres at z_f + r_i and z_l − r_i [R1].
    beads : numpy.ndarray, optional
        Fixed bead centres, shape (M, 3) [R1], all in the lowest cell layer.
    bead_radius : float
        Radius of the beads [R1].
    tc : float
        TC-model duration t_c [√(R1/g)]; 0 disables the rule.
    time : float
        Initial time.
    counters, last_partner, last_collision : numpy.ndarray, optional
        Collision counters, last pair partners (−1 none) and last-collision times, for
        resuming (defaults: zeros, −1, −inf).
    """

    def __init__(
        self,
        pos,
        vel,
        radius,
        mass,
        species,
        box,
        *,
        periodic=(True, True, True),
        gravity=(0.0, 0.0, 0.0),
        restitution=1.0,
        restitution_base=1.0,
        restitution_lid=1.0,
        floor_z: float | None = None,
        lid_z: float | None = None,
        beads=None,
        bead_radius: float = 0.5,
        tc: float = 0.0,
        time: float = 0.0,
        counters=None,
        last_partner=None,
        last_collision=None,
    ) -> None:
        self.pos = np.ascontiguousarray(pos, dtype=np.float64).copy()
        n = self.pos.shape[0]
        if self.pos.shape != (n, 3) or n < 1:
            raise ValueError("pos must have shape (N, 3), N >= 1")
        self.vel = np.ascontiguousarray(vel, dtype=np.float64).copy()
        self.radius = np.ascontiguousarray(radius, dtype=np.float64).copy()
        self.mass = np.ascontiguousarray(mass, dtype=np.float64).copy()
        self.species = np.ascontiguousarray(species, dtype=np.int64).copy()
        if (
            self.vel.shape != (n, 3)
            or self.radius.shape != (n,)
            or self.mass.shape != (n,)
            or self.species.shape != (n,)
        ):
            raise ValueError("vel, radius, mass and species must match pos")
        if np.any(self.radius <= 0) or np.any(self.mass <= 0):
            raise ValueError("radii and masses must be positive")
        if np.any((self.species != 0) & (self.species != 1)):
            raise ValueError("species must be 0 or 1")
        box = np.asarray(box, dtype=np.float64)
        self.box = box.copy()
        self.periodic = tuple(bool(p) for p in periodic)
        if not (self.periodic[0] and self.periodic[1]):
            raise ValueError("x and y must be periodic")
        self.gravity = np.asarray(gravity, dtype=np.float64)
        if self.gravity.shape != (3,) or self.gravity[1] != 0.0:
            raise ValueError("gravity must be (gx, 0, gz)")
        self.epp = _as_pair_matrix(restitution, "restitution")
        self.eb = _as_species_vector(restitution_base, "restitution_base")
        self.el = _as_species_vector(restitution_lid, "restitution_lid")
        self.floor_z = floor_z
        self.lid_z = lid_z
        self.bead_radius = float(bead_radius)
        self.beads = (
            np.zeros((0, 3))
            if beads is None
            else np.ascontiguousarray(beads, dtype=np.float64).copy()
        )
        self.tc = float(tc)
        self.time = float(time)
        if self.periodic[2] and (floor_z is not None or lid_z is not None or len(self.beads)):
            raise ValueError("a periodic z allows no floor, lid or beads")
        if len(self.beads) and (floor_z is None or self.gravity[2] >= 0.0):
            raise ValueError("beads need a floor and downward gravity (bounded search window)")

        L = box[:, 1] - box[:, 0]
        r_max = float(self.radius.max())
        reach = max(2.0 * r_max, r_max + (self.bead_radius if len(self.beads) else 0.0))
        wmin = reach * (1.0 + 1e-9)
        nc = np.empty(3, dtype=np.int64)
        for d in range(3):
            nc[d] = max(1, int(math.floor(L[d] / wmin)))
            if self.periodic[d] and L[d] < 2.0 * reach:
                raise ValueError(f"box length along axis {d} must be at least {2 * reach}")
        w = L / nc
        self.geo = np.zeros(16)
        self.geo[K.G_L : K.G_L + 3] = L
        self.geo[K.G_LO : K.G_LO + 3] = box[:, 0]
        self.geo[K.G_W : K.G_W + 3] = w
        self.geo[K.G_A : K.G_A + 3] = self.gravity
        self.geo[K.G_ZF] = -np.inf if floor_z is None else float(floor_z)
        self.geo[K.G_ZL] = np.inf if lid_z is None else float(lid_z)
        self.geo[K.G_TC] = self.tc
        self.geo[K.G_RB] = self.bead_radius
        self.igeo = np.zeros(8, dtype=np.int64)
        self.igeo[K.I_NC : K.I_NC + 3] = nc
        self.igeo[K.I_PER : K.I_PER + 3] = [int(p) for p in self.periodic]
        self.igeo[K.I_FLOOR] = int(floor_z is not None)
        self.igeo[K.I_LID] = int(lid_z is not None)
        self.n_cells = nc.copy()

        # beads: CSR lists per (x, y) column; all must sit in the lowest cell layer
        nb = len(self.beads)
        if nb:
            if np.any(self.beads[:, 2] >= box[2, 0] + w[2]) or (
                np.any(self.beads[:, 2] - self.bead_radius < floor_z - 1e-12)
            ):
                raise ValueError("beads must lie above the floor, in the lowest cell layer")
            col = np.clip(np.floor((self.beads[:, 0] - box[0, 0]) / w[0]), 0, nc[0] - 1).astype(
                np.int64
            ) * nc[1] + np.clip(
                np.floor((self.beads[:, 1] - box[1, 0]) / w[1]), 0, nc[1] - 1
            ).astype(np.int64)
            order = np.argsort(col, kind="stable")
            self._blist = order.astype(np.int64)
            self._bstart = np.searchsorted(col[order], np.arange(nc[0] * nc[1] + 1)).astype(
                np.int64
            )
        else:
            self._blist = np.zeros(0, dtype=np.int64)
            self._bstart = np.zeros(1, dtype=np.int64)

        self.tl = np.full(n, self.time)
        self.tcoll = (
            np.full(n, -np.inf)
            if last_collision is None
            else np.asarray(last_collision, dtype=np.float64).copy()
        )
        self.cnt = (
            np.zeros(n, dtype=np.int64)
            if counters is None
            else np.asarray(counters, dtype=np.int64).copy()
        )
        self.lastp = (
            np.full(n, -1, dtype=np.int64)
            if last_partner is None
            else np.asarray(last_partner, dtype=np.int64).copy()
        )
        self.cell = np.zeros((n, 3), dtype=np.int64)
        self.grid = C.make_grid(nc, box[:, 0], w, self.periodic)
        self.cells = C.empty_cells(self.grid, n)
        self.cand_t = np.zeros(n)
        self.cand_k = np.zeros(n, dtype=np.int64)
        self.cand_p = np.zeros(n, dtype=np.int64)
        self.cand_c = np.zeros(n, dtype=np.int64)
        self.cross_t = np.zeros((n, 3))
        self.cross_s = np.zeros((n, 3), dtype=np.int64)
        self.ev_t = np.zeros(n)
        self.ev_kind = np.zeros(n, dtype=np.int64)
        self.heap = np.zeros(n, dtype=np.int64)
        self.hpos = np.zeros(n, dtype=np.int64)
        self.stats = np.zeros(K.N_STATS, dtype=np.int64)
        self.fstats = np.zeros(K.N_FSTATS)
        self.t_stats = self.time  # start of the current statistics window
        # the kernels' state bundles hold the arrays above: change those in place only
        self._ps = K.Particles(
            self.pos,
            self.vel,
            self.tl,
            self.tcoll,
            self.radius,
            self.mass,
            self.species,
            self.cnt,
            self.lastp,
            self.cell,
        )
        self._ev = K.Events(
            self.cand_t,
            self.cand_k,
            self.cand_p,
            self.cand_c,
            self.cross_t,
            self.cross_s,
            self.ev_t,
            self.ev_kind,
            self.heap,
            self.hpos,
        )
        self._bd = K.Boundary(
            self.geo, self.igeo, self.beads, self._bstart, self._blist, self.epp, self.eb, self.el
        )
        self._tally = K.Tally(self.stats, self.fstats)
        self.synchronize()

    # ------------------------------------------------------------------ core
    @property
    def n(self) -> int:
        """Number of moving particles."""
        return self.pos.shape[0]

    @property
    def n_collisions(self) -> int:
        """Collisions executed since the last :meth:`reset_stats` (pair + bead + planes)."""
        s = self.stats
        return int(s[K.S_PAIR] + s[K.S_BEAD] + s[K.S_FLOOR] + s[K.S_LID])

    def synchronize(self) -> None:
        """Bring every particle to ``self.time`` and predict all events afresh."""
        K.sync_all(self.time, self.pos, self.vel, self.tl, self.geo, self.igeo)
        K.rebuild(self.time, self._ps, self._ev, self._bd, self.grid, self.cells)

    def run(self, n_events: int | None = None, t_stop: float | None = None) -> int:
        """Execute collisions in time order.

        Parameters
        ----------
        n_events : int, optional
            Stop after this many collisions (cell crossings and stale events not counted).
        t_stop : float, optional
            Stop before the first event later than this time; ``self.time`` then becomes
            ``t_stop`` (or the time of the last collision if ``n_events`` stopped the run
            first). At least one of the two must be given.

        Returns
        -------
        int
            Collisions executed.
        """
        if n_events is None and t_stop is None:
            raise ValueError("give n_events or t_stop")
        max_coll = np.iinfo(np.int64).max if n_events is None else int(n_events)
        ts = np.inf if t_stop is None else float(t_stop)
        if ts < self.time:
            raise ValueError("t_stop lies in the past")
        t_last, n_coll = K.run_events(
            ts, max_coll, self._ps, self._ev, self._bd, self._tally, self.grid, self.cells
        )
        if n_coll >= max_coll:  # stopped by the count: the clock is at the last event
            self.time = max(self.time, float(t_last))
        elif t_stop is not None:
            self.time = ts
        elif t_last > self.time:
            self.time = float(t_last)
        return int(n_coll)

    def set_gravity(self, gravity) -> None:
        """Change the acceleration from ``self.time`` on (e.g. the end of a kick at a steeper
        angle): every particle is brought to the current time and every event re-predicted."""
        g = np.asarray(gravity, dtype=np.float64)
        if g.shape != (3,) or g[1] != 0.0:
            raise ValueError("gravity must be (gx, 0, gz)")
        if len(self.beads) and g[2] >= 0.0:
            raise ValueError("beads need downward gravity (bounded search window)")
        K.sync_all(self.time, self.pos, self.vel, self.tl, self.geo, self.igeo)
        self.gravity = g
        self.geo[K.G_A : K.G_A + 3] = g
        self.synchronize()

    def set_restitution(self, restitution, restitution_base=None) -> None:
        """Change e for species pairs (and against the base) from now on."""
        self.epp[:] = _as_pair_matrix(restitution, "restitution")
        if restitution_base is not None:
            self.eb[:] = _as_species_vector(restitution_base, "restitution_base")

    def reset_stats(self) -> None:
        """Zero the event counters and the virial/dissipation sums."""
        self.stats[:] = 0
        self.fstats[:] = 0.0
        self.t_stats = self.time

    # ------------------------------------------------------------------ observables
    def state_at_time(self) -> tuple[np.ndarray, np.ndarray]:
        """Positions (periodic axes wrapped into the box) and velocities at ``self.time``,
        without touching the internal state."""
        dt = (self.time - self.tl)[:, None]
        pos = self.pos + dt * (self.vel + 0.5 * self.gravity * dt)
        vel = self.vel + self.gravity * dt
        for d in range(3):
            if self.periodic[d]:
                lo, hi = self.box[d]
                pos[:, d] = lo + np.mod(pos[:, d] - lo, hi - lo)
        return pos, vel

    def kinetic_energy(self) -> float:
        """Total kinetic energy at ``self.time`` [m1 g R1]."""
        _, v = self.state_at_time()
        return float(0.5 * np.sum(self.mass * np.sum(v * v, axis=1)))

    def temperature(self) -> float:
        """Granular temperature about the mean velocity,
        :math:`T = \\sum_i m_i|\\mathbf v_i-\\mathbf u|^2/(3N)` with the mass-averaged
        :math:`\\mathbf u` [m1 g R1]."""
        _, v = self.state_at_time()
        u = np.sum(self.mass[:, None] * v, axis=0) / self.mass.sum()
        c = v - u
        return float(np.sum(self.mass * np.sum(c * c, axis=1)) / (3.0 * self.n))

    def momentum(self) -> np.ndarray:
        """Total momentum at ``self.time`` [m1 √(g R1)]."""
        _, v = self.state_at_time()
        return np.sum(self.mass[:, None] * v, axis=0)

    def volume(self) -> float:
        """Box volume (periodic box) [R1^3]."""
        return float(np.prod(self.box[:, 1] - self.box[:, 0]))

    def collision_pressure(self, temperature: float) -> float:
        """Pressure of a periodic box from the collision virial since :meth:`reset_stats`.

        .. math:: p = \\frac{1}{V}\\Big(N T + \\frac{1}{3\\,\\Delta t}
                  \\sum_{\\text{coll}} \\mathbf r_{ij}\\cdot\\Delta\\mathbf p_i\\Big)

        Parameters
        ----------
        temperature : float
            The (time-averaged) temperature to use in the kinetic term [m1 g R1].
        """
        dt = self.time - self.t_stats
        if dt <= 0:
            raise ValueError("no time has passed since reset_stats")
        return (self.n * temperature + self.fstats[K.F_VIRIAL] / (3.0 * dt)) / self.volume()

    def event_counts(self) -> dict[str, int]:
        """Event counts by type since :meth:`reset_stats`."""
        return {name: int(v) for name, v in zip(_STAT_NAMES, self.stats, strict=True)}

    def overlap_report(self) -> dict[str, float | int]:
        """Brute-force overlap check at ``self.time`` (independent of the cell lists).

        Returns ``max_relative_overlap`` (max of 1 − r/σ over pairs and particle–bead
        pairs; negative means a gap), ``n_overlaps`` (pairs overlapping by > 1e-9 σ) and
        ``min_floor_gap`` (min of z − (z_f + r), −inf... none without a floor).
        """
        pos, _ = self.state_at_time()
        worst, count, fgap = K.overlap_report(
            pos, self.radius, self.beads, self.bead_radius, self.geo, self.igeo
        )
        return {
            "max_relative_overlap": float(worst),
            "n_overlaps": int(count),
            "min_floor_gap": float(fgap) if math.isfinite(fgap) else None,
        }

    # ------------------------------------------------------------------ construction
    @classmethod
    def random_box(
        cls,
        n: int,
        density: float,
        seed: int,
        *,
        temperature: float = 1.0,
        radius: float = 1.0,
        restitution: float = 1.0,
        tc: float = 0.0,
    ) -> EDMDSystem:
        """Monodisperse spheres in a cubic periodic box without gravity.

        Sites of a simple cubic lattice (spacing > σ) are drawn at random and velocities
        from a Maxwellian, shifted to zero momentum and scaled to exactly ``temperature``.

        Parameters
        ----------
        n : int
            Number of spheres.
        density : float
            Reduced number density ρσ³ [-] (ν = πρσ³/6).
        seed : int
            Seed of ``numpy.random.default_rng``.
        temperature : float
            Initial T [m1 g R1] (mass 1).
        radius : float
            Sphere radius [R1] (σ = 2 radius).
        restitution : float
            e [-].
        tc : float
            TC-model duration.
        """
        rng = np.random.default_rng(seed)
        sigma = 2.0 * radius
        L = (n * sigma**3 / density) ** (1.0 / 3.0)
        m = int(math.ceil(n ** (1.0 / 3.0) - 1e-9))
        a = L / m
        if a <= sigma * (1.0 + 1e-6):
            raise ValueError("density too high for the lattice start")
        sites = rng.choice(m**3, size=n, replace=False)
        ijk = np.stack(np.unravel_index(np.sort(sites), (m, m, m)), axis=1)
        pos = (ijk + 0.5) * a
        vel = rng.normal(size=(n, 3)) * math.sqrt(temperature)
        vel -= vel.mean(axis=0)
        vel *= math.sqrt(3.0 * n * temperature / np.sum(vel * vel))
        box = np.array([[0.0, L]] * 3)
        return cls(
            pos,
            vel,
            np.full(n, radius),
            np.ones(n),
            np.zeros(n, dtype=np.int64),
            box,
            periodic=(True, True, True),
            restitution=restitution,
            tc=tc,
        )


def make_base(
    layout: str,
    box_width: float,
    bead_radius: float,
    rng: np.random.Generator,
    spacing: float = 1.0,
    jitter: float = 0.0,
) -> np.ndarray:
    """Centres of the fixed base beads, shape (M, 3), x, y in [0, box_width), z near 0.

    Parameters
    ----------
    layout : {"square", "hex", "random"}
        Arrangement (see the module docstring).
    box_width : float
        Period in x and y [R1].
    bead_radius : float
        r_b [R1].
    rng : numpy.random.Generator
        Source of the random layout and jitter.
    spacing : float
        Centre spacing (lattices) or exclusion diameter (random) in bead diameters, >= 1.
    jitter : float
        Vertical displacement amplitude in units of r_b: z ~ U(−j r_b, j r_b).
    """
    if spacing < 1.0:
        raise ValueError("base spacing must be >= 1 bead diameter")
    a = 2.0 * bead_radius * spacing
    L = box_width
    if layout == "square":
        m = max(1, int(math.floor(L / a + 1e-9)))
        g = (np.arange(m) + 0.5) * (L / m)
        xx, yy = np.meshgrid(g, g, indexing="ij")
        xy = np.column_stack([xx.ravel(), yy.ravel()])
    elif layout == "hex":
        mx = max(1, int(math.floor(L / a + 1e-9)))
        my = max(2, 2 * int(math.floor(L / (a * math.sqrt(3.0)) + 1e-9)))
        dx = L / mx
        dy = L / my
        if dx < a * (1 - 1e-9) or math.hypot(0.5 * dx, dy) < a * (1 - 1e-9):
            raise ValueError("hex base does not fit the box")
        pts = [
            ((i + 0.5 + 0.5 * (j % 2)) * dx, (j + 0.5) * dy) for j in range(my) for i in range(mx)
        ]
        xy = np.array(pts)
    elif layout == "random":
        # random sequential addition to saturation on a grid of candidate points
        cell = a / math.sqrt(2.0)
        m = int(math.ceil(L / cell))
        grid = -np.ones((m, m), dtype=np.int64)
        pts: list[tuple[float, float]] = []
        misses = 0
        while misses < 20000:
            x, y = rng.uniform(0.0, L, size=2)
            gx, gy = int(x / L * m) % m, int(y / L * m) % m
            ok = True
            for ox in range(-2, 3):
                for oy in range(-2, 3):
                    k = grid[(gx + ox) % m, (gy + oy) % m]
                    if k >= 0:
                        ddx = x - pts[k][0]
                        ddy = y - pts[k][1]
                        ddx -= L * round(ddx / L)
                        ddy -= L * round(ddy / L)
                        if ddx * ddx + ddy * ddy < a * a:
                            ok = False
                            break
                if not ok:
                    break
            if ok and grid[gx, gy] < 0:
                grid[gx, gy] = len(pts)
                pts.append((x, y))
                misses = 0
            else:
                misses += 1
        xy = np.array(pts)
    else:
        raise ValueError(f"base_layout must be one of {BASE_LAYOUTS}, got {layout!r}")
    z = (
        rng.uniform(-1.0, 1.0, size=len(xy)) * jitter * bead_radius
        if jitter > 0
        else np.zeros(len(xy))
    )
    return np.column_stack([xy, z])


def chute_system(
    *,
    n1: int,
    n2: int,
    radius_ratio: float,
    density_ratio: float,
    restitution,
    restitution_base,
    beta_deg: float,
    box_width: float,
    base_bead_radius: float,
    base_layout: str,
    lid_height: float | None,
    seed: int,
    base_spacing: float = 1.0,
    base_jitter: float = 0.0,
    tc: float = 1e-5,
    initial_temperature: float = 0.5,
    initial_order: str = "mixed",
    restitution_lid=1.0,
) -> EDMDSystem:
    """Build the chute at t = 0 from a seed (see the module docstring for the geometry).

    The particles start on a square lattice (spacing 2.1 × the largest radius) in layers
    above the base, species assigned by :func:`hardspheres.mc.order_species` (``initial_order``:
    random, species 1 below, or species 1 on top), velocities Maxwellian with
    ``initial_temperature`` (for mass 1; each species scaled by 1/√m).
    Returns the system; the beads are ``system.beads``.
    """
    rng = np.random.default_rng(seed)
    n = n1 + n2
    rr = float(radius_ratio)
    radii_s = np.array([1.0, rr])
    masses_s = np.array([1.0, density_ratio * rr**3])
    r_max = max(1.0 if n1 else 0.0, rr if n2 else 0.0)
    beads = make_base(base_layout, box_width, base_bead_radius, rng, base_spacing, base_jitter)
    z_floor = float(beads[:, 2].min()) - base_bead_radius
    z0 = float(beads[:, 2].max()) + base_bead_radius + r_max * 1.05
    a = 2.1 * r_max
    m = int(math.floor(box_width / a))
    layers = int(math.ceil(n / (m * m)))
    g = (np.arange(m) + 0.5) * (box_width / m)
    sites = np.array([(x, y, z0 + k * a) for k in range(layers) for x in g for y in g])[:n]
    species = order_species(n1, n2, initial_order, rng)
    radius = radii_s[species]
    mass = masses_s[species]
    vel = rng.normal(size=(n, 3)) * np.sqrt(initial_temperature / mass)[:, None]
    gravity = _chute_gravity(beta_deg)
    bed = float(sites[:, 2].max()) + r_max
    z_top = float(lid_height) if lid_height is not None else max(bed + 20.0, 3.0 * bed)
    box = np.array([[0.0, box_width], [0.0, box_width], [z_floor, z_top]])
    if lid_height is not None and bed > lid_height:
        raise ValueError(
            f"the initial lattice (top {bed:.3f} R1) does not fit under "
            f"lid_height = {lid_height} R1: raise lid_height or box_width"
        )
    return EDMDSystem(
        sites,
        vel,
        radius,
        mass,
        species,
        box,
        periodic=(True, True, False),
        gravity=gravity,
        restitution=restitution,
        restitution_base=restitution_base,
        restitution_lid=restitution_lid,
        floor_z=z_floor,
        lid_z=lid_height,
        beads=beads,
        bead_radius=base_bead_radius,
        tc=tc,
    )


# --------------------------------------------------------------------------- the run
def _drift(t: np.ndarray, y: np.ndarray) -> float | None:
    """Relative change of a least-squares line over the window: slope·(t_end−t_0)/|mean|."""
    if len(t) < 3 or not np.all(np.isfinite(y)):
        return None
    slope = np.polyfit(t, y, 1)[0]
    mean = abs(float(np.mean(y)))
    if mean == 0.0:
        return None
    return float(slope * (t[-1] - t[0]) / mean)


def _validate(p: dict[str, Any]) -> dict[str, Any]:
    def num(name, lo, hi=math.inf, lo_open=True):
        v = p[name]
        if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
            raise TypeError(f"{name} must be a number, got {v!r}")
        v = float(v)
        if not math.isfinite(v) or not (lo < v if lo_open else lo <= v) or not v <= hi:
            raise ValueError(
                f"{name}={v} out of range (finite, {'>' if lo_open else '>='} {lo}"
                f"{'' if hi == math.inf else f', <= {hi}'})"
            )
        return v

    q = dict(p)
    for name in ("n1", "n2", "seed"):
        if isinstance(p[name], bool) or not isinstance(p[name], int | np.integer) or p[name] < 0:
            raise ValueError(f"{name} must be a non-negative integer")
        q[name] = int(p[name])
    if q["n1"] + q["n2"] < 1:
        raise ValueError("n1 + n2 must be at least 1")
    q["radius_ratio"] = num("radius_ratio", 0.0, 1.0)
    q["density_ratio"] = num("density_ratio", 0.0)
    q["beta_deg"] = num("beta_deg", 0.0, 90.0, lo_open=False)
    q["box_width"] = num("box_width", 0.0)
    q["base_bead_radius"] = num("base_bead_radius", 0.0, 1.0)
    q["equilibration_time"] = num("equilibration_time", 0.0, lo_open=False)
    q["production_time"] = num("production_time", 0.0)
    q["frame_interval"] = num("frame_interval", 0.0)
    q["checkpoint_interval"] = num("checkpoint_interval", 0.0)
    q["base_spacing"] = num("base_spacing", 1.0, lo_open=False)
    q["base_jitter"] = num("base_jitter", 0.0, 1.0, lo_open=False)
    q["tc"] = num("tc", 0.0, lo_open=False)
    if q["kick_angle"] is not None:
        q["kick_angle"] = num("kick_angle", 0.0, 90.0, lo_open=False)
    q["kick_time"] = num("kick_time", 0.0, lo_open=False)
    if q["kick_time"] > q["equilibration_time"] * (1 + 1e-12):
        raise ValueError(
            "kick_time must not exceed equilibration_time (frames are taken at beta_deg only)"
        )
    kicks = q["kick_time"] / q["frame_interval"]
    if q["kick_angle"] is not None and abs(kicks - round(kicks)) > 1e-9:
        raise ValueError("kick_time must be a whole number of frame intervals")
    q["jam_temperature"] = num("jam_temperature", 0.0, lo_open=False)
    q["jam_samples"] = int(num("jam_samples", 0.0))
    q["max_collision_rate"] = num("max_collision_rate", 0.0)
    q["initial_order"] = check_initial_order(p.get("initial_order", "mixed"))
    if q["base_layout"] not in BASE_LAYOUTS:
        raise ValueError(f"base_layout must be one of {BASE_LAYOUTS}")
    if q["lid_height"] is not None:
        q["lid_height"] = num("lid_height", 0.0)
    q["restitution"] = _as_pair_matrix(p["restitution"], "restitution").tolist()
    q["restitution_base"] = _as_species_vector(p["restitution_base"], "restitution_base").tolist()
    q["restitution_lid"] = _as_species_vector(p["restitution_lid"], "restitution_lid").tolist()
    if q["frame_interval"] > q["production_time"] * (1 + 1e-12):
        raise ValueError("frame_interval must not exceed production_time")
    if q["lid_height"] is not None:
        top = chute_lattice_top(
            q["n1"],
            q["n2"],
            q["radius_ratio"],
            q["box_width"],
            q["base_bead_radius"],
            q["base_jitter"],
        )
        if top > q["lid_height"]:
            raise ValueError(
                f"the initial lattice reaches z = {top:.3f} R1, above lid_height = "
                f"{q['lid_height']} R1: raise lid_height or box_width"
            )
    return q


def check_settings(**settings: Any) -> dict[str, Any]:
    """Check the arguments of :func:`run_edmd` (all but the paths) without running anything.

    The same checks :func:`run_edmd` makes first, for a configuration check before any job
    runs. Returns the validated settings; raises ``TypeError``/``ValueError`` naming the argument.
    """
    keys = (
        "n1",
        "n2",
        "radius_ratio",
        "density_ratio",
        "restitution",
        "restitution_base",
        "beta_deg",
        "box_width",
        "base_bead_radius",
        "base_layout",
        "lid_height",
        "equilibration_time",
        "production_time",
        "frame_interval",
        "checkpoint_interval",
        "seed",
        "base_spacing",
        "base_jitter",
        "tc",
        "jam_temperature",
        "jam_samples",
        "max_collision_rate",
        "kick_angle",
        "kick_time",
        "initial_order",
        "restitution_lid",
    )
    return _validate(_with_defaults({k: settings[k] for k in keys if k in settings}))


class EDMDEngine(ChunkedRun):
    """The chute flow as an engine of :class:`granseg.engine.Engine` (time in √(R1/g)).

    Samples (time series and frames) are taken every ``frame_interval``; frames are written
    from ``frames_start`` on (the workflow: the end of the kick, i.e. the mixed start of the
    flow at ``beta_deg``; :func:`run_edmd`: the end of ``equilibration_time``).
    ``analysis_start`` is the larger of ``frames_start`` and ``equilibration_time`` (a minimum
    discard; the convergence gate chooses the analysed window).
    """

    name = "edmd"
    time_unit = "sqrt(R1/g)"
    kind = "hardspheres.edmd"
    version = _CKPT_VERSION
    RUN_LENGTH_KEYS = ("production_time", "checkpoint_interval", "equilibration_time")

    def __init__(
        self,
        params: dict[str, Any],
        frames_path,
        checkpoint_path,
        *,
        frames_start: float,
        progress: bool = False,
    ) -> None:
        self.params = params
        self.progress = progress
        self.frames_start = float(frames_start)
        self._init_files(frames_path, checkpoint_path)
        self._fresh_state()
        self._resume()
        self.rep0 = self._overlaps("at start")
        self.kernel_time = 0.0
        self.coll_run = 0
        self.wall = 0.0

    @classmethod
    def open(cls, settings: dict[str, Any], workdir: Path) -> EDMDEngine:
        """Resume or start the chute of ``settings`` (the workflow's ``edmd`` settings)."""
        params = _validate(_with_defaults(cls._settings(settings)))
        kick = params["kick_time"] if params["kick_angle"] is not None else 0.0
        return cls(
            params,
            Path(workdir) / "frames.dump",
            Path(workdir) / "checkpoint.npz",
            frames_start=kick,
        )

    def _match_params(self) -> dict[str, Any]:
        return {**super()._match_params(), "frames_start": self.frames_start}

    def _fresh_state(self) -> None:
        p = self.params
        self.sys = chute_system(
            n1=p["n1"],
            n2=p["n2"],
            radius_ratio=p["radius_ratio"],
            density_ratio=p["density_ratio"],
            restitution=p["restitution"],
            restitution_base=p["restitution_base"],
            beta_deg=p["beta_deg"],
            box_width=p["box_width"],
            base_bead_radius=p["base_bead_radius"],
            base_layout=p["base_layout"],
            lid_height=p["lid_height"],
            seed=p["seed"],
            base_spacing=p["base_spacing"],
            base_jitter=p["base_jitter"],
            tc=p["tc"],
            initial_order=p["initial_order"],
            restitution_lid=p["restitution_lid"],
        )
        self.gravity_flow = self.sys.gravity.copy()
        self.kicking = p["kick_angle"] is not None and p["kick_time"] > 0.0
        if self.kicking:
            self.sys.set_gravity(_chute_gravity(p["kick_angle"]))
        self.dt_f = p["frame_interval"]
        self.k_kick_end = int(round(p["kick_time"] / self.dt_f)) if self.kicking else 0
        self.k = 0
        self.frame_steps: list[int] = []
        self.series: dict[str, list] = {
            "t": [],
            "ke": [],
            "ux": [],
            "uz": [],
            "zcm": [],
            "T": [],
            "collisions": [],
            # cumulative exchange with the base (beads and floor) since t = 0, for the
            # fluctuation-energy flux through the base
            # (analysis.observables.regime.base_energy_flux)
            "base_de": [],
            "base_dpx": [],
            "base_vx": [],
            "base_n": [],
        }
        self.n_coll_total = 0
        self.t_last_ckpt = 0.0
        L = p["box_width"]
        self.box = np.array([[0.0, L], [0.0, L], [self.sys.box[2, 0], self.sys.box[2, 1]]])

    def _state(self) -> dict[str, Any]:
        s = self.sys
        return {
            "time": s.time,
            "pos": s.pos,
            "vel": s.vel,
            "tcoll": s.tcoll,
            "cnt": s.cnt,
            "lastp": s.lastp,
            "stats": s.stats,
            "fstats": s.fstats,
            "k": self.k,
            "frame_steps": self.frame_steps,
            "series": self.series,
            "n_coll_total": self.n_coll_total,
            "t_last_ckpt": self.t_last_ckpt,
        }

    def _restore(self, ck: dict[str, Any]) -> None:
        s = self.sys
        s.time = float(ck["time"])
        s.pos[:] = ck["pos"]
        s.vel[:] = ck["vel"]
        s.tl[:] = s.time
        for name in ("tcoll", "cnt", "lastp", "stats", "fstats"):
            getattr(s, name)[:] = ck[name]
        s.synchronize()
        self.k = int(ck["k"])
        self.frame_steps = list(ck["frame_steps"])
        self.series = ck["series"]
        self.n_coll_total = int(ck["n_coll_total"])
        self.t_last_ckpt = float(ck["t_last_ckpt"])
        if self.kicking and self.k >= self.k_kick_end:
            s.set_gravity(self.gravity_flow)

    def _overlaps(self, when: str) -> dict[str, Any]:
        rep = self.sys.overlap_report()
        if rep["n_overlaps"] or (rep["min_floor_gap"] is not None and rep["min_floor_gap"] < -1e-9):
            raise RuntimeError(f"invalid state {when}: {rep}")
        return rep

    def time(self) -> float:
        return self.k * self.dt_f

    def _sample(self, t_k: float, nc: int) -> None:
        """Append the time series at sample time ``t_k``; stop a jammed bed."""
        s, series = self.sys, self.series
        self.n_coll_total += nc
        m = s.mass
        mt = m.sum()
        u = (m[:, None] * s.vel).sum(axis=0) / mt
        c = s.vel - u
        series["t"].append(t_k)
        series["ke"].append(float(0.5 * np.sum(m * np.sum(s.vel * s.vel, axis=1)) / s.n))
        series["ux"].append(float(u[0]))
        series["uz"].append(float(u[2]))
        series["zcm"].append(float(np.sum(m * s.pos[:, 2]) / mt))
        series["T"].append(float(np.sum(m * np.sum(c * c, axis=1)) / (3 * s.n)))
        series["collisions"].append(self.n_coll_total)
        fs = s.fstats
        series["base_de"].append(float(fs[K.F_BASE_DE]))
        series["base_dpx"].append(float(fs[K.F_BASE_DPX]))
        series["base_vx"].append(float(fs[K.F_BASE_VX]))
        series["base_n"].append(float(fs[K.F_BASE_N]))
        _check_jam(series["T"], t_k, self.params)

    def _run_to(self, fh, until: float) -> None:
        n_until = int(math.floor(until / self.dt_f + 1e-9))  # samples k at k * dt_f
        bar = self._bar(n_until)
        w_start = time.perf_counter()
        s, dt_f = self.sys, self.dt_f
        try:
            while self.k < n_until:
                self.k += 1
                t_k = self.k * dt_f
                w0 = time.perf_counter()
                nc = _advance_guarded(s, t_k, self.params["max_collision_rate"])
                s.synchronize()
                self.kernel_time += time.perf_counter() - w0
                self.coll_run += nc
                self._sample(t_k, nc)
                if self.kicking and self.k == self.k_kick_end:
                    s.set_gravity(self.gravity_flow)
                if t_k >= self.frames_start - 1e-9 * dt_f:
                    text = _frame_text(
                        Frame(
                            step=self.n_coll_total,
                            box=self.box,
                            ids=np.arange(1, s.n + 1),
                            types=s.species + 1,
                            radius=s.radius,
                            pos=s.pos,
                            vel=s.vel,
                        )
                    )
                    self._emit(fh, text, t_k)
                    self.frame_steps.append(self.n_coll_total)
                if (
                    t_k - self.t_last_ckpt >= self.params["checkpoint_interval"] - 1e-9 * dt_f
                    and self.k < n_until
                ):
                    self.t_last_ckpt = t_k
                    self._save(fh)
                if bar is not None:
                    bar.n = round(t_k, 6)
                    bar.set_postfix_str(
                        f"{self.coll_run / max(self.kernel_time, 1e-9):.3g} events/s", refresh=True
                    )
        finally:
            self.wall += time.perf_counter() - w_start
            if bar is not None:
                bar.close()

    @staticmethod
    def _append(fh, text: str) -> None:
        _append_frame(fh, text)

    def _bar(self, n_until: int):
        if not self.progress:
            return None
        from tqdm.auto import tqdm

        return tqdm(
            total=round(n_until * self.dt_f, 6),
            initial=round(self.time(), 6),
            unit="t",
            desc="EDMD",
            dynamic_ncols=True,
            bar_format="{l_bar}{bar}| t={n:.1f}/{total:.1f} [{elapsed}<{remaining}{postfix}]",
        )

    def _check_end(self) -> None:
        self.rep_end = self._overlaps("at the end")

    def _masses(self) -> np.ndarray:
        return np.array([1.0, self.params["density_ratio"] * self.params["radius_ratio"] ** 3])

    def _analysis_start(self) -> float:
        return max(self.frames_start, self.params["equilibration_time"])

    def _z_origin(self) -> float:
        return 0.0  # the plane of the base-bead centres

    def details(self) -> dict[str, Any]:
        """Events, overlap checks, the time series and its drift diagnostic."""
        s, p = self.sys, self.params
        tt = np.asarray(self.series["t"])
        prod = tt >= self._analysis_start() - 1e-9 * self.dt_f
        drift = {
            key: _drift(tt[prod], np.asarray(self.series[key])[prod]) for key in ("ux", "ke", "zcm")
        }
        stationary = all(v is not None and abs(v) < 0.1 for v in drift.values())
        return {
            "units": "R1 = m1 = g = 1; time sqrt(R1/g)",
            "versions": versions(),
            "n": s.n,
            "species_counts": [p["n1"], p["n2"]],
            "radius": [1.0, p["radius_ratio"]],
            "mass": self._masses().tolist(),
            "gravity": s.gravity.tolist(),
            "floor_z": s.floor_z,
            "cells": s.n_cells.tolist(),
            "base_beads": {"radius": s.bead_radius, "positions": s.beads.tolist()},
            "kick_time": p["kick_time"] if self.kicking else 0.0,
            "frames": {
                "n": len(self.frame_times),
                "times": list(self.frame_times),
                "steps": list(self.frame_steps),
                "step_meaning": "collisions executed since t = 0",
            },
            "events": s.event_counts(),
            "collisions_total": self.n_coll_total,
            "tc": p["tc"],
            "tc_triggers": int(s.stats[K.S_TC]),
            "energy_dissipated": float(s.fstats[K.F_ELOSS]),
            "overlap_checks": {
                "at_start": self.rep0,
                "at_end": getattr(self, "rep_end", None),
                "max_relative_overlap_at_collisions": float(s.fstats[K.F_MAXOVER]),
                "collisions_with_overlap": int(s.stats[K.S_OVERLAP]),
            },
            "timeseries": self.series,
            "stationarity": {
                "relative_drift_over_production": drift,
                "stationary": stationary,
                "criterion": "|slope x production_time / mean| < 0.1 for the "
                "mean u_x, kinetic energy per particle and z_cm",
            },
            "resumed_from_time": self.resumed_from,
            "wall_seconds": self.wall,
            "kernel_seconds": self.kernel_time,
            "events_per_second": (
                self.coll_run / self.kernel_time if self.kernel_time > 0 else None
            ),
            "checkpoint_path": str(self.checkpoint_path),
        }


_RUN_DEFAULTS = dict(
    base_spacing=1.0,
    base_jitter=0.0,
    tc=1e-5,
    jam_temperature=5e-3,
    jam_samples=10,
    max_collision_rate=1e4,
    kick_angle=None,
    kick_time=0.0,
    initial_order="mixed",
    lid_height=None,
    restitution_lid=1.0,
)


def _with_defaults(settings: dict[str, Any]) -> dict[str, Any]:
    return {**_RUN_DEFAULTS, **settings}


def run_edmd(
    frames_path,
    meta_path,
    *,
    n1: int,
    n2: int,
    radius_ratio: float,
    density_ratio: float,
    restitution,
    restitution_base,
    beta_deg: float,
    box_width: float,
    base_bead_radius: float,
    base_layout: str,
    lid_height: float | None,
    equilibration_time: float,
    production_time: float,
    frame_interval: float,
    checkpoint_interval: float,
    seed: int,
    checkpoint_path=None,
    progress: bool = True,
    base_spacing: float = 1.0,
    base_jitter: float = 0.0,
    tc: float = 1e-5,
    jam_temperature: float = 5e-3,
    jam_samples: int = 10,
    max_collision_rate: float = 1e4,
    kick_angle: float | None = None,
    kick_time: float = 0.0,
    initial_order: str = "mixed",
    restitution_lid=1.0,
) -> dict:
    """Run the inelastic hard-sphere chute and write frames and metadata.

    :class:`EDMDEngine` run to ``equilibration_time + production_time`` with frames from
    ``equilibration_time`` on.

    Parameters
    ----------
    frames_path, meta_path : str or os.PathLike
        Output frames (LAMMPS dump text) and metadata (JSON).
    n1, n2 : int
        Numbers of species-1 (large/heavy, radius 1, mass 1) and species-2 particles.
    radius_ratio : float
        R̄ = R2/R1 in (0, 1] [-].
    density_ratio : float
        ρ̄ = ρ_s2/ρ_s1 [-]; m̄ = ρ̄ R̄³.
    restitution : float or 2x2
        Particle–particle e per species pair [-] (paper: 0.9).
    restitution_base : float or 2
        Particle–base (beads and floor) e per species [-].
    restitution_lid : float or 2
        Particle–lid e per species [-] (1: elastic lid).
    beta_deg : float
        Inclination β [degrees].
    box_width : float
        Period in x and y [R1] (paper: 15 large diameters = 30).
    base_bead_radius : float
        r_b [R1] (paper: 0.5).
    base_layout : {"square", "hex", "random"}
        Base arrangement (:func:`make_base`).
    lid_height : float or None
        Height of a hard lid [R1], or None for none.
    equilibration_time, production_time : float
        Durations [√(R1/g)]; frames are written during production only.
    frame_interval : float
        Time between frames (and time-series samples) [√(R1/g)].
    checkpoint_interval : float
        Time between checkpoints [√(R1/g)] (taken at the next frame time).
    seed : int
        Seed of ``numpy.random.default_rng`` (base layout, initial state).
    checkpoint_path : str or os.PathLike, optional
        Default ``<frames_path>.ckpt``; deleted when the run completes.
    progress : bool
        Show a tqdm bar with simulated time and events/s.
    base_spacing, base_jitter : float
        Base roughness knobs (:func:`make_base`).
    tc : float
        TC-model duration [√(R1/g)].
    jam_temperature : float
        The bed counts as jammed when its temperature about the bed-mean velocity,
        :math:`\\sum_i m_i|\\mathbf v_i-\\mathbf u|^2/(3N)` (which includes the shear of a flowing
        bed), stays below this value [m1 g R1] for ``jam_samples`` consecutive frame intervals
        (measured: ≥ 0.05 in the flowing 600-sphere chutes at 12–13°, below 0.01 about ten
        time units before a decelerating bed comes to rest); 0 disables the check.
    jam_samples : int
        Consecutive samples below ``jam_temperature`` that stop the run.
    kick_angle : float or None
        Inclination [degrees] of a start-up stage of ``kick_time`` time units before the flow
        runs at ``beta_deg`` (a bed started at rest can jam at an angle where a flowing bed
        keeps flowing; the kick starts it, as for the DEM, docs/theory.md §11). None: no kick.
    kick_time : float
        Duration of the kick [√(R1/g)], a whole number of frame intervals, at most
        ``equilibration_time``.
    max_collision_rate : float
        Inelastic-collapse guard: collisions per particle per unit time [√(g/R1)] above which
        the run stops (checked every 200 N collisions over the whole bed). Measured: 3–15 in
        the flowing 600-sphere chutes at 12–13°, 500–2000 and rising once a bed comes to rest;
        a few particles resting on the base while the rest falls onto it (start-up with a
        low base restitution) pass 10³, hence the default 10⁴.
    initial_order : {"mixed", "sorted", "reverse"}
        Species order of the initial lattice (:func:`chute_system`).

    Returns
    -------
    dict
        The metadata also written to ``meta_path``.

    Raises
    ------
    ChuteStopped
        The bed jammed or collapsed (see ``jam_temperature``, ``max_collision_rate``): no
        steady flow exists at this angle on this base; the message says what to change.
    """
    params = _validate(
        dict(
            n1=n1,
            n2=n2,
            radius_ratio=radius_ratio,
            density_ratio=density_ratio,
            restitution=restitution,
            restitution_base=restitution_base,
            beta_deg=beta_deg,
            box_width=box_width,
            base_bead_radius=base_bead_radius,
            base_layout=base_layout,
            lid_height=lid_height,
            equilibration_time=equilibration_time,
            production_time=production_time,
            frame_interval=frame_interval,
            checkpoint_interval=checkpoint_interval,
            seed=seed,
            base_spacing=base_spacing,
            base_jitter=base_jitter,
            tc=tc,
            jam_temperature=jam_temperature,
            jam_samples=jam_samples,
            max_collision_rate=max_collision_rate,
            kick_angle=kick_angle,
            kick_time=kick_time,
            initial_order=initial_order,
            restitution_lid=restitution_lid,
        )
    )
    frames_path, meta_path, partial, ckpt = run_paths(frames_path, meta_path, checkpoint_path)
    eng = EDMDEngine(
        params,
        partial,
        ckpt,
        frames_start=params["equilibration_time"],
        progress=progress,
    )
    eng.advance(params["equilibration_time"] + params["production_time"])
    legacy = legacy_record("hardspheres.edmd", eng.finalize())
    eng.publish(frames_path, meta_path, legacy)
    return legacy


def run_regime_point(
    frames_path, meta_path, *, duration: float, settings: dict[str, Any]
) -> dict[str, Any]:
    """Run one point of a regime map for a fixed time and record how the flow ended.

    Unlike a case of the workflow, a point is not run until converged: it runs ``duration``
    time units from the (kicked) start, and a bed that comes to rest or collapses inelastically
    is an outcome, not an error: :class:`ChuteStopped` is caught and recorded under
    ``stopped`` (``reason``, ``time``, ``message``), with the frames and the time series up to
    the stop. The classification (rest, steady, runaway) is the analysis's
    (:func:`analysis.observables.regime.classify_regime`). Frames are written from the end of the
    kick on; a killed run resumes from its checkpoint.

    Parameters
    ----------
    frames_path, meta_path : str or os.PathLike
        Published frames (LAMMPS dump text) and metadata (JSON).
    duration : float
        Simulated time from t = 0 (kick included) [√(R1/g)].
    settings : dict
        The chute's settings as for :meth:`EDMDEngine.open` (the ``edmd`` block with the
        point's angle, base and boundary, and ``radius_ratio``, ``density_ratio``, ``seed``).

    Returns
    -------
    dict
        The metadata written to ``meta_path`` (the engine record plus ``stopped`` and
        ``duration``).
    """
    params = _validate(_with_defaults(EDMDEngine._settings(settings)))
    if not duration > 0.0:
        raise ValueError(f"regime point: duration must be positive, got {duration!r}")
    frames_path, meta_path = Path(frames_path), Path(meta_path)
    kick = params["kick_time"] if params["kick_angle"] is not None else 0.0
    eng = EDMDEngine(
        params,
        frames_path.with_name(frames_path.name + ".partial"),
        frames_path.with_name(frames_path.name + ".ckpt"),
        frames_start=kick,
    )
    stopped = None
    try:
        eng.advance(float(duration))
    except ChuteStopped as err:
        stopped = {"reason": err.reason, "time": float(err.time), "message": str(err)}
    meta = {**eng.metadata(), "stopped": stopped, "duration": float(duration)}
    eng.publish(frames_path, meta_path, meta)
    return meta


def _chute_gravity(beta_deg: float) -> np.ndarray:
    """g = (sin β, 0, −cos β) in the chute frame [g]."""
    b = math.radians(beta_deg)
    return np.array([math.sin(b), 0.0, -math.cos(b)])


def _advance_guarded(sys_: EDMDSystem, t_stop: float, max_rate: float) -> int:
    """Run to ``t_stop`` in chunks of 200 N collisions; stop a collapsing bed.

    Chunking changes nothing in the trajectory (the event loop stops and restarts between
    two events). A chunk that advances the clock by less than 200 / ``max_rate`` means more
    than ``max_rate`` collisions per particle per unit time: inelastic collapse.
    """
    chunk = 200 * sys_.n
    total = 0
    while True:
        t0 = sys_.time
        nc = sys_.run(n_events=chunk, t_stop=t_stop)
        total += nc
        if nc < chunk:
            return total
        rate = nc / (sys_.n * max(sys_.time - t0, 1e-300))
        if rate > max_rate:
            raise ChuteStopped(
                f"inelastic collapse at t = {sys_.time:.4g}: {rate:.3g} collisions per particle "
                f"per unit time (max_collision_rate = {max_rate:.3g}); the bed has come to rest. "
                "No flow at this angle on this base: raise beta_deg or make the base smoother "
                "(smaller base_spacing), or start from a flowing state.",
                time=sys_.time,
                reason="collapse",
            )


def _check_jam(temps: list, t: float, params: dict[str, Any]) -> None:
    """Raise :class:`ChuteStopped` if the last ``jam_samples`` temperatures are all low."""
    m = params["jam_samples"]
    thr = params["jam_temperature"]
    if thr <= 0.0 or len(temps) < m:
        return
    recent = temps[-m:]
    if max(recent) < thr:
        raise ChuteStopped(
            f"the bed jammed: its temperature stayed below jam_temperature = {thr:.3g} m1 g R1 "
            f"for {m} frame intervals up to t = {t:.4g} (last {recent[-1]:.3g}). No flow at "
            f"beta_deg = {params['beta_deg']} on this base: raise beta_deg or make the base "
            "smoother (smaller base_spacing).",
            time=t,
            reason="jammed",
        )


def _frame_text(frame: Frame) -> str:
    import io

    buf = io.StringIO()
    write_frame(buf, frame)
    return buf.getvalue()


def _append_frame(fh, text: str) -> None:
    """Append one formatted frame to the binary partial file (separate for testing)."""
    fh.write(text.encode())
