r"""Metropolis Monte Carlo of a binary mixture of elastic hard spheres in gravity.

The isothermal elastic case of Khakhar, McCarthy & Ottino (1999), Sec. IV.A; acceptance
rules of theory.md §6. Dimensionless units R1 = m1 = g = 1: species 1 has radius 1 and mass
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
(:func:`analysis.dump.write_frame`; ``step`` is the global sweep number counted from the start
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
"""

from __future__ import annotations

import io
import json
import math
import os
import platform
import time
import warnings
from importlib import metadata
from pathlib import Path
from typing import Any

import numba
import numpy as np

from analysis.dump import Frame, write_frame
from hardspheres import _mc_kernels as K
from hardspheres.checkpoint import atomic_write_json, load_matching_checkpoint, save_checkpoint
from hardspheres.packing import MC_PACKING_LIMIT, mc_lattice_top

__all__ = ["run_mc", "check_settings", "initial_lattice", "count_overlaps", "LID_MARGIN"]

#: The lid counts as "reached" if a sphere top came within this distance of it [R1].
LID_MARGIN = 2.0
#: δ is retuned every this many equilibration sweeps.
TUNE_INTERVAL = 10
#: at most this many points in each centre-of-mass trace of the metadata.
TRACE_POINTS = 1000
_CKPT_VERSION = 1
_PACKING_LIMIT = MC_PACKING_LIMIT


# --------------------------------------------------------------------------- validation
def _check_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return int(value)


def _check_float(name: str, value: Any, *, lo: float, hi: float = math.inf,
                 lo_open: bool = True, hi_open: bool = True) -> float:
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
        raise ValueError(f"frame_interval ({q['frame_interval']}) must not exceed "
                         f"production_sweeps ({q['production_sweeps']}): no frame would be written")
    q["checkpoint_interval"] = _check_int("checkpoint_interval", p["checkpoint_interval"], 1)
    q["swap_fraction"] = _check_float("swap_fraction", p["swap_fraction"], lo=0.0, hi=1.0,
                                      lo_open=False)
    q["target_acceptance"] = _check_float("target_acceptance", p["target_acceptance"],
                                          lo=0.0, hi=1.0)
    q["seed"] = _check_int("seed", p["seed"], 0)

    r_max = max(1.0 if q["n1"] else 0.0, q["radius_ratio"] if q["n2"] else 0.0)
    if q["box_width"] < 4.0 * r_max:
        raise ValueError(f"box_width ({q['box_width']}) must be at least 4 x the largest radius "
                         f"({4.0 * r_max}) for the periodic minimum image to be unique")
    if q["lid_height"] <= 2.0 * r_max:
        raise ValueError(f"lid_height ({q['lid_height']}) must exceed the largest diameter "
                         f"({2.0 * r_max})")
    vol = 4.0 / 3.0 * math.pi * (q["n1"] + q["n2"] * q["radius_ratio"] ** 3)
    nu = vol / (q["box_width"] ** 2 * q["lid_height"])
    if nu > _PACKING_LIMIT:
        raise ValueError(f"the spheres fill {nu:.3f} of the box (limit {_PACKING_LIMIT}): "
                         f"raise lid_height or box_width")
    top = mc_lattice_top(q["n1"], q["n2"], q["radius_ratio"], q["box_width"])
    if top > q["lid_height"]:
        raise ValueError(f"the initial lattice reaches z = {top:.3f}, above lid_height = "
                         f"{q['lid_height']}: raise lid_height or box_width")
    return q


def check_settings(**settings: Any) -> dict[str, Any]:
    """Check the arguments of :func:`run_mc` (all but the paths) without running anything.

    The same checks :func:`run_mc` makes first, for a configuration check before any job runs.
    Returns the validated settings; raises ``TypeError``/``ValueError`` naming the argument.
    """
    keys = ("n1", "n2", "radius_ratio", "density_ratio", "temperature", "box_width",
            "lid_height", "equilibration_sweeps", "production_sweeps", "frame_interval",
            "checkpoint_interval", "swap_fraction", "target_acceptance", "seed")
    return _validate({k: settings[k] for k in keys})


