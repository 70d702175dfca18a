r"""Run a simulation until its observables have converged: one loop for every engine.

The loop drives any object that meets the engine contract (:class:`granseg.engine.Engine`:
``time()``, ``advance(until)``, ``metadata()``, ``finalize()``, ``frames_path``) without
importing an engine package. It advances the engine chunk by chunk; after each chunk it computes
the observables' time series from the frames written so far and asks a *gate* (by default
``analysis.steady.assess_convergence``) whether the run has reached its steady state and whether
the production window after it is long enough. It stops

* **converged** when the gate's report says ``converged`` (which includes a production window
  long enough for the gate, e.g. several relaxation times τ_seg after the steady state starts
  at ``t_start``) and the simulated time is at least ``min_time``;
* **out of budget** when the simulated time reaches ``max_time`` or the wall time spent by this
  case (summed over interrupted invocations) reaches ``max_wall_s``; the record then says
  ``converged: false`` and why.

The gate is asked after every chunk that ends at or after ``min_time`` (before it, its answer
could not stop the run). Chunk boundaries are the multiples of ``chunk`` (in the engine's time
unit), so a run that is killed and rerun reaches the same boundaries, takes the same decisions
and, for a deterministic engine, ends with the same frames and the same record as an
uninterrupted run. The decisions are kept in a history file beside the frames, written
atomically after every assessed chunk; entries later than the engine's resumed time are
dropped on resume.

The record (``simulation.json``) is the engine's metadata plus a ``convergence`` block:
``converged``, ``reason``, ``time``, ``t_start``, ``needed_time``, ``report`` (the gate's last
``to_dict()``), ``budget`` and ``history`` (one entry per assessed chunk: time, wall seconds,
the gate's verdict, t_start, needed_time, stop).
"""

from __future__ import annotations

import json
import math
import time as _time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from granseg.engine import frame_times
from granseg.io import atomic_write_json

__all__ = [
    "Budget",
    "run_until_converged",
    "frame_observables_of",
    "FrameObservables",
    "budget_from_settings",
    "gate_settings",
]

#: Tolerance for comparing simulated times, as a fraction of the chunk length (an engine that
#: stops on its own time grid, e.g. a whole number of MD steps, may end a chunk slightly short).
_EPS = 1e-3


