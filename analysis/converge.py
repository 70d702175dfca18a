r"""What the run-until-converged loop (:func:`granseg.converge.run_until_converged`) observes
and how its gate is set: the per-frame observables of the frames written so far
(:class:`FrameObservables`) and the gate's settings resolved once per case
(:func:`gate_settings`).

The loop itself (chunks, budgets, history, record) lives in the neutral layer
(:mod:`granseg.converge`), which the engines may use without importing the analysis.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from granseg.engine import frame_times

__all__ = [
    "FrameObservables",
    "GATE_SETTINGS",
    "frame_observables_of",
    "gate_settings",
]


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
