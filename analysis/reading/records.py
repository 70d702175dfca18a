"""Run records: what a simulation's ``simulation.json`` says about its frames (origin, times,
earliest analysable time), in R1 units, for both record layouts."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from granseg.engine import frame_times

__all__ = [
    "run_record_frames",
]


def run_record_frames(
    simulation: Mapping, steps: np.ndarray, length_scale: float = 1.0, velocity_scale: float = 1.0
) -> dict:
    """Origin, frame times and earliest analysable time from an engine's run record, in R1 units.

    Two record layouts are read: the engine contract's (``length_scale`` present: ``z_origin`` in
    the frames' length unit, ``frame_times`` and ``analysis_start`` in the engine's time unit) and
    the older per-engine records (``z_origin`` already in R1, DEM; none, EDMD and MC, whose
    base-bead centres and floor are at z = 0). Times are converted to √(R1/g) with ``length_scale /
    velocity_scale`` (√2 for LAMMPS units of the large diameter).

    Parameters
    ----------
    simulation : mapping
        ``simulation.json``.
    steps : array_like
        Step of each frame of the dump.
    length_scale, velocity_scale : float
        The dump's units in R1 and √(g R1).

    Returns
    -------
    dict
        ``z_origin`` [R1], ``times`` (array, √(R1/g) or MC sweeps), ``t_min`` (or None).
    """
    time_scale = length_scale / velocity_scale
    contract = "length_scale" in simulation
    z0 = float(simulation.get("z_origin") or 0.0)
    if contract:
        z0 *= float(simulation["length_scale"])
    start = simulation.get("analysis_start")
    return {
        "z_origin": z0,
        "times": frame_times(simulation, steps, time_scale),
        "t_min": float(start) * time_scale if start is not None else None,
    }
