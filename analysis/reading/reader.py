"""Read particle frames from LAMMPS ``dump custom`` text files (every engine) through MDAnalysis.

Every engine of the project (Monte Carlo, event-driven MD, LAMMPS DEM) writes its frames in the
format of :mod:`granseg.frames`. :func:`read_frames` turns such a file into an iterator of
:class:`granseg.frames.Frame` objects in the theory's dimensionless units (lengths in the large
radius R1, velocities in sqrt(g R1)).

How MDAnalysis 2.11 (``MDAnalysis.coordinates.LAMMPS.DumpReader``) treats a dump, and what this
module does about it:

- it sorts every frame's atoms by ``id`` (also when the file is not sorted); the
  ``additional_columns`` are sorted the same way, so ``id``, ``type`` and ``radius`` are read
  per frame as additional columns (types may change between frames, e.g. after identity swaps);
- it stores ``positions`` and ``velocities`` as float32 (relative round-off 6e-8). The columns
  ``x y z vx vy vz`` are therefore also requested as additional columns, which MDAnalysis parses
  into float64, so a frame keeps the 10 significant digits that :func:`granseg.frames.write_frame`
  writes (cost: about 15 % more parse time);
- it translates positions so that the box starts at the origin and keeps only the box lengths;
  for shrink-wrapped boundaries (``ss``, ``fs``, ``fm``, ...) the bounds change every frame. This
  module reads the bounds of every frame itself (:func:`scan_dump`) and returns absolute
  positions (the float64 columns are never translated) with the frame's own ``box``;
- it requires a constant number of atoms and computes frame offsets by counting lines, so a
  truncated last frame would be dropped silently. :func:`scan_dump` checks the structure of every
  frame first and raises :class:`DumpFormatError` naming the file, the frame and the line.

Unit conversion (docs/theory.md §0): LAMMPS runs use ``units lj`` with the large *diameter* d as the
length unit, so ``length_scale = 2`` gives z̄ = 2 z/d and ``velocity_scale = sqrt(2)`` gives
v̄ = v/sqrt(g R1) = sqrt(2) v/sqrt(g d). Masses need no conversion (m1 = 1 in both).

Speed: MDAnalysis parses each atom line in Python, about 3.5 s per 1000 frames of 600 particles
on a 2-core development machine, 3-4 times slower than ``numpy.loadtxt`` on the same file. A
pipeline reads each dump several times (the convergence loop, ``bin_profiles``, the dynamics and
insertion rules), so the frames MDAnalysis parsed once are kept beside the dump in a *parse
cache* (:func:`write_frame_cache`, ``<dump>.parsed.npz``: the arrays exactly as
:func:`read_frames` yielded them, with the BLAKE2 digest of the dump's bytes). :func:`read_frames`
uses the cache only when the digest matches the dump as it is now, so an edited, regrown or
replaced dump is parsed again; a damaged cache is ignored with a warning.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from itertools import islice
from pathlib import Path

import numpy as np

from granseg.frames import Frame
from granseg.io import atomic_savez

__all__ = [
    "DumpFormatError",
    "DumpIndex",
    "cache_is_current",
    "cache_path",
    "count_frames",
    "file_digest",
    "load_frames",
    "read_frames",
    "scan_dump",
    "write_frame_cache",
]

#: Suffix of the parse cache written beside a dump (:func:`write_frame_cache`).
CACHE_SUFFIX = ".parsed.npz"

_REQUIRED = ("id", "type", "radius", "x", "y", "z")
_VELOCITY = ("vx", "vy", "vz")
_HINT = (
    "The dump is corrupt or truncated (for example its writer was killed): delete it and rerun "
    "the rule that wrote it (e.g. the simulate rule, `snakemake {path} --force`)."
)


class DumpFormatError(ValueError):
    """A dump file that cannot be read: names the file, the frame and the line."""

    def __init__(
        self,
        path: str | os.PathLike,
        problem: str,
        frame: int | None = None,
        line: int | None = None,
    ) -> None:
        where = str(path)
        if frame is not None:
            where += f", frame {frame}"
        if line is not None:
            where += f", line {line}"
        super().__init__(f"{where}: {problem}. {_HINT.format(path=path)}")
        self.path = str(path)
        self.frame = frame
        self.line = line


@dataclass
class DumpIndex:
    """Structure of a dump file found by :func:`scan_dump`.

    Attributes
    ----------
    path : str
        The file.
    n_atoms : int
        Number of atoms per frame (constant; MDAnalysis requires it).
    columns : list of str
        Names of the per-atom columns (``ITEM: ATOMS`` header).
    steps : numpy.ndarray
        Time step of every frame, shape (n_frames,), int.
    boxes : numpy.ndarray
        Box bounds of every frame in file units, shape (n_frames, 3, 2).
    boundary : list of str
        LAMMPS boundary flags of every frame (e.g. ``"pp pp ff"``).
    """

    path: str
    n_atoms: int
    columns: list[str]
    steps: np.ndarray
    boxes: np.ndarray
    boundary: list[str] = field(default_factory=list)

    @property
    def n_frames(self) -> int:
        """Number of complete frames."""
        return len(self.steps)

    @property
    def has_velocities(self) -> bool:
        """Whether the dump has ``vx vy vz`` columns."""
        return all(c in self.columns for c in _VELOCITY)

    def first_line(self, frame: int) -> int:
        """1-based line number of ``ITEM: TIMESTEP`` of ``frame``."""
        return frame * (self.n_atoms + 9) + 1


def _expect(path, line: bytes, item: str, frame: int, lineno: int) -> str:
    text = line.decode("ascii", errors="replace").strip()
    if not line:
        raise DumpFormatError(path, f"file ends where '{item}' was expected", frame, lineno)
    if not text.startswith(item):
        raise DumpFormatError(path, f"expected '{item}', found {text[:60]!r}", frame, lineno)
    return text[len(item) :].strip()


def _int(path, line: bytes, what: str, frame: int, lineno: int) -> int:
    try:
        return int(line)
    except ValueError:
        raise DumpFormatError(
            path, f"{what} is not an integer: {line[:60]!r}", frame, lineno
        ) from None


def scan_dump(path: str | os.PathLike) -> DumpIndex:
    """Check the structure of every frame of a dump and index its headers.

    Reads the nine header lines of each frame and counts its atom lines (atom lines are not
    split; :func:`read_frames` locates a malformed atom line when MDAnalysis fails on it).

    Parameters
    ----------
    path : str or os.PathLike
        LAMMPS ``dump custom`` text file.

    Returns
    -------
    DumpIndex
        Number of atoms, column names, steps and box bounds of every frame.

    Raises
    ------
    DumpFormatError
        Missing or misplaced ``ITEM:`` lines, a changing number of atoms or columns, a missing
        required column (``id type radius x y z``), a truncated last frame or line, or an empty
        file; the message names the file, frame and line.
    FileNotFoundError
        If the file does not exist.
    """
    path = os.fspath(path)
    steps: list[int] = []
    boxes: list[list[list[float]]] = []
    bounds: list[str] = []
    n_atoms = -1
    columns: list[str] = []
    lineno = 0
    with open(path, "rb") as fh:
        while True:
            first = fh.readline()
            if not first:
                break
            k = len(steps)
            lineno += 1
            if not first.strip():
                raise DumpFormatError(path, "blank line where a frame should start", k, lineno)
            _expect(path, first, "ITEM: TIMESTEP", k, lineno)
            step = _int(path, fh.readline(), "the time step", k, lineno + 1)
            if steps and step <= steps[-1]:
                raise DumpFormatError(
                    path,
                    f"the time step {step} does not increase (previous frame: "
                    f"{steps[-1]}); frames repeated or appended out of order",
                    k,
                    lineno + 1,
                )
            _expect(path, fh.readline(), "ITEM: NUMBER OF ATOMS", k, lineno + 2)
            n = _int(path, fh.readline(), "the number of atoms", k, lineno + 3)
            if n_atoms < 0:
                n_atoms = n
            elif n != n_atoms:
                raise DumpFormatError(
                    path,
                    f"the number of atoms changes from {n_atoms} to {n} (atoms lost or "
                    "inserted); MDAnalysis needs a constant number",
                    k,
                    lineno + 3,
                )
            flags = _expect(path, fh.readline(), "ITEM: BOX BOUNDS", k, lineno + 4)
            box = []
            for d in range(3):
                raw = fh.readline()
                vals = raw.split()
                if len(vals) not in (2, 3):
                    raise DumpFormatError(
                        path, f"bad box bounds line {raw[:60]!r}", k, lineno + 5 + d
                    )
                try:
                    box.append([float(vals[0]), float(vals[1])])
                except ValueError:
                    raise DumpFormatError(
                        path, f"bad box bounds line {raw[:60]!r}", k, lineno + 5 + d
                    ) from None
                if len(vals) == 3:
                    raise DumpFormatError(
                        path,
                        "triclinic boxes are not supported by the profile code",
                        k,
                        lineno + 5 + d,
                    )
            cols = _expect(path, fh.readline(), "ITEM: ATOMS", k, lineno + 8).split()
            if not columns:
                missing = [c for c in _REQUIRED if c not in cols]
                if missing:
                    raise DumpFormatError(
                        path,
                        f"required columns {missing} missing from 'ITEM: ATOMS "
                        f"{' '.join(cols)}' (unscaled x y z and radius are needed)",
                        k,
                        lineno + 8,
                    )
                columns = cols
            elif cols != columns:
                raise DumpFormatError(path, f"columns change to {cols}", k, lineno + 8)
            atoms = list(islice(fh, n))
            if len(atoms) < n:
                raise DumpFormatError(
                    path,
                    f"truncated: only {len(atoms)} of {n} atom lines in the last frame",
                    k,
                    lineno + 9 + len(atoms),
                )
            if n and not atoms[-1].endswith(b"\n"):
                raise DumpFormatError(path, "truncated in the middle of a line", k, lineno + 8 + n)
            lineno += 8 + n
            steps.append(step)
            boxes.append(box)
            bounds.append(flags)
    if not steps:
        raise DumpFormatError(path, "empty file: no frames")
    return DumpIndex(
        path=path,
        n_atoms=n_atoms,
        columns=columns,
        steps=np.asarray(steps, dtype=np.int64),
        boxes=np.asarray(boxes, dtype=float),
        boundary=bounds,
    )


def count_frames(path: str | os.PathLike) -> int:
    """Number of complete frames in a dump file (the structure of every frame is checked).

    Parameters
    ----------
    path : str or os.PathLike
        LAMMPS ``dump custom`` text file.

    Returns
    -------
    int
        Number of frames.

    Raises
    ------
    DumpFormatError
        If the file is corrupt or truncated (see :func:`scan_dump`).
    """
    return scan_dump(path).n_frames


def _diagnose(index: DumpIndex, frame: int, exc: Exception) -> DumpFormatError:
    """Find the first malformed atom line of ``frame`` after MDAnalysis failed on it."""
    ncol = len(index.columns)
    start = index.first_line(frame)
    with open(index.path, "rb") as fh:
        for _ in islice(fh, start - 1 + 9):
            pass
        for j, raw in enumerate(islice(fh, index.n_atoms)):
            fields = raw.split()
            bad = len(fields) != ncol
            if not bad:
                try:
                    [float(x) for x in fields]
                except ValueError:
                    bad = True
            if bad:
                return DumpFormatError(
                    index.path,
                    f"malformed atom line {raw[:80]!r} (expected {ncol} numbers: "
                    f"{' '.join(index.columns)})",
                    frame,
                    start + 9 + j,
                )
    return DumpFormatError(
        index.path, f"MDAnalysis could not parse the frame ({exc})", frame, start
    )


def cache_path(path: str | os.PathLike) -> Path:
    """Where the parse cache of the dump ``path`` lives: ``<path>.parsed.npz``."""
    return Path(os.fspath(path) + CACHE_SUFFIX)


def file_digest(path: str | os.PathLike) -> str:
    """BLAKE2b (128-bit) hex digest of a file's bytes (about 0.2 s per 100 MB)."""
    h = hashlib.blake2b(digest_size=16)
    with open(path, "rb") as fh:
        while block := fh.read(1 << 24):
            h.update(block)
    return h.hexdigest()


