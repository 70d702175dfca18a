"""The engine contract and the registry of simulation engines.

An *engine* advances one simulated case in time, appends its frames to a LAMMPS ``dump custom``
file and checkpoints itself, so that a driver written once (``analysis.converge``) can run any
engine chunk by chunk until its observables have converged. The workflow looks engines up here by
name instead of branching on string literals; adding an engine is one module with a class that
meets :class:`Engine` plus one line in :data:`ENGINES` (and its schema block).

The implementations are named by ``"module:attribute"`` strings and imported only when asked
for, so this module imports no engine package.

Examples
--------
>>> sorted(ENGINES)
['dem', 'edmd', 'mc']
>>> engine_class("ideal")
Traceback (most recent call last):
...
ValueError: engine: unknown engine 'ideal'; known engines: dem, edmd, mc
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

__all__ = [
    "Engine",
    "ENGINES",
    "METADATA_KEYS",
    "INITIAL_ORDERS",
    "engine_class",
    "open_engine",
    "check_metadata",
]

#: Registry: engine name -> ``"module:attribute"`` of its class (imported lazily).
ENGINES: dict[str, str] = {
    "mc": "hardspheres.mc:MCEngine",
    "edmd": "hardspheres.edmd:EDMDEngine",
    "dem": "lammps_inputs.engine:DEMEngine",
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
        Registry name (``"mc"``, ``"edmd"``, ``"dem"``).
    time_unit : str
        Unit of :meth:`time`: ``"sweeps"`` (MC), ``"sqrt(R1/g)"`` (EDMD), ``"sqrt(d/g)"`` (DEM).
    frames_path : pathlib.Path
        The growing ``dump custom`` file: frames from the mixed start, appended chunk by chunk;
        frame k was taken at ``metadata()["frame_times"][k]``.
    outputs : dict of str to pathlib.Path, optional
        Further files the workflow publishes beside the frames, by rule-output name (e.g. the
        DEM's in-run chunk files ``chunks_1``, ``chunks_2``).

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
    if not isinstance(name, str) or name not in ENGINES:
        raise _field_error(field, name)
    module, _, attr = ENGINES[name].partition(":")
    return getattr(importlib.import_module(module), attr)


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