@dataclass(frozen=True)
class Budget:
    """How long one case may run, in the engine's time unit and in wall seconds.

    Attributes
    ----------
    chunk : float
        Simulated time between two assessments (> 0).
    min_time : float
        Simulated time before which the run never stops as converged (>= 0).
    max_time : float
        Simulated-time budget (>= chunk).
    max_wall_s : float
        Wall-time budget [s], summed over the invocations of this case (> 0).
    min_production_tau : float or None
        Production window the gate must see, in units of the measured relaxation time
        τ_seg, when it differs from the gate's own setting (recorded here; it reaches the gate
        through :func:`gate_settings`, the one place where the gate's arguments are resolved).
        None: the gate's setting.
    """

    chunk: float
    min_time: float
    max_time: float
    max_wall_s: float
    min_production_tau: float | None = None

    def __post_init__(self) -> None:
        for name in ("chunk", "max_wall_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"convergence.{name} must be a positive number, got {v!r}")
        for name in ("min_time", "min_production_tau"):
            v = getattr(self, name)
            if v is None and name == "min_production_tau":
                continue
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ValueError(f"convergence.{name} must be a non-negative number, got {v!r}")
        if not (isinstance(self.max_time, int | float) and self.max_time >= self.chunk):
            raise ValueError(
                f"convergence.max_time ({self.max_time!r}) must be at least "
                f"convergence.chunk ({self.chunk})"
            )
        if self.min_time > self.max_time:
            raise ValueError(
                f"convergence.min_time ({self.min_time}) exceeds "
                f"convergence.max_time ({self.max_time})"
            )


def budget_from_settings(block: Mapping[str, Any]) -> Budget:
    """A :class:`Budget` from a config ``convergence:`` block (keys as its attributes).

    Raises
    ------
    ValueError
        For a missing or unknown key (the message names ``convergence.<key>``).
    """
    known = {"chunk", "min_time", "max_time", "max_wall_s", "min_production_tau"}
    unknown = sorted(set(block) - known)
    if unknown:
        raise ValueError(f"convergence: unknown keys {unknown}; known: {sorted(known)}")
    missing = sorted({"chunk", "min_time", "max_time", "max_wall_s"} - set(block))
    if missing:
        raise ValueError(f"convergence: missing keys {missing}")
    return Budget(**{k: None if v is None else float(v) for k, v in block.items()})


#: Keyword arguments of the gate (``analysis.steady.assess_convergence``) that are settings of
#: the run (``t_min`` is a datum of each run, ``watched`` the gate's own choice).
GATE_SETTINGS = (
    "min_production_taus",
    "max_truncation",
    "z_max",
    "rel_tol",
    "transient_taus",
    "block_taus",
    "min_blocks",
)


def gate_settings(
    profiles: Mapping[str, Any], convergence: Mapping[str, Any] | None = None, *, chute: bool
) -> dict[str, Any]:
    """The convergence gate's settings of one case, resolved once from the config.

    The one place where the gate's arguments are assembled: the run-until-converged loop
    (workflow/scripts/simulate.py) and the profiles' gate on the published frames
    (:func:`analysis.profiles.bin_profiles`) both get this dict whole, so the second run of
    the gate on the same frames is a check with the same arguments. Resolved in this order:

    1. the gate's own defaults (the keyword defaults of ``analysis.steady.assess_convergence``);
    2. ``min_blocks`` = ``profiles.n_blocks`` (the blocks for the standard errors), when given;
    3. ``profiles.convergence`` (the gate's criteria: ``min_production_taus``,
       ``max_truncation``, ``transient_taus``, ``block_taus``, ``min_blocks``);
    4. ``rel_tol`` = ``profiles.stationarity_rel_tol`` for a chute case, 0 for a box (the
       relative tolerance is a chute criterion, config.schema.yaml);
    5. the engine's override ``convergence.min_production_tau`` (the case's engine block with
       its ``settings:``), when not None, as ``min_production_taus``.

    Parameters
    ----------
    profiles : mapping
        The config's ``profiles:`` block.
    convergence : mapping, optional
        The case's engine ``convergence:`` block (its budget; only ``min_production_tau`` is a
        gate setting).
    chute : bool
        Whether the case's engine simulates a chute.

    Returns
    -------
    dict
        Exactly the keys of :data:`GATE_SETTINGS`.

    Raises
    ------
    ValueError
        For a key of ``profiles.convergence`` that is no gate setting.

    Examples
    --------
    >>> g = gate_settings({"n_blocks": 10, "stationarity_rel_tol": 0.02}, {"min_production_tau": 6},
    ...                   chute=True)
    >>> g["min_blocks"], g["rel_tol"], g["min_production_taus"]
    (10, 0.02, 6.0)
    >>> gate_settings({"stationarity_rel_tol": 0.02}, chute=False)["rel_tol"]
    0.0
    """
    import inspect

    from analysis.steady import assess_convergence

    params = inspect.signature(assess_convergence).parameters
    out: dict[str, Any] = {k: params[k].default for k in GATE_SETTINGS}
    if profiles.get("n_blocks") is not None:
        out["min_blocks"] = int(profiles["n_blocks"])
    criteria = dict(profiles.get("convergence") or {})
    unknown = sorted(set(criteria) - set(GATE_SETTINGS))
    if unknown:
        raise ValueError(f"profiles.convergence: unknown keys {unknown}; known: {GATE_SETTINGS}")
    out.update(criteria)
    out["rel_tol"] = float(profiles.get("stationarity_rel_tol") or 0.0) if chute else 0.0
    override = (convergence or {}).get("min_production_tau")
    if override is not None:
        out["min_production_taus"] = float(override)
    return out


def frame_observables_of(engine) -> tuple[np.ndarray, Any]:
    """Time [√(R1/g), MC: sweeps] and per-frame observables of the frames written so far.

    :func:`analysis.steady.observable_series` on ``engine.frames_path`` with the masses, unit
    scales and height origin of the engine's metadata; times are its ``frame_times``
    (:func:`granseg.engine.frame_times`, in √(R1/g)). Reads every frame;
    :class:`FrameObservables` reads each frame once over a run.
    """
    return FrameObservables()(engine)


class FrameObservables:
    """:func:`frame_observables_of` that parses only the frames appended since its last call.

    The run-until-converged loop asks for the observables after every chunk; the frames file
    only grows between two calls, so the rows of the frames already seen are kept and only the
    new frames are read (parsing a dump is the dominant cost of an assessment: the default
    ρ̄ = 0.5 DEM case is assessed 14 times and would otherwise parse its first chunk 14 times).
    The cached rows are dropped when the file no longer starts with the frames seen (fewer
    frames, or another step at the last seen frame), e.g. after an engine truncated its frames
    to a checkpoint.
    """

    def __init__(self, keep_frames: bool = False) -> None:
        self._obs: Any = None
        self.keep_frames = keep_frames
        #: The parsed frames (with ``keep_frames``), e.g. for the dump's parse cache
        #: (:func:`analysis.reader.write_frame_cache`).
        self.frames: list = []
        self.scales: tuple[float, float] = (1.0, 1.0)

    def __call__(self, engine) -> tuple[np.ndarray, Any]:
        import pandas as pd

        from analysis.reader import read_frames, scan_dump
        from analysis.steady import observable_series

        meta = engine.metadata()
        ls, vs = float(meta["length_scale"]), float(meta["velocity_scale"])
        t = frame_times(meta)
        if len(t) == 0:
            self._obs, self.frames = None, []
            return t, None
        steps = scan_dump(engine.frames_path).steps
        old = self._obs
        n_old = 0 if old is None else len(old)
        if n_old and (n_old > len(steps) or int(old["step"].iloc[-1]) != int(steps[n_old - 1])):
            old, n_old, self.frames = None, 0, []
        masses = {int(k): float(v) for k, v in meta["masses"].items()}
        parsed = list(
            read_frames(engine.frames_path, length_scale=ls, velocity_scale=vs, start=n_old)
        )
        if self.keep_frames:
            self.frames.extend(parsed)
            self.scales = (ls, vs)
        new = observable_series(
            parsed,
            masses,
            z_origin=float(meta["z_origin"]) * ls,
            times=t[n_old : len(steps)],
        )
        obs = new if old is None else pd.concat([old, new], ignore_index=True)
        if len(obs) != len(t):
            raise ValueError(
                f"{engine.frames_path}: {len(obs)} frames but {len(t)} frame times in the "
                "engine's metadata"
            )
        obs["t"] = t
        self._obs = obs
        return t, obs.copy()


class _NoFrames:
    """The decision while the engine has written no frame yet (the gate is not asked)."""

    converged = False
    t_start = None
    needed_time = None

    def to_dict(self) -> dict[str, Any]:
        return {"converged": False, "reason": "no frames yet"}


def _history_path(engine, history_path) -> Path:
    if history_path is not None:
        return Path(history_path)
    return Path(engine.frames_path).with_name("convergence_history.json")


def _load_history(path: Path, t_now: float, tol: float) -> tuple[list[dict], float]:
    """Entries up to the engine's resumed time, and the wall seconds they used."""
    if not path.exists():
        return [], 0.0
    try:
        hist = json.loads(path.read_text())["history"]
    except (ValueError, KeyError, TypeError):
        return [], 0.0
    kept = [h for h in hist if h["time"] <= t_now + tol]
    wall = float(hist[-1]["wall_s_total"]) if hist else 0.0
    return kept, wall


def _decide(report, t: float, budget: Budget, tol: float) -> tuple[bool, float | None]:
    """(stop as converged?, the further time the gate estimates it needs)."""
    needed = getattr(report, "needed_time", None)
    needed = None if needed is None or not math.isfinite(needed) else float(needed)
    return bool(report.converged) and t >= budget.min_time - tol, needed


def _block(
    engine,
    budget: Budget,
    converged: bool,
    reason: str | None,
    report,
    needed: float | None,
    history: list[dict],
    wall_before: float,
) -> dict[str, Any]:
    """The record's ``convergence`` block."""
    return {
        "converged": converged,
        "reason": reason,
        "time": engine.time(),
        "time_unit": engine.time_unit,
        "t_start": None if report is None else getattr(report, "t_start", None),
        "needed_time": needed,
        "report": None if report is None else report.to_dict(),
        "budget": {
            "chunk": budget.chunk,
            "min_time": budget.min_time,
            "max_time": budget.max_time,
            "max_wall_s": budget.max_wall_s,
            "min_production_tau": budget.min_production_tau,
        },
        "wall_s_total": history[-1]["wall_s_total"] if history else wall_before,
        "history": history,
    }


def run_until_converged(
    engine,
    *,
    gate: Callable[..., Any],
    budget: Budget,
    observables: Callable[[Any], tuple[np.ndarray, Any]] | None = None,
    gate_kwargs: Mapping[str, Any] | None = None,
    output_path: str | Path | None = None,
    history_path: str | Path | None = None,
    clock: Callable[[], float] = _time.monotonic,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Advance ``engine`` chunk by chunk until ``gate`` passes or the budget runs out.

    Parameters
    ----------
    engine : granseg.engine.Engine
        An opened engine (possibly resumed part-way).
    gate : callable
        ``gate(t, obs, **gate_kwargs)`` returning a report with ``converged`` (bool, a steady
        window long enough), ``t_start`` (start of that window), ``needed_time`` (the further
        simulated time the gate estimates, in its unit, or None; recorded) and ``to_dict()``.
        The caller binds the gate's own settings (e.g. the minimum production in τ_seg, the engine's
        ``analysis_start``) through ``gate_kwargs``.
    budget : Budget
        Chunk length and the simulated- and wall-time budgets.
    observables : callable, optional
        ``observables(engine) -> (t, obs)`` from the frames so far; default a new
        :class:`FrameObservables` (each frame parsed once over the run).
    gate_kwargs : mapping, optional
        Extra keyword arguments of ``gate``.
    output_path : str or pathlib.Path, optional
        Where the record (metadata + ``convergence``) is written atomically at the end.
    history_path : str or pathlib.Path, optional
        Decisions per chunk, rewritten atomically after each; default
        ``convergence_history.json`` beside the frames.
    clock : callable
        Wall clock [s] (injectable for tests).
    log : callable, optional
        Receives one line per chunk.

    Returns
    -------
    dict
        The record: ``engine.finalize()`` plus the ``convergence`` block.
    """
    tol = _EPS * budget.chunk
    hpath = _history_path(engine, history_path)
    history, wall_before = _load_history(hpath, engine.time(), tol)
    kwargs = dict(gate_kwargs or {})
    if observables is None:
        observables = FrameObservables()
    start = clock()

    def assess() -> tuple[Any, bool, float | None]:
        t_now = engine.time()
        t, obs = observables(engine)
        report = gate(t, obs, **kwargs) if len(t) else _NoFrames()
        converged, needed = _decide(report, t_now, budget, tol)
        if history and abs(history[-1]["time"] - t_now) <= tol:
            return report, converged, needed  # assessed before an interruption
        wall = wall_before + (clock() - start)
        history.append(
            {
                "time": t_now,
                "wall_s_total": wall,
                "gate_converged": bool(report.converged),
                "t_start": getattr(report, "t_start", None),
                "needed_time": needed,
                "stop": converged,
            }
        )
        atomic_write_json(hpath, {"history": history})
        if log is not None:
            log(
                f"t = {t_now:g}: gate {'passes' if report.converged else 'refuses'} "
                f"(t_start {getattr(report, 't_start', None)}, needed {needed}); "
                f"wall {wall:.1f} s"
            )
        return report, converged, needed

    report, reason, converged, needed = None, None, False, None
    t_now = engine.time()
    k = t_now / budget.chunk
    if (
        t_now >= budget.min_time - tol
        and t_now > tol
        and (abs(k - round(k)) <= _EPS or t_now >= budget.max_time - tol)
    ):
        # resumed at a chunk boundary (killed before or after its assessment)
        report, converged, needed = assess()
    while not converged:
        t_now = engine.time()
        if t_now >= budget.max_time - tol:
            reason = "max_time"
            break
        if wall_before + (clock() - start) >= budget.max_wall_s:
            reason = "max_wall_s"
            break
        until = min(budget.max_time, (math.floor(t_now / budget.chunk + _EPS) + 1) * budget.chunk)
        engine.advance(until)
        if engine.time() < until - tol:
            raise RuntimeError(
                f"the {engine.name} engine stopped at t = {engine.time():g} {engine.time_unit}, "
                f"short of {until:g}: convergence.chunk ({budget.chunk:g}) and "
                f"convergence.max_time ({budget.max_time:g}) must be whole numbers of the "
                "engine's sample (frame) interval"
            )
        if engine.time() >= budget.min_time - tol or engine.time() >= budget.max_time - tol:
            report, converged, needed = assess()
    if converged:
        reason = "converged"
    meta = dict(engine.finalize())
    meta["convergence"] = _block(
        engine, budget, converged, reason, report, needed, history, wall_before
    )
    if output_path is not None:
        atomic_write_json(output_path, meta)
    return meta