def write_frame_cache(
    path: str | os.PathLike,
    frames: Sequence[Frame],
    *,
    length_scale: float = 1.0,
    velocity_scale: float = 1.0,
) -> Path:
    """Keep the frames parsed from the dump ``path`` beside it for later :func:`read_frames`.

    Parameters
    ----------
    path : str or os.PathLike
        The dump the frames were read from, unchanged since.
    frames : sequence of Frame
        Every frame of the dump, in order, exactly as :func:`read_frames` yielded them with
        ``length_scale`` and ``velocity_scale``.
    length_scale, velocity_scale : float
        The scale factors they were read with (another scale is applied on reading).

    Returns
    -------
    pathlib.Path
        The cache file (written atomically).

    Raises
    ------
    ValueError
        If the number of frames or their steps differ from the dump's (the frames are not all
        of this file's frames).
    """
    index = scan_dump(path)
    steps = np.array([f.step for f in frames], dtype=np.int64)
    if len(frames) != index.n_frames or not np.array_equal(steps, index.steps):
        raise ValueError(
            f"{os.fspath(path)}: {len(frames)} frames given for a dump of {index.n_frames}; "
            "the parse cache needs every frame of the file"
        )
    arrays = {
        "digest": np.array(file_digest(path)),
        "scales": np.array([length_scale, velocity_scale], dtype=float),
        "steps": steps,
        "box": np.stack([f.box for f in frames]),
        "pos": np.stack([f.pos for f in frames]),
    }
    for name in ("ids", "types", "radius"):
        cols = np.stack([getattr(f, name) for f in frames])
        # constant over the run (sorted ids, no swaps): stored once
        arrays[name] = cols[:1] if (cols == cols[:1]).all() else cols
    if frames[0].vel is not None:
        arrays["vel"] = np.stack([f.vel for f in frames])
    target = cache_path(path)
    atomic_savez(target, **arrays)
    return target


