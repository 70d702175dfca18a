r"""Metropolis Monte Carlo of a binary mixture of elastic hard spheres in gravity.

The isothermal elastic case of Khakhar, McCarthy & Ottino (1999), Sec. IV.A; acceptance
rules of docs/theory.md §6. Dimensionless units R1 = m1 = g = 1: species 1 has radius 1 and mass
1, species 2 radius R̄ and mass m̄ = ρ̄ R̄³; T̄ = T/(m1 g R1).

Box: x, y in [0, L) periodic, a hard floor (z_i >= R_i) and a hard lid (z_i <= H - R_i).
The equilibrium weight is

.. math::

    \pi(\mathbf r^N) \propto \exp\Big(-\sum_i \bar m_i \bar z_i / \bar T\Big)
    \times \mathbf 1[\text{no overlaps, all inside the box}].

A sweep is N trial moves. Each is, with probability ``swap_fraction`` (when both species are
present), an exchange of the positions of a random unlike pair, accepted with
:math:`\min(1, e^{-(\bar m_i-\bar m_k)(\bar z_k-\bar z_i)/\bar T})` (Eq. 56b) when neither
lands on another sphere or a wall; otherwise a displacement of a random particle by a uniform
vector in :math:`[-\delta_s, \delta_s]^3`, accepted with
:math:`\min(1, e^{-\bar m_i \Delta\bar z/\bar T})` (Eq. 56a) when it creates no overlap.
δ_s (one per species) is tuned toward ``target_acceptance`` during equilibration only, then
frozen, so production samples the exact Metropolis chain.

Output
------
Production frames every ``frame_interval`` sweeps in LAMMPS ``dump custom`` text
(:func:`granseg.frames.write_frame`; ``step`` is the global sweep number counted from the start
of equilibration), and a JSON metadata file (every parameter, seed, versions, acceptance
rates, final δ, highest sphere top vs the lid, speed, mean species heights with block
errors and a thinned centre-of-mass trace for judging equilibration).

Kill and resume
---------------
Frames go to ``<frames_path>.partial`` and are moved into place atomically at the end.
Every ``checkpoint_interval`` sweeps the state (positions, δ, sweep, RNG state, byte length of
the partial frames file, statistics) is saved atomically to ``checkpoint_path`` (default
``<frames_path>.ckpt``). A rerun with the same arguments resumes from it and writes frames
byte-identical to an uninterrupted run. A checkpoint written with *different* arguments (or
one that cannot be used, e.g. its partial file is missing) is **ignored with a
RuntimeWarning** and the run starts afresh: a changed parameter in the workflow then simply
reruns, and a stale state is never mixed into new output. The checkpoint is deleted when the
run completes.

Engine
------
:class:`MCEngine` is the same chain behind the engine contract of :mod:`granseg.engine` (time
in sweeps from the start, frames from the end of δ tuning, resumable ``advance(until)``), which
the workflow runs until converged (:mod:`granseg.converge`); :func:`run_mc` runs it for a fixed
number of sweeps. ``initial_order`` (``mixed``, ``sorted``, ``reverse``) sets the species order
of the initial lattice, so that a second start from the other side brackets the steady state.
"""

from __future__ import annotations

import io
import json
import math
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from granseg import cells as C
from granseg.engine import INITIAL_ORDERS
from granseg.frames import Frame, write_frame
from hardspheres import _mc_kernels as K
from hardspheres._run import ChunkedRun, legacy_record, run_paths, versions
from hardspheres.packing import MC_PACKING_LIMIT, check_mc_packing, mc_lattice_top

__all__ = [
    "run_mc",
    "MCEngine",
    "check_settings",
    "check_packing",
    "initial_lattice",
    "count_overlaps",
    "LID_MARGIN",
]

#: The lid counts as "reached" if a sphere top came within this distance of it [R1].
LID_MARGIN = 2.0
#: δ is retuned every this many equilibration sweeps.
TUNE_INTERVAL = 10
#: at most this many points in each centre-of-mass trace of the metadata.
TRACE_POINTS = 1000
_CKPT_VERSION = 2
_PACKING_LIMIT = MC_PACKING_LIMIT


# --------------------------------------------------------------------------- validation
def _check_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return int(value)


def _check_float(
    name: str,
    value: Any,
    *,
    lo: float,
    hi: float = math.inf,
    lo_open: bool = True,
    hi_open: bool = True,
) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    ok_lo = v > lo if lo_open else v >= lo
    ok_hi = v < hi if hi_open else v <= hi
    if not (math.isfinite(v) and ok_lo and ok_hi):
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name} must be finite and in {lb}{lo}, {hi}{rb}, got {value!r}")
    return v