# --------------------------------------------------------------------------- set-up helpers
def initial_lattice(n1: int, n2: int, radius_ratio: float, box_width: float, lid_height: float,
                    rng: np.random.Generator, nu_start: float = 0.25
                    ) -> tuple[np.ndarray, np.ndarray]:
    r"""Non-overlapping start: a square-lattice stack of layers filled from the floor up.

    In-plane spacing s = L/p with the largest p such that s >= a = 2 R_max (1 + 1e-9).
    The layer spacing is stretched from a toward a local packing fraction ``nu_start``,

    .. math:: a_z = \max\left(a, \frac{\bar v}{s^2 \nu_\mathrm{start}}\right),

    (v̄ the mean sphere volume) but no more than the lid allows, so the start is neither
    jammed nor needlessly tall. Species are assigned by a random permutation.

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
        raise ValueError(f"the initial lattice ({layers} layers, top {top:.3f}) does not fit "
                         f"under lid_height={lid_height}: raise lid_height or box_width")
    v_mean = 4.0 / 3.0 * math.pi * (n1 + n2 * radius_ratio ** 3) / n
    a_z = max(a, v_mean / (spacing ** 2 * nu_start))
    if layers > 1:
        a_z = max(a, min(a_z, (lid_height - 2.0 * r_max) / (layers - 1)))
    k = np.arange(n)
    layer, rem = np.divmod(k, per_layer)
    iy, ix = np.divmod(rem, per_row)
    pos = np.empty((n, 3))
    pos[:, 0] = (ix + 0.5) * spacing
    pos[:, 1] = (iy + 0.5) * spacing
    pos[:, 2] = r_max + layer * a_z
    species = np.zeros(n, dtype=np.int64)
    species[n1:] = 1
    species = species[rng.permutation(n)]
    return pos, species


def count_overlaps(pos: np.ndarray, radius: np.ndarray, box_width: float) -> int:
    """Number of overlapping pairs (d < R_i + R_k, minimum image in x, y), all-pairs O(N²).

    Independent of the cell list used by the moves, so it checks them.
    """
    return int(K.count_overlaps_bruteforce(np.ascontiguousarray(pos, dtype=np.float64),
                                           np.ascontiguousarray(radius, dtype=np.float64),
                                           float(box_width)))


def _assert_valid_state(pos, radius, box_width, lid_height, when: str) -> None:
    n_ov = count_overlaps(pos, radius, box_width)
    x, y, z = pos[:, 0], pos[:, 1], pos[:, 2]
    outside = int(np.count_nonzero((x < 0) | (x >= box_width) | (y < 0) | (y >= box_width)
                                   | (z < radius) | (z > lid_height - radius)))
    if n_ov or outside:
        raise RuntimeError(f"invalid hard-sphere state {when}: {n_ov} overlapping pairs, "
                           f"{outside} particles outside the box")


def _cell_grid(box_width: float, lid_height: float, r_max: float, n: int):
    """Cell counts and widths: width >= 2 R_max, and at most ~64 N + 4096 cells in all."""
    side = 2.0 * r_max
    max_cells = 64 * n + 4096
    while True:
        ncx = max(1, int(box_width // side))
        ncz = max(1, int(lid_height // side))
        if ncx * ncx * ncz <= max_cells:
            break
        side *= 1.25
    return ncx, ncx, ncz, box_width / ncx, box_width / ncx, lid_height / ncz


def _versions() -> dict[str, str]:
    try:
        granseg = metadata.version("granseg")
    except metadata.PackageNotFoundError:  # pragma: no cover - source tree not installed
        granseg = "unknown"
    return {"granseg": granseg, "numpy": np.__version__, "numba": numba.__version__,
            "python": platform.python_version()}


def _rates(stats: np.ndarray) -> dict[str, float | None]:
    def r(acc, tri):
        return float(acc / tri) if tri else None

    return {"displacement_1": r(stats[K.ST_DISP_ACC], stats[K.ST_DISP_TRIAL]),
            "displacement_2": r(stats[K.ST_DISP_ACC + 1], stats[K.ST_DISP_TRIAL + 1]),
            "swap": r(stats[K.ST_SWAP_ACC], stats[K.ST_SWAP_TRIAL])}


def _block_stats(trace: np.ndarray, n_blocks: int = 20) -> tuple[list, list]:
    """Mean and block-averaged standard error of each column of a trace of block means.

    The trace is cut into ``n_blocks`` equal blocks (the oldest remainder rows are dropped);
    SE = std(block means, ddof=1) / sqrt(n_blocks). An all-NaN column (absent species) and
    fewer than 2 blocks give None.
    """
    means: list = []
    ses: list = []
    for col in np.asarray(trace, dtype=float).reshape(len(trace), -1).T:
        if len(col) == 0 or not np.all(np.isfinite(col)):
            means.append(None)
            ses.append(None)
            continue
        means.append(float(col.mean()))
        nb = min(n_blocks, len(col))
        if nb < 2:
            ses.append(None)
            continue
        blocks = col[len(col) - (len(col) // nb) * nb:].reshape(nb, -1).mean(axis=1)
        ses.append(float(blocks.std(ddof=1) / math.sqrt(nb)))
    return means, ses


# --------------------------------------------------------------------------- the run
def run_mc(frames_path, meta_path, *, n1: int, n2: int, radius_ratio: float,
           density_ratio: float, temperature: float, box_width: float, lid_height: float,
           equilibration_sweeps: int, production_sweeps: int, frame_interval: int,
           checkpoint_interval: int, swap_fraction: float, target_acceptance: float,
           seed: int, checkpoint_path=None, progress: bool = True,
           _stop_after_sweeps: int | None = None) -> dict:
    r"""Run equilibration then production Monte Carlo and write frames and metadata.

    The chain samples :math:`\pi \propto \exp(-\sum_i \bar m_i \bar z_i/\bar T)` over
    non-overlapping configurations with the moves of theory.md §6 (Eqs. 56a, 56b; paper
    Sec. IV.A); see the module docstring for the moves, output and resume rules.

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
    params = _validate(dict(n1=n1, n2=n2, radius_ratio=radius_ratio,
                            density_ratio=density_ratio, temperature=temperature,
                            box_width=box_width, lid_height=lid_height,
                            equilibration_sweeps=equilibration_sweeps,
                            production_sweeps=production_sweeps, frame_interval=frame_interval,
                            checkpoint_interval=checkpoint_interval, swap_fraction=swap_fraction,
                            target_acceptance=target_acceptance, seed=seed))
    if not isinstance(progress, bool):
        raise TypeError(f"progress must be a bool, got {progress!r}")
    frames_path = Path(frames_path)
    meta_path = Path(meta_path)
    if frames_path.resolve() == meta_path.resolve():
        raise ValueError("frames_path and meta_path must differ")
    partial_path = frames_path.with_name(frames_path.name + ".partial")
    ckpt_path = (Path(checkpoint_path) if checkpoint_path is not None
                 else frames_path.with_name(frames_path.name + ".ckpt"))
    for p in (frames_path, meta_path, ckpt_path):
        p.parent.mkdir(parents=True, exist_ok=True)

    n1, n2 = params["n1"], params["n2"]
    n = n1 + n2
    rr = params["radius_ratio"]
    L = params["box_width"]
    H = params["lid_height"]
    T = params["temperature"]
    masses = np.array([1.0, params["density_ratio"] * rr ** 3])
    radii_s = np.array([1.0, rr])
    E = params["equilibration_sweeps"]
    P = params["production_sweeps"]
    total = E + P
    fi = params["frame_interval"]
    ci = params["checkpoint_interval"]
    target = params["target_acceptance"]
    blk_e = max(1, -(-E // TRACE_POINTS)) if E else 1
    blk_p = max(1, -(-P // TRACE_POINTS))

    # ---- fresh state, possibly replaced by a compatible checkpoint
    rng = np.random.default_rng(params["seed"])
    pos, species = initial_lattice(n1, n2, rr, L, H, rng)
    radius = radii_s[species]
    delta = 0.1 * radii_s.copy()
    delta_max = 0.5 * min(L, H)
    sweep = 0
    stats = np.zeros(K.N_STATS, dtype=np.int64)
    stats_tune = stats.copy()  # stats at the last δ update
    stats_equil = None  # stats at the end of equilibration
    top = np.array([float(np.max(pos[:, 2] + radius))])  # whole run
    top_p = np.array([-math.inf])  # production only
    frames_bytes = 0
    n_frames = 0
    trace_e: list[list[float]] = []
    trace_p: list[list[float]] = []
    blk_sum = np.zeros(2)
    blk_cnt = 0
    resumed_from = None

    ck = load_matching_checkpoint(ckpt_path, kind="hardspheres.mc", version=_CKPT_VERSION,
                                  params=params, partial_path=partial_path)
    if ck is not None:
        pos = np.ascontiguousarray(ck["pos"], dtype=np.float64)
        if not np.array_equal(ck["species"], species):
            raise RuntimeError(f"checkpoint {ckpt_path} has a species assignment that the "
                               "seed does not give: the file is inconsistent")
        delta = np.array(ck["delta"], dtype=np.float64)
        sweep = int(ck["sweep"])
        rng.bit_generator.state = ck["rng_state"]
        stats = np.array(ck["stats"], dtype=np.int64)
        stats_tune = np.array(ck["stats_tune"], dtype=np.int64)
        stats_equil = (None if ck["stats_equil"] is None
                       else np.array(ck["stats_equil"], dtype=np.int64))
        top = np.array([float(ck["top"])])
        top_p = np.array([float(ck["top_p"])])
        frames_bytes = int(ck["frames_bytes"])
        n_frames = int(ck["n_frames"])
        trace_e = ck["trace_e"]
        trace_p = ck["trace_p"]
        blk_sum = np.array(ck["blk_sum"], dtype=np.float64)
        blk_cnt = int(ck["blk_cnt"])
        resumed_from = sweep
    if resumed_from is None:
        frames_bytes = 0
    # truncate (resume) or create (fresh) the partial frames file
    with open(partial_path, "ab") as fh:
        fh.truncate(frames_bytes)

    if E == 0 and resumed_from is None:
        top_p[0] = top[0]
    checks = []
    _assert_valid_state(pos, radius, L, H, "at start" if resumed_from is None
                        else f"on resume at sweep {resumed_from}")
    checks.append("start" if resumed_from is None else f"resume@{resumed_from}")

    idx1 = np.flatnonzero(species == 0).astype(np.int64)
    idx2 = np.flatnonzero(species == 1).astype(np.int64)
    ncx, ncy, ncz, wx, wy, wz = _cell_grid(L, H, float(radius.max()), n)
    head = np.empty(ncx * ncy * ncz, dtype=np.int64)
    nxt = np.empty(n, dtype=np.int64)
    prv = np.empty(n, dtype=np.int64)
    cell_of = np.empty(n, dtype=np.int64)
    K.build_cells(pos, head, nxt, prv, cell_of, ncx, ncy, ncz, wx, wy, wz)
    swap_fraction_f = params["swap_fraction"]
    box = np.array([[0.0, L], [0.0, L], [0.0, H]])
    ids = np.arange(1, n + 1)
    types = species + 1

    def save_ckpt(fh) -> None:
        fh.flush()
        os.fsync(fh.fileno())
        save_checkpoint(ckpt_path, {
            "kind": "hardspheres.mc", "version": _CKPT_VERSION, "params": params,
            "pos": pos, "species": species, "delta": delta, "sweep": sweep,
            "rng_state": rng.bit_generator.state, "stats": stats, "stats_tune": stats_tune,
            "stats_equil": None if stats_equil is None else stats_equil.tolist(),
            "top": float(top[0]), "top_p": float(top_p[0]),
            "frames_bytes": frames_bytes, "n_frames": n_frames,
            "trace_e": trace_e, "trace_p": trace_p, "blk_sum": blk_sum, "blk_cnt": blk_cnt,
        })

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, initial=sweep, unit="sweep", desc="MC", smoothing=0.1,
                   dynamic_ncols=True)
    # compile or load the kernels now, so the timings below measure the moves only
    K.mc_sweeps(pos, radius, species, masses, delta, idx1, idx2, L, H, T, swap_fraction_f, 0,
                head, nxt, prv, cell_of, ncx, ncy, ncz, wx, wy, wz, rng, stats, top,
                np.empty((1, 2)))
    kernel_time = 0.0
    sweeps_run = 0
    kernel_time_p = 0.0  # production part (delta frozen)
    kernel_cpu_p = 0.0  # the same in CPU time (insensitive to other processes on the core)
    sweeps_run_p = 0
    ztrace_buf = np.empty((0, 2))
    stopped = False
    fh = open(partial_path, "ab")
    try:
        while sweep < total:
            # next boundary at which the Python side has something to do
            nxt_b = [total, (sweep // ci + 1) * ci]
            if sweep < E:
                nxt_b += [E, (sweep // TUNE_INTERVAL + 1) * TUNE_INTERVAL]
            else:
                nxt_b.append(E + ((sweep - E) // fi + 1) * fi)
            if bar is not None:
                nxt_b.append(sweep + 200)  # refresh the bar now and then
            if _stop_after_sweeps is not None:
                if sweep >= _stop_after_sweeps:
                    stopped = True
                    break
                nxt_b.append(_stop_after_sweeps)
            end = min(b for b in nxt_b if b > sweep)
            m = end - sweep
            if ztrace_buf.shape[0] < m:
                ztrace_buf = np.empty((m, 2))
            t0 = time.perf_counter()
            c0 = time.thread_time()
            K.mc_sweeps(pos, radius, species, masses, delta, idx1, idx2, L, H, T,
                               swap_fraction_f, m, head, nxt, prv, cell_of, ncx, ncy, ncz,
                               wx, wy, wz, rng, stats, top if sweep < E else top_p,
                               ztrace_buf)
            dt = time.perf_counter() - t0
            kernel_time += dt
            sweeps_run += m
            if sweep >= E:
                kernel_time_p += dt
                kernel_cpu_p += time.thread_time() - c0
                sweeps_run_p += m
            # centre-of-mass trace, in blocks of blk_e / blk_p sweeps
            for j in range(m):
                s_now = sweep + j + 1
                blk_sum += ztrace_buf[j]
                blk_cnt += 1
                blk = blk_e if s_now <= E else blk_p
                if blk_cnt == blk or s_now == E or s_now == total:
                    row = [s_now] + [None if not math.isfinite(v) else v
                                     for v in (blk_sum / blk_cnt).tolist()]
                    (trace_e if s_now <= E else trace_p).append(row)
                    blk_sum[:] = 0.0
                    blk_cnt = 0
            sweep = end
            if sweep <= E and sweep % TUNE_INTERVAL == 0 or sweep == E:
                if sweep <= E:
                    d = stats - stats_tune
                    for s in range(2):
                        tri = d[K.ST_DISP_TRIAL + s]
                        if tri > 0:
                            acc = d[K.ST_DISP_ACC + s] / tri
                            f = math.sqrt(min(2.0, max(0.5, acc / target)))
                            delta[s] = min(delta_max, max(1e-6 * radii_s[s], delta[s] * f))
                    stats_tune = stats.copy()
                if sweep == E and stats_equil is None:
                    stats_equil = stats.copy()
            if sweep == E:
                top_p[0] = float(np.max(pos[:, 2] + radius))
            if sweep > E and (sweep - E) % fi == 0:
                buf = io.StringIO()
                write_frame(buf, Frame(step=sweep, box=box, ids=ids, types=types,
                                       radius=radius, pos=pos, vel=None))
                data = buf.getvalue().encode()
                fh.write(data)
                frames_bytes += len(data)
                n_frames += 1
            if sweep % ci == 0 and sweep < total:
                save_ckpt(fh)
            if bar is not None:
                bar.update(sweep - bar.n)
                rates = _rates(stats - (stats_equil if stats_equil is not None else 0))
                bar.set_postfix({k: "-" if v is None else f"{v:.2f}" for k, v in rates.items()},
                                refresh=False)
        fh.flush()
        os.fsync(fh.fileno())
    finally:
        fh.close()
        if bar is not None:
            bar.close()

    if stopped:  # private test hook: behave as if killed here
        return {"stopped_at_sweep": sweep}

    _assert_valid_state(pos, radius, L, H, "at the end")
    checks.append("end")

    if stats_equil is None:
        stats_equil = np.zeros(K.N_STATS, dtype=np.int64)
    prod = stats - stats_equil
    top[0] = max(top[0], top_p[0])
    lid_reached = bool(top[0] >= H - LID_MARGIN)
    if lid_reached:
        warnings.warn(f"a sphere top reached {top[0]:.3f}, within {LID_MARGIN} of the lid "
                      f"at {H}: the lid may bias the profile; raise lid_height",
                      RuntimeWarning, stacklevel=2)
    tp = np.array([r[1:] for r in trace_p], dtype=float).reshape(-1, 2)
    # blocks of equal length only (the last one may be shorter): drop a short tail block
    if len(trace_p) > 1 and (trace_p[-1][0] - trace_p[-2][0]) != blk_p:
        tp = tp[:-1]
    mean_h, mean_h_se = _block_stats(tp)
    meta = {
        "engine": "hardspheres.mc",
        "parameters": params,
        "seed": params["seed"],
        "checkpoint_path": str(ckpt_path),
        "masses": masses.tolist(),
        "radii": radii_s.tolist(),
        "n_frames": n_frames,
        "frame_steps": [E + fi * (k + 1) for k in range(n_frames)],
        "versions": _versions(),
        "acceptance_production": _rates(prod),
        "acceptance_equilibration": _rates(stats_equil),
        "trials_production": {"displacement_1": int(prod[K.ST_DISP_TRIAL]),
                              "displacement_2": int(prod[K.ST_DISP_TRIAL + 1]),
                              "swap": int(prod[K.ST_SWAP_TRIAL])},
        "delta_final": delta.tolist(),
        "highest_top": float(top[0]),
        "highest_top_production": float(top_p[0]),
        "lid_height": H,
        "lid_margin": LID_MARGIN,
        "lid_reached": lid_reached,
        "warning": (f"a sphere top reached {top[0]:.3f} >= lid - {LID_MARGIN}"
                    if lid_reached else None),
        "mean_height_production": mean_h,
        "mean_height_production_se": mean_h_se,
        "trace_block_sweeps": {"equilibration": blk_e, "production": blk_p},
        "trace_equilibration": trace_e,
        "trace_production": trace_p,
        "resumed_from_sweep": resumed_from,
        "sweeps_this_invocation": sweeps_run,
        "kernel_seconds_this_invocation": kernel_time,
        "sweeps_per_s": sweeps_run / kernel_time if kernel_time > 0 else None,
        "moves_per_s": sweeps_run * n / kernel_time if kernel_time > 0 else None,
        "moves_per_s_production": (sweeps_run_p * n / kernel_time_p if kernel_time_p > 0
                                   else None),
        "moves_per_cpu_s_production": (sweeps_run_p * n / kernel_cpu_p if kernel_cpu_p > 0
                                       else None),
        "overlap_checks_passed": checks,
        "cell_grid": [ncx, ncy, ncz],
    }
    os.replace(partial_path, frames_path)
    atomic_write_json(meta_path, meta)
    try:
        os.unlink(ckpt_path)
    except FileNotFoundError:
        pass
    return meta


def _load_meta(path) -> dict:
    """Read a metadata file written by :func:`run_mc` (convenience for analysis/tests)."""
    with open(path) as fh:
        return json.load(fh)