def cache_is_current(path: str | os.PathLike) -> bool:
    """Whether the dump ``path`` has a parse cache made from its current bytes."""
    target = cache_path(path)
    if not target.exists():
        return False
    try:
        with np.load(target) as z:
            return str(z["digest"]) == file_digest(path)
    except (OSError, ValueError, KeyError, EOFError):
        return False


def _cached(path: str | os.PathLike, length_scale: float, velocity_scale: float):
    """The parse cache's arrays rescaled to the requested units, or None (absent or stale)."""
    target = cache_path(path)
    if not target.exists():
        return None
    try:
        with np.load(target) as z:
            if str(z["digest"]) != file_digest(path):
                return None
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError, KeyError, EOFError) as exc:
        warnings.warn(f"{target}: unreadable parse cache ignored ({exc})", stacklevel=3)
        return None
    ls, vs = (float(x) for x in data["scales"])
    if length_scale != ls:
        for key in ("box", "pos", "radius"):
            data[key] = data[key] * (length_scale / ls)
    if "vel" in data and velocity_scale != vs:
        data["vel"] = data["vel"] * (velocity_scale / vs)
    return data


def _cached_frames(data, frames: range) -> Iterator[Frame]:
    """Frames ``frames`` of a loaded parse cache."""
    vel = data.get("vel")
    for k in frames:
        yield Frame(
            step=int(data["steps"][k]),
            box=data["box"][k],
            ids=data["ids"][k if len(data["ids"]) > 1 else 0],
            types=data["types"][k if len(data["types"]) > 1 else 0],
            radius=data["radius"][k if len(data["radius"]) > 1 else 0],
            pos=data["pos"][k],
            vel=None if vel is None else vel[k],
        )


