"""The engine contract and the registry of simulation engines.

An *engine* advances one simulated case in time, appends its frames to a LAMMPS ``dump custom``
file and checkpoints itself, so that a driver written once (``granseg.converge``) can run any
engine chunk by chunk until its observables have converged. The workflow reads everything it
needs to know about an engine from its :class:`EngineSpec` here (which case fields it reads,
whether it is an isothermal box or a chute, its units, its start-up checks, its extra outputs and
job resources) instead of branching on engine names; adding an engine is one module with a class
that meets :class:`Engine`, one entry in :data:`ENGINES` and its schema block.

The implementations and checks are named by ``"module:attribute"`` strings and imported only when
asked for, so this module imports no engine package.

Examples
--------
>>> sorted(ENGINES)
['dem', 'edmd', 'mc']
>>> engine_spec("dem").kind, is_chute("mc")
('chute', False)
>>> engine_class("ideal")
Traceback (most recent call last):
...
ValueError: engine: unknown engine 'ideal'; known engines: dem, edmd, mc
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

__all__ = [
    "Engine",
    "EngineSpec",
    "ENGINES",
    "ENGINE_KINDS",
    "COMMON_CASE_FIELDS",
    "METADATA_KEYS",
    "INITIAL_ORDERS",
    "engine_spec",
    "engine_kind",
    "is_chute",
    "engines_of_kind",
    "case_fields",
    "engine_checks",
    "engine_class",
    "open_engine",
    "check_metadata",
    "time_scale",
    "frame_times",
]

#: What an engine simulates: ``"box"``, an isothermal box at the case's ``temperature``
#: (equilibrium theory, Eq. 11); ``"chute"``, a flow down a chute inclined at the case's
#: ``beta_deg`` with measured velocities and granular temperature (chute theory, Eq. 27).
ENGINE_KINDS: tuple[str, ...] = ("box", "chute")

#: Case fields every engine's case has and the analysis reads (not passed to the engine).
COMMON_CASE_FIELDS: tuple[str, ...] = (
    "radius_ratio",
    "density_ratio",
    "z0",
    "agreement_height",
)


@dataclass(frozen=True)
class EngineSpec:
    """What the workflow needs to know about one registered engine.

    Attributes
    ----------
    implementation : str
        ``"module:attribute"`` of the class that meets :class:`Engine` (imported lazily).
    kind : str
        One of :data:`ENGINE_KINDS`: ``"box"`` or ``"chute"``. Decides the theory a case is
        compared with, its label, its figures and how its profiles are binned.
    case_fields : tuple of str
        Case fields the engine's settings take from the case itself (``temperature``,
        ``beta_deg``, ``n1``, ...), each overriding the engine block's key of the same name when
        the block has one. A case that sets another engine's field is refused.
    length_scale : float
        Length unit of the frames in R1 [R1] (the DEM writes large diameters d = 2 R1).
    velocity_scale : float
        Velocity unit of the frames in sqrt(g R1) [sqrt(g R1)].
    checks : tuple of str
        ``"module:function"`` of the start-up checks, each called as ``check(**settings)`` with
        the case's run settings; they raise ``TypeError``/``ValueError`` naming the setting.
    outputs : mapping of str to str
        Files the workflow publishes beside ``frames.dump`` and ``simulation.json``: rule-output
        name (a key of the engine's ``outputs``) -> file name in ``{case}/<engine>/``.
    profile_keys : tuple of str
        Keys of the ``profiles:`` block added to the run settings (e.g. the DEM's in-run bins as
        wide as the profile bins).
    writes_own_log : bool
        The engine writes the rule's log itself (it gets ``log_path`` as an ``open`` option).
    priority : int
        Scheduling priority of its simulate jobs (the longest jobs first).
    ranks_threads : tuple of (str, str) or None
        Keys of the run settings giving the MPI ranks and the OpenMP threads per rank of a job
        (its threads are their product; on a cluster one task per rank); None: one thread.
    frame_interval_key : str or None
        Key of the engine block holding the interval between two frames, in the engine's time
        unit (that of ``convergence.max_time``); the start-up resource check estimates a case's
        frames from it. None: not known (no estimate).
    restitution_key : str or None
        Key of the engine block holding the particle-particle coefficient of normal
        restitution (a scalar or a 2x2 pair matrix), which the inelastic (GHD) theory takes;
        None: elastic particles (e = 1).
    frictional : bool
        The particles have tangential friction (outside the smooth-sphere theories).
    """

    implementation: str
    kind: str
    case_fields: tuple[str, ...] = ()
    length_scale: float = 1.0
    velocity_scale: float = 1.0
    checks: tuple[str, ...] = ()
    outputs: Mapping[str, str] = field(default_factory=dict)
    profile_keys: tuple[str, ...] = ()
    writes_own_log: bool = False
    priority: int = 0
    ranks_threads: tuple[str, str] | None = None
    frame_interval_key: str | None = None
    restitution_key: str | None = None
    frictional: bool = False

    def __post_init__(self) -> None:
        if self.kind not in ENGINE_KINDS:
            raise ValueError(f"EngineSpec.kind: {self.kind!r} is not one of {ENGINE_KINDS}")


#: Registry: engine name -> :class:`EngineSpec`.
ENGINES: dict[str, EngineSpec] = {
    "mc": EngineSpec(
        "hardspheres.mc:MCEngine",
        kind="box",
        case_fields=("temperature", "box_width"),
        checks=("hardspheres.mc:check_packing", "hardspheres.mc:check_settings"),
        frame_interval_key="frame_interval",  # sweeps
    ),
    "edmd": EngineSpec(
        "hardspheres.edmd:EDMDEngine",
        kind="chute",
        case_fields=("beta_deg", "n1", "n2"),
        checks=("hardspheres.edmd:check_settings",),
        frame_interval_key="frame_interval",  # sqrt(R1/g)
        restitution_key="restitution",
    ),
    "dem": EngineSpec(
        "lammps_inputs.engine:DEMEngine",
        kind="chute",
        case_fields=("beta_deg", "n1", "n2"),
        # LAMMPS writes lengths in large diameters d and velocities in sqrt(g d) (docs/theory.md §0)
        length_scale=2.0,
        velocity_scale=math.sqrt(2.0),
        outputs={"chunks_1": "chunks_1.txt", "chunks_2": "chunks_2.txt"},
        # in-run chunk bins as wide as the profile bins, so the chunk check compares bin by bin
        profile_keys=("bin_width",),
        writes_own_log=True,
        # the DEM runs are the longest jobs: started first, the shorter jobs fill the cores at
        # the end instead of one DEM run trailing alone
        priority=50,
        ranks_threads=("mpi_ranks", "omp_threads"),
        frame_interval_key="dump_interval",  # sqrt(d/g)
        restitution_key="e",
        frictional=True,
    ),
}

#: Top-level keys of :meth:`Engine.metadata`, identical for every engine.
METADATA_KEYS: tuple[str, ...] = (
    "engine",
    "parameters",
    "seed",
    "length_unit",
    "length_scale",
    "velocity_scale",
    "time_unit",
    "z_origin",
    "masses",
    "analysis_start",
    "time",
    "n_frames",
    "frame_times",
    "initial_order",
    "versions",
    "details",
)

#: Values of the ``initial_order`` setting: random species (``mixed``), species 1 below species
#: 2 (``sorted``), species 1 on top (``reverse``) in the initial lattice.
INITIAL_ORDERS: tuple[str, ...] = ("mixed", "sorted", "reverse")


@runtime_checkable
class Engine(Protocol):
    """What an engine offers the run-until-converged loop.

    Attributes
    ----------
    name : str
        Registry name (a key of :data:`ENGINES`).
    time_unit : str
        Unit of :meth:`time`: ``"sweeps"`` (MC), ``"sqrt(R1/g)"`` (EDMD), ``"sqrt(d/g)"`` (DEM).
    frames_path : pathlib.Path
        The growing ``dump custom`` file: frames from the mixed start, appended chunk by chunk;
        frame k was taken at ``metadata()["frame_times"][k]``.
    outputs : dict of str to pathlib.Path, optional
        Further files the workflow publishes beside the frames, by rule-output name (the keys
        of :attr:`EngineSpec.outputs`, e.g. the DEM's in-run chunk files ``chunks_1``,
        ``chunks_2``).

    Notes
    -----
    The constructor is the class method ``open(settings, workdir)``: it resumes from a
    checkpoint in ``workdir`` written with the same trajectory-determining settings (frames
    truncated to it) and otherwise starts afresh. Settings that only decide how long to run
    (the ``convergence`` block, production lengths) never invalidate a checkpoint.
    """

    name: str
    time_unit: str
    frames_path: Path

    def time(self) -> float:
        """Simulated time reached, counted from the start t = 0 [``time_unit``]."""
        ...

    def advance(self, until: float) -> None:
        """Run to ``until``, append the frames, checkpoint at the end (SIGKILL-safe throughout)."""
        ...

    def metadata(self) -> dict[str, Any]:
        """JSON-serialisable record with exactly the keys :data:`METADATA_KEYS`."""
        ...

    def finalize(self) -> dict[str, Any]:
        """Check the final state (e.g. no overlaps) and return :meth:`metadata`."""
        ...


def _field_error(field: str, name: object) -> ValueError:
    known = ", ".join(sorted(ENGINES))
    return ValueError(f"{field}: unknown engine {name!r}; known engines: {known}")


def engine_spec(name: str, *, field: str = "engine") -> EngineSpec:
    """The registry entry of ``name``.

    Parameters
    ----------
    name : str
        Registry name.
    field : str
        Config field the name came from, named in the error (e.g. ``"cases.x.engine"``).

    Raises
    ------
    ValueError
        If ``name`` is not registered (the message names ``field`` and the known engines).
    """
    if not isinstance(name, str) or name not in ENGINES:
        raise _field_error(field, name)
    return ENGINES[name]


def engine_kind(case: Mapping[str, Any], *, field: str = "engine") -> str:
    """Kind (:data:`ENGINE_KINDS`) of a case: its ``"kind"`` entry, else its engine's.

    Parameters
    ----------
    case : mapping
        A case of the configuration or a case summary (with ``"engine"``, optionally
        ``"kind"``).
    field : str
        Config field of the engine name, for the error message.
    """
    if case.get("kind") is not None:
        return str(case["kind"])
    return engine_spec(case["engine"], field=field).kind


def is_chute(name: str, *, field: str = "engine") -> bool:
    """Whether the engine ``name`` simulates a chute flow (kind ``"chute"``)."""
    return engine_spec(name, field=field).kind == "chute"


def engines_of_kind(*kinds: str) -> tuple[str, ...]:
    """Registered engines of the given kinds, in registry order."""
    return tuple(n for n, spec in ENGINES.items() if spec.kind in kinds)


def case_fields(name: str, *, field: str = "engine") -> tuple[str, ...]:
    """Every case field that a case of engine ``name`` uses.

    The :data:`COMMON_CASE_FIELDS`, the engine's :attr:`EngineSpec.case_fields` and, for a
    chute, ``theory_temperature`` (which temperature profile the chute theory uses).
    """
    spec = engine_spec(name, field=field)
    return (
        *COMMON_CASE_FIELDS[:2],
        *spec.case_fields,
        *COMMON_CASE_FIELDS[2:],
        *(("theory_temperature",) if spec.kind == "chute" else ()),
    )


def _load(target: str) -> Any:
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def engine_checks(name: str, *, field: str = "engine") -> list[Callable[..., Any]]:
    """The start-up check functions of engine ``name`` (:attr:`EngineSpec.checks`), imported now."""
    return [_load(target) for target in engine_spec(name, field=field).checks]


def engine_class(name: str, *, field: str = "engine") -> type:
    """The class registered as ``name``, imported now.

    Parameters
    ----------
    name : str
        Registry name.
    field : str
        Config field the name came from, named in the error (e.g. ``"cases.x.engine"``).

    Raises
    ------
    ValueError
        If ``name`` is not registered (the message names ``field`` and the known engines).
    """
    return _load(engine_spec(name, field=field).implementation)


def open_engine(
    name: str,
    settings: Mapping[str, Any],
    workdir: str | Path,
    *,
    field: str = "engine",
    **options: Any,
) -> Engine:
    """Open (resume or start) the engine ``name`` for one case in ``workdir``.

    Parameters
    ----------
    name : str
        Registry name.
    settings : mapping
        The case's engine settings (engine block with the case's values, seed included).
    workdir : str or pathlib.Path
        Directory of the engine's frames and checkpoint; created if missing.
    field : str
        Config field of ``name``, for the error message.
    **options
        Engine-specific keyword arguments of ``open`` (e.g. the DEM's ``log_path``).
    """
    cls = engine_class(name, field=field)
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    return cls.open(dict(settings), workdir, **options)


def check_metadata(meta: Mapping[str, Any]) -> None:
    """Raise ``ValueError`` unless ``meta`` has exactly the keys :data:`METADATA_KEYS`."""
    missing = [k for k in METADATA_KEYS if k not in meta]
    extra = [k for k in meta if k not in METADATA_KEYS]
    if missing or extra:
        raise ValueError(f"engine metadata: missing keys {missing}, unexpected keys {extra}")


def time_scale(record: Mapping[str, Any]) -> float:
    r"""Factor from a run record's time unit to :math:`\sqrt{R_1/g}`: length over velocity scale.

    The record's ``length_scale`` and ``velocity_scale`` (every engine's metadata has them:
    :math:`\sqrt 2` for LAMMPS units of the large diameter, :math:`d = 2R_1`, since
    :math:`\sqrt{d/g} = \sqrt 2\sqrt{R_1/g}`; 1 for the hard-sphere engines and MC sweeps),
    else those of its ``engine`` in :data:`ENGINES` (older records), else 1.

    Examples
    --------
    >>> round(time_scale({"length_scale": 2.0, "velocity_scale": math.sqrt(2.0)}), 12)
    1.414213562373
    >>> round(time_scale({"engine": "dem"}), 12), time_scale({})
    (1.414213562373, 1.0)
    """
    if record.get("length_scale") is not None and record.get("velocity_scale") is not None:
        return float(record["length_scale"]) / float(record["velocity_scale"])
    spec = ENGINES.get(record.get("engine"))
    return spec.length_scale / spec.velocity_scale if spec is not None else 1.0


def frame_times(record: Mapping[str, Any], steps=None, scale: float | None = None):
    """Simulated time of each frame of a run record (``simulation.json``, engine metadata).

    ``record["frame_times"]`` (the contract), else ``record["frames"]["times"]`` (older EDMD
    records: steps are collision counts), else ``step × record["dt"]`` (older LAMMPS records:
    steps are timesteps), else the steps themselves (MC sweeps); multiplied by ``scale``
    (default :func:`time_scale` of the record, i.e. times in √(R1/g)).

    Parameters
    ----------
    record : mapping
        The engine's run record or metadata.
    steps : array_like, optional
        The ``step`` of each frame of the dump; when given, a listed time per frame is checked
        against it (and it is needed without listed times).
    scale : float, optional
        Factor to the analysis' time unit.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ValueError
        When the record lists another number of frame times than ``steps`` has frames.
    """
    import numpy as np

    factor = time_scale(record) if scale is None else float(scale)
    listed = record.get("frame_times")
    frames = record.get("frames")
    if listed is None and isinstance(frames, Mapping):
        listed = frames.get("times")
    if listed is not None:
        t = np.asarray(listed, dtype=float)
        if steps is not None and t.size != np.size(steps):
            raise ValueError(
                f"simulation record lists {t.size} frame times for {np.size(steps)} frames "
                "in the dump: the dump and simulation.json are from different runs"
            )
        return t * factor
    if steps is None:
        raise ValueError("the record lists no frame times: the dump's steps are needed")
    steps = np.asarray(steps, dtype=float)
    if record.get("dt") is not None:
        return steps * float(record["dt"]) * factor
    return steps * factor