def _validate(p: dict[str, Any]) -> dict[str, Any]:
    q: dict[str, Any] = {}
    q["n1"] = _check_int("n1", p["n1"], 0)
    q["n2"] = _check_int("n2", p["n2"], 0)
    if q["n1"] + q["n2"] < 1:
        raise ValueError("n1 + n2 must be at least 1")
    q["radius_ratio"] = _check_float("radius_ratio", p["radius_ratio"], lo=0.0)
    q["density_ratio"] = _check_float("density_ratio", p["density_ratio"], lo=0.0)
    q["temperature"] = _check_float("temperature", p["temperature"], lo=0.0)
    q["box_width"] = _check_float("box_width", p["box_width"], lo=0.0)
    q["lid_height"] = _check_float("lid_height", p["lid_height"], lo=0.0)
    q["equilibration_sweeps"] = _check_int("equilibration_sweeps", p["equilibration_sweeps"], 0)
    q["production_sweeps"] = _check_int("production_sweeps", p["production_sweeps"], 1)
    q["frame_interval"] = _check_int("frame_interval", p["frame_interval"], 1)
    if q["frame_interval"] > q["production_sweeps"]:
        raise ValueError(
            f"frame_interval ({q['frame_interval']}) must not exceed "
            f"production_sweeps ({q['production_sweeps']}): no frame would be written"
        )
    q["checkpoint_interval"] = _check_int("checkpoint_interval", p["checkpoint_interval"], 1)
    q["swap_fraction"] = _check_float(
        "swap_fraction", p["swap_fraction"], lo=0.0, hi=1.0, lo_open=False
    )
    q["target_acceptance"] = _check_float(
        "target_acceptance", p["target_acceptance"], lo=0.0, hi=1.0
    )
    q["seed"] = _check_int("seed", p["seed"], 0)
    q["initial_order"] = check_initial_order(p.get("initial_order", "mixed"))
    unknown = sorted(set(p) - set(q))
    if unknown:
        raise TypeError(f"unknown MC setting(s) {', '.join(unknown)}")

    r_max = max(1.0 if q["n1"] else 0.0, q["radius_ratio"] if q["n2"] else 0.0)
    if q["box_width"] < 4.0 * r_max:
        raise ValueError(
            f"box_width ({q['box_width']}) must be at least 4 x the largest radius "
            f"({4.0 * r_max}) for the periodic minimum image to be unique"
        )
    if q["lid_height"] <= 2.0 * r_max:
        raise ValueError(
            f"lid_height ({q['lid_height']}) must exceed the largest diameter ({2.0 * r_max})"
        )
    vol = 4.0 / 3.0 * math.pi * (q["n1"] + q["n2"] * q["radius_ratio"] ** 3)
    nu = vol / (q["box_width"] ** 2 * q["lid_height"])
    if nu > _PACKING_LIMIT:
        raise ValueError(
            f"the spheres fill {nu:.3f} of the box (limit {_PACKING_LIMIT}): "
            f"raise lid_height or box_width"
        )
    top = mc_lattice_top(q["n1"], q["n2"], q["radius_ratio"], q["box_width"])
    if top > q["lid_height"]:
        raise ValueError(
            f"the initial lattice reaches z = {top:.3f}, above lid_height = "
            f"{q['lid_height']}: raise lid_height or box_width"
        )
    return q


def check_settings(**settings: Any) -> dict[str, Any]:
    """Check the arguments of :func:`run_mc` (all but the paths) without running anything.

    The same checks :func:`run_mc` makes first, for a configuration check before any job runs.
    Returns the validated settings; raises ``TypeError``/``ValueError`` naming the argument.
    """
    keys = (
        "n1",
        "n2",
        "radius_ratio",
        "density_ratio",
        "temperature",
        "box_width",
        "lid_height",
        "equilibration_sweeps",
        "production_sweeps",
        "frame_interval",
        "checkpoint_interval",
        "swap_fraction",
        "target_acceptance",
        "seed",
    )
    return _validate({k: settings[k] for k in keys})


def check_packing(**settings: Any) -> float:
    """Refuse a box that cannot hold its particles (:func:`hardspheres.packing.check_mc_packing`).

    A start-up check of the workflow (``granseg.engine.ENGINES["mc"].checks``), made before
    :func:`check_settings` so that an overfull box is reported as such.

    Parameters
    ----------
    **settings
        The run settings; ``n1``, ``n2``, ``radius_ratio``, ``box_width`` and ``lid_height``
        are read [-, -, -, R1, R1].

    Returns
    -------
    float
        The mean volume fraction, when it is acceptable.

    Raises
    ------
    ValueError
        Naming the settings that decide the packing.
    """
    return check_mc_packing(
        **{k: settings[k] for k in ("n1", "n2", "radius_ratio", "box_width", "lid_height")},
        where="with mc.n1/mc.n2/box_width/mc.lid_height",
    )


