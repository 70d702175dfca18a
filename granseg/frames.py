"""Particle frames in LAMMPS ``dump custom`` text format: the one on-disk format of every engine.

Every engine (Monte Carlo, event-driven MD, LAMMPS DEM) writes its frames as LAMMPS
``dump custom`` text, so one reader (:mod:`analysis.reading.reader`) serves them all::

    ITEM: TIMESTEP
    <step>
    ITEM: NUMBER OF ATOMS
    <N>
    ITEM: BOX BOUNDS pp pp ff
    <xlo> <xhi>
    <ylo> <yhi>
    <zlo> <zhi>
    ITEM: ATOMS id type radius x y z [vx vy vz]
    <one line per particle>

``type`` is the species (1 = heavy/large, 2 = light/small, 3 = fixed base beads where an
engine has them). The Python engines write lengths in units of the large radius R1 and
velocities in units of sqrt(g R1); LAMMPS writes lengths in units of the large diameter d,
which the reader converts with its ``length_scale`` argument.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TextIO

import numpy as np

__all__ = ["Frame", "write_frame"]


@dataclass
class Frame:
    """One snapshot of the particles.

    Attributes
    ----------
    step : int
        Time step, sweep or event count at which the frame was taken.
    box : numpy.ndarray
        Box bounds, shape (3, 2): ``[[xlo, xhi], [ylo, yhi], [zlo, zhi]]`` [length].
    ids : numpy.ndarray
        Particle ids, shape (N,), int.
    types : numpy.ndarray
        Species, shape (N,), int (1 = heavy/large, 2 = light/small, 3 = base).
    radius : numpy.ndarray
        Radii, shape (N,) [length].
    pos : numpy.ndarray
        Positions, shape (N, 3) [length].
    vel : numpy.ndarray or None
        Velocities, shape (N, 3) [length/time], or None when the engine has none (MC).
    """

    step: int
    box: np.ndarray
    ids: np.ndarray
    types: np.ndarray
    radius: np.ndarray
    pos: np.ndarray
    vel: np.ndarray | None = None


def write_frame(fh: TextIO, frame: Frame, boundary: str = "pp pp ff") -> None:
    """Append one frame to an open text file in LAMMPS ``dump custom`` format.

    Parameters
    ----------
    fh : TextIO
        File opened for writing or appending.
    frame : Frame
        The snapshot; positions and radii are written with 10 significant digits
        (relative round-off 1e-10, far below any overlap tolerance used downstream).
    boundary : str
        LAMMPS boundary flags written in the ``BOX BOUNDS`` line.
    """
    n = len(frame.ids)
    cols = [frame.ids[:, None], frame.types[:, None], frame.radius[:, None], frame.pos]
    names = "id type radius x y z"
    if frame.vel is not None:
        cols.append(frame.vel)
        names += " vx vy vz"
    fh.write(f"ITEM: TIMESTEP\n{int(frame.step)}\nITEM: NUMBER OF ATOMS\n{n}\n")
    fh.write(f"ITEM: BOX BOUNDS {boundary}\n")
    for lo, hi in frame.box:
        fh.write(f"{lo:.10g} {hi:.10g}\n")
    fh.write(f"ITEM: ATOMS {names}\n")
    data = np.column_stack([np.asarray(c, dtype=float) for c in cols])
    # the bytes of np.savetxt(fh, data, fmt=...), formatted in one operation instead of one
    # Python call per line (10x faster; frame writing was a third of a Monte Carlo run's cost)
    row = " ".join(["%d", "%d"] + ["%.10g"] * (data.shape[1] - 2)) + "\n"
    fh.write((row * len(data)) % tuple(data.ravel().tolist()))
