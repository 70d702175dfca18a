"""Engine-agnostic checkpoints, written atomically.

A simulation that can be killed at any moment must never leave a half-written output or
checkpoint behind. A checkpoint is written with :func:`granseg.io.atomic_savez`
(temporary file in the destination's directory, fsync, ``os.replace``, atomic on POSIX), so
a reader sees either the old file or the new one, never a mixture.

A checkpoint is a flat ``dict[str, value]`` where each value is a NumPy array (stored
bit-exactly as an ``.npy`` member of an uncompressed ``.npz`` archive) or anything JSON can
hold (numbers, strings, lists, nested dicts such as ``rng.bit_generator.state``, whose
128-bit integers JSON keeps exactly); NumPy scalars are stored as their Python values.
The Monte Carlo engine (:mod:`hardspheres.mc`) and the event-driven engine share it.

Examples
--------
>>> import tempfile, os, numpy as np
>>> d = tempfile.mkdtemp()
>>> p = os.path.join(d, "run.ckpt")
>>> save_checkpoint(p, {"pos": np.arange(6.0).reshape(2, 3), "sweep": 10, "rng": {"s": 2**100}})
>>> state = load_checkpoint(p)
>>> state["sweep"], float(state["pos"][1, 2]), state["rng"]["s"] == 2**100
(10, 5.0, True)
>>> load_checkpoint(os.path.join(d, "missing.ckpt")) is None
True
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import json
import os
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from granseg.io import atomic_savez, json_default

__all__ = [
    "CHECKPOINT_FORMAT",
    "ENGINE_SOURCES",
    "code_fingerprint",
    "save_checkpoint",
    "load_checkpoint",
    "load_matching_checkpoint",
]

#: Version tag stored in every checkpoint; a file with another tag is not loaded.
CHECKPOINT_FORMAT = "granseg-checkpoint-1"

_JSON_KEY = "__json__"
_CODE_KEY = "__code__"

#: Modules whose source makes up each engine: a checkpoint records the SHA-256 of their files
#: and is used only by the same code (any edit of the engine starts a fresh run).
ENGINE_SOURCES: dict[str, tuple[str, ...]] = {
    "hardspheres.mc": (
        "hardspheres.mc",
        "hardspheres._mc_kernels",
        "hardspheres._run",
        "hardspheres.packing",
        "hardspheres.checkpoint",
        "granseg.cells",
        "granseg.frames",
        "granseg.io",
    ),
    "hardspheres.edmd": (
        "hardspheres.edmd",
        "hardspheres._edmd_kernels",
        "hardspheres._run",
        "hardspheres.mc",
        "hardspheres.packing",
        "hardspheres.checkpoint",
        "granseg.cells",
        "granseg.frames",
        "granseg.io",
    ),
}


@functools.cache
def code_fingerprint(kind: str) -> str | None:
    """SHA-256 over the source files of engine ``kind`` (:data:`ENGINE_SOURCES`), or None.

    Computed once per process, so it describes the code that is running.
    """
    modules = ENGINE_SOURCES.get(kind)
    if modules is None:
        return None
    digest = hashlib.sha256()
    for name in modules:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            return None
        digest.update(name.encode() + b"\0" + Path(spec.origin).read_bytes())
    return digest.hexdigest()


def save_checkpoint(path: str | os.PathLike, state: dict[str, Any]) -> None:
    """Save a flat state dictionary atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file (any name; the content is an uncompressed ``.npz`` archive).
    state : dict
        Keys are strings (not ``"__json__"``). Values that are ``numpy.ndarray`` are stored
        bit-exactly with their dtype and shape; every other value must be JSON-serialisable
        (NumPy scalars are converted with ``.item()``).

    Raises
    ------
    TypeError
        If a key is not a string or a value cannot be stored.
    """
    arrays: dict[str, np.ndarray] = {}
    other: dict[str, Any] = {"__format__": CHECKPOINT_FORMAT}
    if isinstance(state.get("kind"), str):
        other[_CODE_KEY] = code_fingerprint(state["kind"])
    for key, value in state.items():
        if not isinstance(key, str) or key in (_JSON_KEY, "__format__", _CODE_KEY):
            raise TypeError(f"checkpoint key {key!r} must be a string other than reserved names")
        if isinstance(value, np.ndarray):
            if value.dtype == object:
                raise TypeError(f"checkpoint entry {key!r}: object arrays cannot be stored")
            arrays[key] = value
        else:
            other[key] = value
    try:
        blob = json.dumps(other, default=json_default)
    except TypeError as exc:
        raise TypeError(f"checkpoint state is not storable: {exc}") from exc
    atomic_savez(path, **arrays, **{_JSON_KEY: np.frombuffer(blob.encode(), dtype=np.uint8)})


def load_checkpoint(path: str | os.PathLike) -> dict[str, Any] | None:
    """Load a checkpoint written by :func:`save_checkpoint`.

    Parameters
    ----------
    path : str or os.PathLike
        Checkpoint file.

    Returns
    -------
    dict or None
        The state (arrays as ``numpy.ndarray``, the rest as JSON types), or None if the file
        does not exist. An unreadable file or one of another format also gives None, with a
        ``RuntimeWarning``: the caller then starts afresh, which is always correct, only slower.
    """
    path = Path(path)
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {key: npz[key] for key in npz.files}
        other = json.loads(data.pop(_JSON_KEY).tobytes().decode())
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, UnicodeDecodeError) as exc:
        warnings.warn(f"ignoring unreadable checkpoint {path}: {exc}", RuntimeWarning, stacklevel=2)
        return None
    fmt = other.pop("__format__", None)
    if fmt != CHECKPOINT_FORMAT:
        warnings.warn(
            f"ignoring checkpoint {path} of format {fmt!r} (expected {CHECKPOINT_FORMAT!r})",
            RuntimeWarning,
            stacklevel=2,
        )
        return None
    data.update(other)
    return data


def load_matching_checkpoint(
    path: str | os.PathLike,
    *,
    kind: str,
    version: int,
    parameters: dict[str, Any],
    partial_path: str | os.PathLike,
) -> dict[str, Any] | None:
    """A checkpoint that can continue this very run, or None (with a warning saying why not).

    Usable only if it was written by the same engine (``kind``) and checkpoint ``version``, by
    the same source code (:func:`code_fingerprint`, stored by :func:`save_checkpoint` for a
    state with a ``kind``), with its ``parameters`` entry equal to ``parameters``, and the
    partial frames file it points into still holds at least its recorded ``frames_bytes``. Any
    other checkpoint is ignored with a :class:`RuntimeWarning` so that a changed parameter
    simply reruns afresh and a stale state is never mixed into new output.

    Parameters
    ----------
    path : str or os.PathLike
        Checkpoint file.
    kind, version : str, int
        Engine name and checkpoint format version recorded in the checkpoint.
    parameters : dict
        The call's validated parameters (the checkpoint's ``parameters`` entry must equal them).
    partial_path : str or os.PathLike
        The run's partial frames file.

    Returns
    -------
    dict or None
        The checkpoint state, or None when there is none or it cannot be used.
    """
    ck = load_checkpoint(path)
    if ck is None:
        return None
    partial_path = Path(partial_path)
    reason = None
    if ck.get("kind") != kind or ck.get("version") != version:
        reason = f"it was not written by this version of {kind}"
    elif ck.get(_CODE_KEY) != code_fingerprint(kind):
        reason = (
            f"it was written by other source code of {kind} (fingerprint "
            f"{str(ck.get(_CODE_KEY))[:12]}, now {str(code_fingerprint(kind))[:12]})"
        )
    elif ck.get("parameters") != parameters:
        # a checkpoint that still names them "params" was written by other source code of
        # this module (in every engine's fingerprint), so it was refused above
        diff = sorted(k for k in parameters if ck.get("parameters", {}).get(k) != parameters[k])
        reason = f"its parameters differ from this call's ({', '.join(diff)})"
    elif not partial_path.exists() or partial_path.stat().st_size < ck["frames_bytes"]:
        reason = f"its partial frames file {partial_path} is missing or too short"
    if reason is not None:
        warnings.warn(
            f"ignoring checkpoint {path}: {reason}; starting afresh", RuntimeWarning, stacklevel=3
        )
        return None
    return ck