# --------------------------------------------------------------------------- set-up helpers
def check_initial_order(order: Any) -> str:
    """``order`` if it is one of :data:`granseg.engine.INITIAL_ORDERS`, else a ValueError."""
    if order not in INITIAL_ORDERS:
        raise ValueError(f"initial_order must be one of {', '.join(INITIAL_ORDERS)}, got {order!r}")
    return str(order)


def order_species(n1: int, n2: int, order: str, rng: np.random.Generator) -> np.ndarray:
    """Species (0 = species 1, 1 = species 2) of lattice sites listed from the bottom up.

    ``mixed``: a random permutation (drawn from ``rng``); ``sorted``: species 1 on the lowest
    sites, species 2 above; ``reverse``: species 2 lowest, species 1 on top.
    """
    species = np.zeros(n1 + n2, dtype=np.int64)
    species[n1:] = 1
    order = check_initial_order(order)
    if order == "mixed":
        return species[rng.permutation(n1 + n2)]
    return species if order == "sorted" else species[::-1].copy()


def initial_lattice(
    n1: int,
    n2: int,
    radius_ratio: float,
    box_width: float,
    lid_height: float,
    rng: np.random.Generator,
    nu_start: float = 0.25,
    order: str = "mixed",
) -> tuple[np.ndarray, np.ndarray]:
    r"""Non-overlapping start: a square-lattice stack of layers filled from the floor up.

    In-plane spacing s = L/p with the largest p such that s >= a = 2 R_max (1 + 1e-9).
    The layer spacing is stretched from a toward a local packing fraction ``nu_start``,

    .. math:: a_z = \max\left(a, \frac{\bar v}{s^2 \nu_\mathrm{start}}\right),

    (v̄ the mean sphere volume) but no more than the lid allows, so the start is neither
    jammed nor needlessly tall. Species are assigned by :func:`order_species` (sites are
    numbered layer by layer from the floor up).

    Parameters
    ----------
    n1, n2 : int
        Numbers of species 1 (radius 1) and species 2 (radius ``radius_ratio``).
    radius_ratio : float
        R̄ = R2/R1 [-].
    box_width, lid_height : float
        L and H [R1].
    rng : numpy.random.Generator
        Source of the species permutation.
    nu_start : float
        Target local packing fraction of the lattice [-].
    order : {"mixed", "sorted", "reverse"}
        Species order (:func:`order_species`): random, species 1 below, or species 1 on top.

    Returns
    -------
    pos : numpy.ndarray
        (N, 3) positions [R1].
    species : numpy.ndarray
        (N,) int64, 0 for species 1 and 1 for species 2.

    Raises
    ------
    ValueError
        If the lattice does not fit under the lid (the message names ``lid_height``).
    """
    n = n1 + n2
    r_max = max(1.0 if n1 else 0.0, radius_ratio if n2 else 0.0)
    a = 2.0 * r_max * (1.0 + 1e-9)
    per_row = int(box_width // a)
    if per_row < 1:
        raise ValueError(f"box_width ({box_width}) is narrower than one lattice cell ({a})")
    per_layer = per_row * per_row
    layers = -(-n // per_layer)
    spacing = box_width / per_row
    top = r_max + (layers - 1) * a + r_max
    if top > lid_height:
        raise ValueError(
            f"the initial lattice ({layers} layers, top {top:.3f}) does not fit "
            f"under lid_height={lid_height}: raise lid_height or box_width"
        )
    v_mean = 4.0 / 3.0 * math.pi * (n1 + n2 * radius_ratio**3) / n
    a_z = max(a, v_mean / (spacing**2 * nu_start))
    if layers > 1:
        a_z = max(a, min(a_z, (lid_height - 2.0 * r_max) / (layers - 1)))
    k = np.arange(n)
    layer, rem = np.divmod(k, per_layer)
    iy, ix = np.divmod(rem, per_row)
    pos = np.empty((n, 3))
    pos[:, 0] = (ix + 0.5) * spacing
    pos[:, 1] = (iy + 0.5) * spacing
    pos[:, 2] = r_max + layer * a_z
    return pos, order_species(n1, n2, order, rng)


def count_overlaps(pos: np.ndarray, radius: np.ndarray, box_width: float) -> int:
    """Number of overlapping pairs (d < R_i + R_k, minimum image in x, y), all-pairs O(N²).

    Independent of the cell list used by the moves, so it checks them.
    """
    return int(
        K.count_overlaps_bruteforce(
            np.ascontiguousarray(pos, dtype=np.float64),
            np.ascontiguousarray(radius, dtype=np.float64),
            float(box_width),
        )
    )


def _assert_valid_state(pos, radius, box_width, lid_height, when: str) -> None:
    n_ov = count_overlaps(pos, radius, box_width)
    x, y, z = pos[:, 0], pos[:, 1], pos[:, 2]
    outside = int(
        np.count_nonzero(
            (x < 0)
            | (x >= box_width)
            | (y < 0)
            | (y >= box_width)
            | (z < radius)
            | (z > lid_height - radius)
        )
    )
    if n_ov or outside:
        raise RuntimeError(
            f"invalid hard-sphere state {when}: {n_ov} overlapping pairs, "
            f"{outside} particles outside the box"
        )


def _cell_grid(box_width: float, lid_height: float, r_max: float, n: int) -> C.Grid:
    """Cell grid of the box: width >= 2 R_max, and at most ~64 N + 4096 cells in all."""
    side = 2.0 * r_max
    max_cells = 64 * n + 4096
    while True:
        ncx = max(1, int(box_width // side))
        ncz = max(1, int(lid_height // side))
        if ncx * ncx * ncz <= max_cells:
            break
        side *= 1.25
    return C.make_grid(
        (ncx, ncx, ncz),
        (0.0, 0.0, 0.0),
        (box_width / ncx, box_width / ncx, lid_height / ncz),
        (True, True, False),
    )


def _rates(stats: np.ndarray) -> dict[str, float | None]:
    def r(acc, tri):
        return float(acc / tri) if tri else None

    return {
        "displacement_1": r(stats[K.ST_DISP_ACC], stats[K.ST_DISP_TRIAL]),
        "displacement_2": r(stats[K.ST_DISP_ACC + 1], stats[K.ST_DISP_TRIAL + 1]),
        "swap": r(stats[K.ST_SWAP_ACC], stats[K.ST_SWAP_TRIAL]),
    }


def _block_stats(trace: np.ndarray, n_blocks: int = 20) -> tuple[list, list]:
    """Mean and block-averaged standard error of each column of a trace of block means.

    The trace is cut into ``n_blocks`` equal blocks (the oldest remainder rows are dropped);
    SE = std(block means, ddof=1) / sqrt(n_blocks). An all-NaN column (absent species) and
    fewer than 2 blocks give None.
    """
    means: list = []
    ses: list = []
    trace = np.asarray(trace, dtype=float)
    if trace.size == 0:
        return [None] * (trace.shape[1] if trace.ndim == 2 else 1), [None] * (
            trace.shape[1] if trace.ndim == 2 else 1
        )
    for col in trace.reshape(len(trace), -1).T:
        if len(col) == 0 or not np.all(np.isfinite(col)):
            means.append(None)
            ses.append(None)
            continue
        means.append(float(col.mean()))
        nb = min(n_blocks, len(col))
        if nb < 2:
            ses.append(None)
            continue
        blocks = col[len(col) - (len(col) // nb) * nb :].reshape(nb, -1).mean(axis=1)
        ses.append(float(blocks.std(ddof=1) / math.sqrt(nb)))
    return means, ses


# --------------------------------------------------------------------------- the engine
class MCEngine(ChunkedRun):
    """The Monte Carlo chain as an engine of :class:`granseg.engine.Engine` (time in sweeps).

    Frames are written every ``frame_interval`` sweeps after the ``equilibration_sweeps`` of δ
    tuning (``analysis_start``); ``production_sweeps`` only sets the block length of the
    centre-of-mass trace, the caller decides how long to run with :meth:`advance`.
    """

    name = "mc"
    time_unit = "sweeps"
    kind = "hardspheres.mc"
    version = _CKPT_VERSION
    RUN_LENGTH_KEYS = ("production_sweeps", "checkpoint_interval")

    def __init__(
        self, params: dict[str, Any], frames_path, checkpoint_path, *, progress: bool = False
    ) -> None:
        self.params = params
        self.progress = progress
        self._init_files(frames_path, checkpoint_path)
        self._fresh_state()
        self._resume()
        _assert_valid_state(
            self.pos,
            self.radius,
            self.L,
            self.H,
            "at start" if self.resumed_from is None else f"on resume at sweep {self.resumed_from}",
        )
        self.checks = ["start" if self.resumed_from is None else f"resume@{self.resumed_from}"]
        self._build_cells()
        self._warm_up()

    @classmethod
    def open(cls, settings: dict[str, Any], workdir: Path) -> MCEngine:
        """Resume or start the chain of ``settings`` (the workflow's ``mc`` settings)."""
        params = _validate(cls._settings(settings))
        return cls(params, Path(workdir) / "frames.dump", Path(workdir) / "checkpoint.npz")

    def _fresh_state(self) -> None:
        p = self.params
        self.n1, self.n2 = p["n1"], p["n2"]
        self.n = self.n1 + self.n2
        rr = p["radius_ratio"]
        self.L, self.H, self.T = p["box_width"], p["lid_height"], p["temperature"]
        self.masses = np.array([1.0, p["density_ratio"] * rr**3])
        self.radii_s = np.array([1.0, rr])
        self.E = p["equilibration_sweeps"]
        self.rng = np.random.default_rng(p["seed"])
        self.pos, self.species = initial_lattice(
            self.n1, self.n2, rr, self.L, self.H, self.rng, order=p["initial_order"]
        )
        self.radius = self.radii_s[self.species]
        self.delta = 0.1 * self.radii_s.copy()
        self.sweep = 0
        self.stats = np.zeros(K.N_STATS, dtype=np.int64)
        self.stats_tune = self.stats.copy()  # stats at the last δ update
        self.stats_equil = None  # stats at the end of equilibration
        self.top = np.array([float(np.max(self.pos[:, 2] + self.radius))])  # whole run
        self.top_p = np.array([self.top[0] if self.E == 0 else -math.inf])  # production only
        self.blk_e = max(1, -(-self.E // TRACE_POINTS)) if self.E else 1
        self.blk_p = max(1, -(-p["production_sweeps"] // TRACE_POINTS))
        self.trace_e: list[list] = []
        self.trace_p: list[list] = []
        self.blk_sum = np.zeros(2)
        self.blk_cnt = 0
        self.kernel_time = self.kernel_time_p = self.kernel_cpu_p = 0.0
        self.sweeps_run = self.sweeps_run_p = 0

    def _state(self) -> dict[str, Any]:
        return {
            "pos": self.pos,
            "species": self.species,
            "delta": self.delta,
            "sweep": self.sweep,
            "rng_state": self.rng.bit_generator.state,
            "stats": self.stats,
            "stats_tune": self.stats_tune,
            "stats_equil": None if self.stats_equil is None else self.stats_equil.tolist(),
            "top": float(self.top[0]),
            "top_p": float(self.top_p[0]),
            "trace_e": self.trace_e,
            "trace_p": self.trace_p,
            "blk_sum": self.blk_sum,
            "blk_cnt": self.blk_cnt,
            "blk_e": self.blk_e,
            "blk_p": self.blk_p,
        }

    def _restore(self, ck: dict[str, Any]) -> None:
        if not np.array_equal(ck["species"], self.species):
            raise RuntimeError(
                f"checkpoint {self.checkpoint_path} has a species assignment "
                "that the seed does not give: the file is inconsistent"
            )
        self.pos = np.ascontiguousarray(ck["pos"], dtype=np.float64)
        self.delta = np.array(ck["delta"], dtype=np.float64)
        self.sweep = int(ck["sweep"])
        self.rng.bit_generator.state = ck["rng_state"]
        self.stats = np.array(ck["stats"], dtype=np.int64)
        self.stats_tune = np.array(ck["stats_tune"], dtype=np.int64)
        self.stats_equil = (
            None if ck["stats_equil"] is None else np.array(ck["stats_equil"], dtype=np.int64)
        )
        self.top = np.array([float(ck["top"])])
        self.top_p = np.array([float(ck["top_p"])])
        self.trace_e, self.trace_p = ck["trace_e"], ck["trace_p"]
        self.blk_sum = np.array(ck["blk_sum"], dtype=np.float64)
        self.blk_cnt = int(ck["blk_cnt"])
        self.blk_e, self.blk_p = int(ck["blk_e"]), int(ck["blk_p"])

    def _build_cells(self) -> None:
        """Bundle the state for the kernel and fill the cell list (after any restore)."""
        self.idx1 = np.flatnonzero(self.species == 0).astype(np.int64)
        self.idx2 = np.flatnonzero(self.species == 1).astype(np.int64)
        self.grid = _cell_grid(self.L, self.H, float(self.radius.max()), self.n)
        self.cells = C.empty_cells(self.grid, self.n)
        C.build(self.grid, self.cells, self.pos)
        self.system = K.MCSystem(
            self.pos, self.radius, self.species, self.masses, self.delta, self.idx1, self.idx2
        )
        self.mc_box = K.MCBox(
            float(self.L), float(self.H), float(self.T), float(self.params["swap_fraction"])
        )
        self.box = np.array([[0.0, self.L], [0.0, self.L], [0.0, self.H]])
        self.ztrace_buf = np.empty((1, 2))

    def _sweeps(self, m: int, top: np.ndarray) -> None:
        """``m`` sweeps of the kernel (Eqs. 56a, 56b), the z trace into ``ztrace_buf``."""
        K.mc_sweeps(
            self.system,
            self.mc_box,
            self.grid,
            self.cells,
            m,
            self.rng,
            self.stats,
            top,
            self.ztrace_buf,
        )

    def _warm_up(self) -> None:
        """Compile or load the kernel now, so that the timings measure the moves only."""
        self._sweeps(0, self.top)

    def time(self) -> float:
        return float(self.sweep)

    def _next_boundary(self, until: int) -> int:
        """Next sweep at which the Python side has something to do."""
        sweep, E, ci = self.sweep, self.E, self.params["checkpoint_interval"]
        b = [until, (sweep // ci + 1) * ci]
        if sweep < E:
            b += [E, (sweep // TUNE_INTERVAL + 1) * TUNE_INTERVAL]
        else:
            fi = self.params["frame_interval"]
            b.append(E + ((sweep - E) // fi + 1) * fi)
        if self.progress:
            b.append(sweep + 200)  # refresh the bar now and then
        return min(x for x in b if x > sweep)

    def _timed_sweeps(self, m: int) -> None:
        if self.ztrace_buf.shape[0] < m:
            self.ztrace_buf = np.empty((m, 2))
        production = self.sweep >= self.E
        t0, c0 = time.perf_counter(), time.thread_time()
        self._sweeps(m, self.top_p if production else self.top)
        dt = time.perf_counter() - t0
        self.kernel_time += dt
        self.sweeps_run += m
        if production:
            self.kernel_time_p += dt
            self.kernel_cpu_p += time.thread_time() - c0
            self.sweeps_run_p += m

    def _trace(self, m: int, until: int) -> None:
        """Centre-of-mass trace, in blocks of ``blk_e`` / ``blk_p`` sweeps."""
        for j in range(m):
            s_now = self.sweep + j + 1
            self.blk_sum += self.ztrace_buf[j]
            self.blk_cnt += 1
            blk = self.blk_e if s_now <= self.E else self.blk_p
            if self.blk_cnt == blk or s_now == self.E or s_now == until:
                row = [s_now] + [
                    None if not math.isfinite(v) else v
                    for v in (self.blk_sum / self.blk_cnt).tolist()
                ]
                (self.trace_e if s_now <= self.E else self.trace_p).append(row)
                self.blk_sum[:] = 0.0
                self.blk_cnt = 0

    def _tune(self) -> None:
        """Scale δ toward ``target_acceptance`` every TUNE_INTERVAL equilibration sweeps."""
        sweep, E = self.sweep, self.E
        if not (sweep <= E and sweep % TUNE_INTERVAL == 0 or sweep == E):
            return
        if sweep <= E:
            d = self.stats - self.stats_tune
            delta_max = 0.5 * min(self.L, self.H)
            for s in range(2):
                tri = d[K.ST_DISP_TRIAL + s]
                if tri > 0:
                    acc = d[K.ST_DISP_ACC + s] / tri
                    f = math.sqrt(min(2.0, max(0.5, acc / self.params["target_acceptance"])))
                    self.delta[s] = min(delta_max, max(1e-6 * self.radii_s[s], self.delta[s] * f))
            self.stats_tune = self.stats.copy()
        if sweep == E and self.stats_equil is None:
            self.stats_equil = self.stats.copy()

    def _run_to(self, fh, until: float, stop_after: int | None = None) -> None:
        until = int(round(until))
        bar = self._bar(until)
        try:
            while self.sweep < until:
                end = self._next_boundary(until)
                if stop_after is not None:
                    if self.sweep >= stop_after:
                        return
                    end = min(end, stop_after)
                m = end - self.sweep
                self._timed_sweeps(m)
                self._trace(m, until)
                self.sweep = end
                self._tune()
                self._frame_or_checkpoint(fh, until)
                if bar is not None:
                    bar.update(self.sweep - bar.n)
                    rates = _rates(
                        self.stats - (self.stats_equil if self.stats_equil is not None else 0)
                    )
                    bar.set_postfix(
                        {k: "-" if v is None else f"{v:.2f}" for k, v in rates.items()},
                        refresh=False,
                    )
        finally:
            if bar is not None:
                bar.close()

    def _bar(self, until: int):
        if not self.progress:
            return None
        from tqdm.auto import tqdm

        return tqdm(
            total=until,
            initial=self.sweep,
            unit="sweep",
            desc="MC",
            smoothing=0.1,
            dynamic_ncols=True,
        )

    def _frame_or_checkpoint(self, fh, until: int) -> None:
        sweep, E = self.sweep, self.E
        if sweep == E:
            self.top_p[0] = float(np.max(self.pos[:, 2] + self.radius))
        if sweep > E and (sweep - E) % self.params["frame_interval"] == 0:
            buf = io.StringIO()
            write_frame(
                buf,
                Frame(
                    step=sweep,
                    box=self.box,
                    ids=np.arange(1, self.n + 1),
                    types=self.species + 1,
                    radius=self.radius,
                    pos=self.pos,
                    vel=None,
                ),
            )
            self._emit(fh, buf.getvalue(), sweep)
        if sweep % self.params["checkpoint_interval"] == 0 and sweep < until:
            self._save(fh)

    def _check_end(self) -> None:
        _assert_valid_state(self.pos, self.radius, self.L, self.H, "at the end")
        if self.checks[-1] != "end":
            self.checks.append("end")

    def _masses(self) -> np.ndarray:
        return self.masses

    def _analysis_start(self) -> float:
        return float(self.E)

    def _z_origin(self) -> float:
        return 0.0  # the hard floor

    def details(self) -> dict[str, Any]:
        """Acceptance rates, δ, lid check, mean heights and the centre-of-mass trace."""
        se = self.stats_equil if self.stats_equil is not None else np.zeros(K.N_STATS, np.int64)
        prod = self.stats - se
        top = max(self.top[0], self.top_p[0])
        lid_reached = bool(top >= self.H - LID_MARGIN)
        tp = np.array([r[1:] for r in self.trace_p], dtype=float).reshape(-1, 2)
        # blocks of equal length only (the last one may be shorter): drop a short tail block
        if len(self.trace_p) > 1 and (self.trace_p[-1][0] - self.trace_p[-2][0]) != self.blk_p:
            tp = tp[:-1]
        mean_h, mean_h_se = _block_stats(tp)
        kt, kp, kc = self.kernel_time, self.kernel_time_p, self.kernel_cpu_p
        return {
            "checkpoint_path": str(self.checkpoint_path),
            "masses": self.masses.tolist(),
            "radii": self.radii_s.tolist(),
            "n_frames": len(self.frame_times),
            "frame_steps": [int(t) for t in self.frame_times],
            "versions": versions(),
            "acceptance_production": _rates(prod),
            "acceptance_equilibration": _rates(se),
            "trials_production": {
                "displacement_1": int(prod[K.ST_DISP_TRIAL]),
                "displacement_2": int(prod[K.ST_DISP_TRIAL + 1]),
                "swap": int(prod[K.ST_SWAP_TRIAL]),
            },
            "delta_final": self.delta.tolist(),
            "highest_top": float(top),
            "highest_top_production": float(self.top_p[0]),
            "lid_height": self.H,
            "lid_margin": LID_MARGIN,
            "lid_reached": lid_reached,
            "warning": (
                f"a sphere top reached {top:.3f} >= lid - {LID_MARGIN}" if lid_reached else None
            ),
            "mean_height_production": mean_h,
            "mean_height_production_se": mean_h_se,
            "trace_block_sweeps": {"equilibration": self.blk_e, "production": self.blk_p},
            "trace_equilibration": self.trace_e,
            "trace_production": self.trace_p,
            "resumed_from_sweep": None if self.resumed_from is None else int(self.resumed_from),
            "sweeps_this_invocation": self.sweeps_run,
            "kernel_seconds_this_invocation": kt,
            "sweeps_per_s": self.sweeps_run / kt if kt > 0 else None,
            "moves_per_s": self.sweeps_run * self.n / kt if kt > 0 else None,
            "moves_per_s_production": self.sweeps_run_p * self.n / kp if kp > 0 else None,
            "moves_per_cpu_s_production": self.sweeps_run_p * self.n / kc if kc > 0 else None,
            "overlap_checks_passed": list(self.checks),
            "cell_grid": list(self.grid.n),
        }


# --------------------------------------------------------------------------- the run
def run_mc(
    frames_path,
    meta_path,
    *,
    n1: int,
    n2: int,
    radius_ratio: float,
    density_ratio: float,
    temperature: float,
    box_width: float,
    lid_height: float,
    equilibration_sweeps: int,
    production_sweeps: int,
    frame_interval: int,
    checkpoint_interval: int,
    swap_fraction: float,
    target_acceptance: float,
    seed: int,
    checkpoint_path=None,
    progress: bool = True,
    initial_order: str = "mixed",
    _stop_after_sweeps: int | None = None,
) -> dict:
    r"""Run equilibration then production Monte Carlo and write frames and metadata.

    The chain samples :math:`\pi \propto \exp(-\sum_i \bar m_i \bar z_i/\bar T)` over
    non-overlapping configurations with the moves of docs/theory.md §6 (Eqs. 56a, 56b; paper
    Sec. IV.A); see the module docstring for the moves, output and resume rules. This is
    :class:`MCEngine` run for ``equilibration_sweeps + production_sweeps`` sweeps.

    Parameters
    ----------
    frames_path : str or os.PathLike
        Output frames (LAMMPS ``dump custom`` text, lengths in R1, no velocities).
    meta_path : str or os.PathLike
        Output metadata JSON.
    n1, n2 : int
        Numbers of particles of species 1 (radius 1, mass 1) and 2 [-].
    radius_ratio : float
        R̄ = R2/R1 [-].
    density_ratio : float
        ρ̄ = ρ_s2/ρ_s1 (material densities) [-]; m̄ = ρ̄ R̄³.
    temperature : float
        T̄ = T/(m1 g R1) [-].
    box_width : float
        Periodic width L of the square cross-section [R1] (paper: 25 large diameters = 50).
    lid_height : float
        Height H of the hard lid [R1]; choose it so it is never reached (see the metadata).
    equilibration_sweeps, production_sweeps : int
        Sweeps (N trial moves each) before and during sampling.
    frame_interval : int
        Production sweeps between frames.
    checkpoint_interval : int
        Sweeps between checkpoints.
    swap_fraction : float
        Probability that a trial is an unlike-pair identity swap, in [0, 1).
    target_acceptance : float
        Displacement acceptance that δ is tuned toward during equilibration, in (0, 1).
    seed : int
        Seed of ``numpy.random.default_rng``; recorded in the metadata.
    checkpoint_path : str or os.PathLike, optional
        Checkpoint file; default ``<frames_path>.ckpt``.
    progress : bool
        Show a tqdm progress bar with sweeps/s and acceptance rates.
    initial_order : {"mixed", "sorted", "reverse"}
        Species order of the initial lattice (:func:`initial_lattice`).

    Returns
    -------
    dict
        The metadata written to ``meta_path``.

    Raises
    ------
    TypeError, ValueError
        For an invalid argument (the message names it) or a system that does not fit the box.
    RuntimeError
        If an overlap or a particle outside the box is found at the start or end of the run.
    """
    params = _validate(
        dict(
            n1=n1,
            n2=n2,
            radius_ratio=radius_ratio,
            density_ratio=density_ratio,
            temperature=temperature,
            box_width=box_width,
            lid_height=lid_height,
            equilibration_sweeps=equilibration_sweeps,
            production_sweeps=production_sweeps,
            frame_interval=frame_interval,
            checkpoint_interval=checkpoint_interval,
            swap_fraction=swap_fraction,
            target_acceptance=target_acceptance,
            seed=seed,
            initial_order=initial_order,
        )
    )
    if not isinstance(progress, bool):
        raise TypeError(f"progress must be a bool, got {progress!r}")
    frames_path, meta_path, partial, ckpt = run_paths(frames_path, meta_path, checkpoint_path)
    eng = MCEngine(params, partial, ckpt, progress=progress)
    total = params["equilibration_sweeps"] + params["production_sweeps"]
    if _stop_after_sweeps is not None:  # private test hook: behave as if killed here
        # the partial frames file, appended in place as by advance() (cut back on resume)
        with open(eng.frames_path, "ab") as fh:
            eng._run_to(fh, total, stop_after=_stop_after_sweeps)
        if eng.sweep < total:
            return {"stopped_at_sweep": eng.sweep}
    eng.advance(total)
    meta = legacy_record("hardspheres.mc", eng.finalize())
    if meta["lid_reached"]:
        warnings.warn(
            f"a sphere top reached {meta['highest_top']:.3f}, within {LID_MARGIN} of "
            f"the lid at {params['lid_height']}: the lid may bias the profile; raise "
            "lid_height",
            RuntimeWarning,
            stacklevel=2,
        )
    eng.publish(frames_path, meta_path, meta)
    return meta


def _load_meta(path) -> dict:
    """Read a metadata file written by :func:`run_mc` (convenience for analysis/tests)."""
    with open(path) as fh:
        return json.load(fh)