def load_frames(
    path: str | os.PathLike, length_scale: float = 1.0, velocity_scale: float = 1.0
) -> list[Frame]:
    """Every frame of a dump, from its parse cache or parsed now and then cached.

    :func:`read_frames` of the whole file; when no cache of the file's current bytes exists, the
    parsed frames are kept as one (:func:`write_frame_cache`) for the next reader of the same
    dump. The digest is computed once when the cache is used.

    Parameters
    ----------
    path : str or os.PathLike
        The dump.
    length_scale, velocity_scale : float
        As in :func:`read_frames`.

    Returns
    -------
    list of Frame
    """
    cached = _cached(path, length_scale, velocity_scale)
    if cached is not None:
        return list(_cached_frames(cached, range(len(cached["steps"]))))
    frames = list(read_frames(path, length_scale=length_scale, velocity_scale=velocity_scale))
    write_frame_cache(path, frames, length_scale=length_scale, velocity_scale=velocity_scale)
    return frames


def read_frames(
    path: str | os.PathLike,
    length_scale: float = 1.0,
    velocity_scale: float = 1.0,
    start: int = 0,
    stop: int | None = None,
    step: int = 1,
) -> Iterator[Frame]:
    r"""Iterate over the frames of a LAMMPS ``dump custom`` file, converted to R1 units.

    The file is read with MDAnalysis (``format="LAMMPSDUMP"``, ``lammps_coordinate_convention=
    "unscaled"``, ``radius`` and the other columns as ``additional_columns``); atoms come back
    sorted by id. When a parse cache of the file's current bytes exists
    (:func:`write_frame_cache`), the frames come from it instead, identical to a parse. Lengths
    and velocities are multiplied by the scale factors:

    .. math::

        \bar z = s_L\, z, \qquad \bar R = s_L\, R, \qquad \bar{\mathbf c} = s_v\,\mathbf c,

    e.g. :math:`s_L = 2` and :math:`s_v = \sqrt 2` for LAMMPS dumps written in large-diameter
    units (docs/theory.md §0: z̄ = 2z/d).

    Parameters
    ----------
    path : str or os.PathLike
        Dump file written by :func:`granseg.frames.write_frame` or by LAMMPS ``dump custom``
        with at least the columns ``id type radius x y z`` (``vx vy vz`` optional).
    length_scale : float
        Factor converting file lengths to R1 [-].
    velocity_scale : float
        Factor converting file velocities to sqrt(g R1) [-].
    start, stop, step : int
        Frame slice, as ``range(start, stop, step)`` over the frames of the file (use ``start``
        to drop equilibration).

    Yields
    ------
    Frame
        One frame per selected snapshot: ``box`` (3, 2) in R1 (the frame's own bounds, also for
        shrink-wrapped boxes), ``ids`` sorted, ``types`` int, ``radius``, ``pos`` (absolute) and
        ``vel`` (None when the dump has no velocities), all float64.

    Raises
    ------
    DumpFormatError
        If the file is corrupt or truncated, before any frame is yielded for structural damage
        (headers, atom counts, truncation) and at the broken frame for a malformed atom line or
        a non-finite value, a repeated atom id or a non-positive radius; steps that do not
        increase are structural damage. The message names the file, frame and line.
    """
    if length_scale <= 0 or velocity_scale <= 0:
        raise ValueError("length_scale and velocity_scale must be positive")
    if step < 1:
        raise ValueError("step must be >= 1")
    cached = _cached(path, length_scale, velocity_scale)
    if cached is not None:
        yield from _cached_frames(cached, range(len(cached["steps"]))[slice(start, stop, step)])
        return
    import MDAnalysis as mda

    index = scan_dump(path)
    frames = range(index.n_frames)[slice(start, stop, step)]
    if len(frames) == 0:
        return
    vel = index.has_velocities
    cols = ["id", "type", "radius", "x", "y", "z"] + (list(_VELOCITY) if vel else [])
    with warnings.catch_warnings():
        # MDAnalysis warns that masses are guessed and that the dump has no time step length;
        # neither is used here (masses come from the caller, steps from the dump).
        warnings.simplefilter("ignore", UserWarning)
        try:
            u = mda.Universe(
                index.path,
                format="LAMMPSDUMP",
                topology_format="LAMMPSDUMP",
                additional_columns=cols,
                lammps_coordinate_convention="unscaled",
            )
        except Exception as exc:  # noqa: BLE001 - re-raised with the location of the damage
            raise _diagnose(index, 0, exc) from exc
    traj = u.trajectory
    try:
        if traj.n_frames != index.n_frames:
            raise DumpFormatError(
                index.path,
                f"MDAnalysis finds {traj.n_frames} frames, the header scan {index.n_frames}",
            )
        for k in frames:
            with warnings.catch_warnings():  # not held across the yield below
                warnings.simplefilter("ignore", UserWarning)
                try:
                    ts = traj[k]
                except Exception as exc:  # noqa: BLE001 - re-raised with the damage's location
                    raise _diagnose(index, k, exc) from exc
            d = ts.data
            pos = np.column_stack([d["x"], d["y"], d["z"]])
            v = np.column_stack([d["vx"], d["vy"], d["vz"]]) if vel else None
            radius = np.array(d["radius"], dtype=float)
            if int(d["step"]) != index.steps[k]:
                raise DumpFormatError(
                    index.path,
                    "MDAnalysis and the header scan disagree on the time step",
                    k,
                    index.first_line(k),
                )
            if not (
                np.isfinite(pos).all()
                and np.isfinite(radius).all()
                and (v is None or np.isfinite(v).all())
            ):
                raise DumpFormatError(
                    index.path,
                    "non-finite position, radius or velocity (the simulation blew up?)",
                    k,
                    index.first_line(k),
                )
            ids = np.asarray(d["id"]).astype(np.int64)
            if np.unique(ids).size != ids.size:
                dup = int(ids[np.flatnonzero(np.diff(np.sort(ids)) == 0)[0]])
                raise DumpFormatError(
                    index.path, f"atom id {dup} appears more than once", k, index.first_line(k)
                )
            if np.any(radius <= 0.0):
                bad = float(radius[radius <= 0.0][0])
                raise DumpFormatError(
                    index.path, f"non-positive radius {bad:g}", k, index.first_line(k)
                )
            yield Frame(
                step=int(index.steps[k]),
                box=index.boxes[k] * length_scale,
                ids=ids,
                types=np.asarray(d["type"]).astype(np.int64),
                radius=radius * length_scale,
                pos=pos * length_scale,
                vel=None if v is None else v * velocity_scale,
            )
    finally:
        traj.close()
