r"""Run a simulation until its observables have converged: one loop for every engine.

The loop drives any object that meets the engine contract (:class:`granseg.engine.Engine`:
``time()``, ``advance(until)``, ``metadata()``, ``finalize()``, ``frames_path``). It lives in
the neutral layer and imports neither an engine nor the analysis: the caller passes the
observables (the workflow's: ``analysis.observables.frame.FrameObservables``) and the gate (the
workflow's: ``analysis.convergence.gate.assess_convergence`` with the settings resolved by
``analysis.convergence.settings.gate_settings``). It advances the engine chunk by chunk; after each
chunk it computes the observables' time series from the frames written so far and asks the *gate*
whether the run has reached its steady state and whether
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

from granseg.io import atomic_write_json

__all__ = ["Budget", "budget_from_settings", "run_until_converged"]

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
        through ``analysis.convergence.settings.gate_settings``, the one place where the gate's
        arguments are resolved). None: the gate's setting.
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
    observables: Callable[[Any], tuple[np.ndarray, Any]],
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
    observables : callable
        ``observables(engine) -> (t, obs)`` from the frames so far (the workflow's:
        ``analysis.observables.frame.FrameObservables``, each frame parsed once over the run).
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
