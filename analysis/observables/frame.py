"""Per-frame observables of a run: the species gap, the ln(n1/n2) slope, kinetic energy,
mean u_x and centre of mass, one row per frame (the series the convergence gate watches,
:data:`analysis.convergence.gate.OBSERVABLES`), and :class:`FrameObservables`, which the
run-until-converged loop (:func:`granseg.converge.run_until_converged`) asks after each chunk.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from analysis.convergence.gate import OBSERVABLES
from analysis.reading.reader import read_frames, scan_dump
from granseg.engine import frame_times
from granseg.frames import Frame

__all__ = [
    "segregation_slope",
    "species_gap",
    "frame_observables",
    "observable_series",
    "frame_observables_of",
    "FrameObservables",
]


def segregation_slope(
    z: np.ndarray,
    is_first: np.ndarray,
    window: tuple[float, float] | None = None,
    max_iter: int = 50,
) -> float:
    r"""ln(n1/n2) slope of one frame by logistic regression of the species label on height.

    For two species with number densities :math:`n_1(z), n_2(z)`, the probability that a particle
    found at height :math:`z` is of species 1 is :math:`n_1/(n_1+n_2) = \sigma(\ln(n_1/n_2))`, with
    :math:`\sigma(x) = 1/(1+e^{-x})`. If :math:`\ln(n_1/n_2) = a + Mz` over the window, the
    maximum-likelihood fit of

    .. math::

        P(\text{species 1} \mid z) = \sigma(a + M z)

    to the labels of the particles in the window gives the slope :math:`M` of the profiles'
    ln(n1/n2) (the quantity of the paper's Figs. 4, 7, 10, 16, 19) without binning and without empty
    bins, so it can be taken from a single frame. Newton iterations on the two parameters (the
    log-likelihood is concave).

    Parameters
    ----------
    z : numpy.ndarray
        Heights of the particles of the two species, shape (N,) [R1].
    is_first : numpy.ndarray of bool
        True for species 1, shape (N,).
    window : (float, float), optional
        Only particles with ``window[0] <= z < window[1]`` are used.
    max_iter : int
        Newton iterations at most.

    Returns
    -------
    float
        M [R1⁻¹]; NaN when fewer than 4 particles of either species are in the window or the labels
        are separated by height (no finite maximum).
    """
    z = np.asarray(z, dtype=float)
    y = np.asarray(is_first, dtype=bool)
    if window is not None:
        keep = (z >= window[0]) & (z < window[1])
        z, y = z[keep], y[keep]
    n1 = int(y.sum())
    if n1 < 4 or y.size - n1 < 4:
        return float("nan")
    zc = z - z.mean()
    scale = zc.std()
    if scale == 0:
        return float("nan")
    x = zc / scale
    yf = y.astype(float)
    a = np.log(n1 / (y.size - n1))
    b = 0.0
    for _ in range(max_iter):
        eta = np.clip(a + b * x, -500.0, 500.0)
        p = 1.0 / (1.0 + np.exp(-eta))
        w = p * (1.0 - p)
        r = yf - p
        g = np.array([r.sum(), r @ x])
        h = np.array([[w.sum(), w @ x], [w @ x, w @ (x * x)]])
        try:
            step = np.linalg.solve(h, g)
        except np.linalg.LinAlgError:
            return float("nan")
        a, b = a + step[0], b + step[1]
        if abs(b) > 50.0:  # separated labels: the likelihood has no finite maximum
            return float("nan")
        if np.abs(step).max() < 1e-10:
            return float(b / scale)
    return float("nan")


def species_gap(z: np.ndarray, types: np.ndarray, species: Sequence[int] = (1, 2)) -> float:
    r"""Gap between the species' mean heights, :math:`\bar z_1 - \bar z_2`, of one frame.

    The one definition of the gap: the gate's per-frame ``gap`` (:func:`frame_observables`) and the
    measured series of the dynamics (:func:`analysis.comparison.dynamics.gap_series`).

    Parameters
    ----------
    z : numpy.ndarray
        Heights of the particles, shape (N,) [R1] (any origin: the gap is a difference).
    types : numpy.ndarray
        Species of each particle, shape (N,).
    species : (int, int)
        The two species compared (first minus second).

    Returns
    -------
    float
        The gap [R1]; NaN when either species has no particle. Negative: species 1 lower.
    """
    z = np.asarray(z, dtype=float)
    types = np.asarray(types)
    z1, z2 = z[types == species[0]], z[types == species[1]]
    return float(z1.mean() - z2.mean()) if z1.size and z2.size else float("nan")


def frame_observables(
    frame: Frame,
    masses: Mapping[int, float],
    species: Iterable[int] = (1, 2),
    z_origin: float = 0.0,
    slope_window: tuple[float, float] | None = None,
) -> dict[str, float]:
    r"""Per-frame scalars that show the transient: KE, u_x, centre of mass, species gap, slope.

    .. math::

        \mathrm{ke} = \frac{1}{N}\sum_j \tfrac12 m_j |\mathbf c_j|^2, \qquad u_x = \frac{\sum_j m_j
        c_{x,j}}{\sum_j m_j}, \qquad z_{cm} = \frac{\sum_j m_j z_j}{\sum_j m_j} - z_{origin},

    .. math::

        \mathrm{gap} = \bar z_1 - \bar z_2, \qquad \bar z_i = \frac{1}{N_i}\sum_{j\in i} z_j ,

    and ``slope``, the ln(n1/n2) slope of the frame (:func:`segregation_slope`), over the particles
    of the selected species (base beads excluded). Heights are measured from the floor or base plane
    ``z_origin``, so ``z_com`` has a physical zero (the gap is a difference and does not depend on
    the origin). The kinetic energy includes the mean flow, so a flow that keeps accelerating shows
    up in it. A negative gap means species 1 lies lower on average (the heavy or large species
    sinking).

    Parameters
    ----------
    frame : Frame
        Snapshot in R1 units.
    masses : mapping int -> float
        Mass of each species [m1].
    species : iterable of int
        Species included; the gap and the slope compare the first two.
    z_origin : float
        Height of the floor / base plane in the frame's coordinates [R1].
    slope_window : (float, float), optional
        Heights above ``z_origin`` used for ``slope`` (default: all particles).

    Returns
    -------
    dict
        ``step``, ``ke`` [m1 g R1 per particle], ``ux`` [sqrt(g R1)], ``z_com`` [R1 above z_origin],
        ``gap`` [R1], ``slope`` [R1⁻¹]; ``ke`` and ``ux`` are NaN without velocities.
    """
    species = tuple(species)
    types = np.asarray(frame.types)
    sel = np.isin(types, species)
    m_all = np.zeros(types.size)
    for s in species:
        m_all[types == s] = masses[s]
    m = m_all[sel]
    mtot = m.sum()
    z = frame.pos[:, 2] - z_origin
    out = {"step": int(frame.step), "z_com": float(m @ z[sel] / mtot)}
    s1, s2 = species[0], species[1]
    out["gap"] = species_gap(z, types, (s1, s2))
    both = (types == s1) | (types == s2)
    out["slope"] = segregation_slope(z[both], types[both] == s1, slope_window)
    if frame.vel is None:
        out["ke"] = np.nan
        out["ux"] = np.nan
    else:
        c = frame.vel[sel]
        out["ke"] = float(0.5 * (m * (c * c).sum(axis=1)).sum() / sel.sum())
        out["ux"] = float(m @ c[:, 0] / mtot)
    return out


def observable_series(
    frames: Iterable[Frame] | str | os.PathLike,
    masses: Mapping[int, float],
    species: Iterable[int] = (1, 2),
    length_scale: float = 1.0,
    velocity_scale: float = 1.0,
    *,
    z_origin: float = 0.0,
    times: np.ndarray | None = None,
    slope_window: tuple[float, float] | None = None,
) -> pd.DataFrame:
    """Time series of :func:`frame_observables`, one row per frame.

    Parameters
    ----------
    frames : iterable of Frame, or path of a dump file
        The frames (a path is read with :func:`analysis.reading.reader.read_frames`).
    masses : mapping int -> float
        Mass of each species [m1].
    species : iterable of int
        Species included.
    length_scale, velocity_scale : float
        Unit conversion when ``frames`` is a path (see :func:`analysis.reading.reader.read_frames`).
    z_origin : float
        Floor / base plane [R1, after ``length_scale``], e.g. ``simulation.json``'s ``z_origin``.
    times : array_like, optional
        Simulated time of each frame (e.g. :func:`granseg.engine.frame_times`); default: the frame's
        step.
    slope_window : (float, float), optional
        Heights above ``z_origin`` used for the per-frame slope.

    Returns
    -------
    pandas.DataFrame
        Columns ``step``, ``t``, ``ke``, ``ux``, ``z_com``, ``gap``, ``slope``.
    """
    if isinstance(frames, str | os.PathLike):
        frames = read_frames(frames, length_scale=length_scale, velocity_scale=velocity_scale)
    species = tuple(species)
    df = pd.DataFrame(
        [frame_observables(f, masses, species, z_origin, slope_window) for f in frames],
        columns=["step", *OBSERVABLES],
    )
    if times is None:
        t = df["step"].to_numpy(dtype=float)
    else:
        t = np.asarray(times, dtype=float)
        if t.shape != (len(df),):
            raise ValueError(f"times has {t.size} values for {len(df)} frames")
    df.insert(1, "t", t)
    return df


def frame_observables_of(engine) -> tuple[np.ndarray, Any]:
    """Time [√(R1/g), MC: sweeps] and per-frame observables of the frames written so far.

    :func:`analysis.observables.frame.observable_series` on ``engine.frames_path`` with the masses,
    unit scales and height origin of the engine's metadata; times are its ``frame_times``
    (:func:`granseg.engine.frame_times`, in √(R1/g)). Reads every frame;
    :class:`FrameObservables` reads each frame once over a run.
    """
    return FrameObservables()(engine)


class FrameObservables:
    """:func:`frame_observables_of` that parses only the frames appended since its last call.

    The run-until-converged loop asks for the observables after every chunk; the frames file only
    grows between two calls, so the rows of the frames already seen are kept and only the new frames
    are read (parsing a dump is the dominant cost of an assessment: the default ρ̄ = 0.5 DEM case is
    assessed 14 times and would otherwise parse its first chunk 14 times). The cached rows are
    dropped when the file no longer starts with the frames seen (fewer frames, or another step at
    the last seen frame), e.g. after an engine truncated its frames to a checkpoint.
    """

    def __init__(self, keep_frames: bool = False) -> None:
        self._obs: Any = None
        self.keep_frames = keep_frames
        #: The parsed frames (with ``keep_frames``), e.g. for the dump's parse cache
        #: (:func:`analysis.reading.reader.write_frame_cache`).
        self.frames: list = []
        self.scales: tuple[float, float] = (1.0, 1.0)

    def __call__(self, engine) -> tuple[np.ndarray, Any]:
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
