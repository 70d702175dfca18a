"""The run skeleton shared by the hard-sphere engines (MC and EDMD): frames file, checkpoint,
resume and the engine-neutral metadata of :class:`granseg.engine.Engine`.

A subclass sets ``name``, ``time_unit``, ``kind`` (checkpoint tag), ``version`` and
``RUN_LENGTH_KEYS`` and implements ``time``, ``_state``/``_restore`` (its part of the
checkpoint), ``_run_to(fh, until)`` (advance, appending frames with :meth:`_emit`),
``_masses``, ``_analysis_start``, ``_z_origin`` and ``details``.

Frames are appended to ``frames_path``; a checkpoint records the file's byte length, and
reopening truncates the file to it, so frames written after the last checkpoint (e.g. by a run
killed with SIGKILL) are dropped and rewritten identically by the continuation.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from granseg.io import atomic_move, atomic_write_json, provenance
from hardspheres.checkpoint import load_matching_checkpoint, save_checkpoint

__all__ = ["ChunkedRun", "legacy_record", "run_paths", "versions"]


def versions() -> dict[str, str | None]:
    """The provenance record of the hard-sphere engines (:func:`granseg.io.provenance`).

    Versions of granseg, NumPy, numba and Python, and ``git describe`` of the source tree.
    """
    return provenance(packages=("numba",))


def run_paths(
    frames_path: str | os.PathLike[str],
    meta_path: str | os.PathLike[str],
    checkpoint_path: str | os.PathLike[str] | None,
) -> tuple[Path, Path, Path, Path]:
    """The files of one run of :func:`hardspheres.mc.run_mc` or :func:`hardspheres.edmd.run_edmd`.

    Creates the folder of ``meta_path``.

    Parameters
    ----------
    frames_path, meta_path : str or os.PathLike
        Published frames and metadata; they must differ.
    checkpoint_path : str or os.PathLike or None
        The checkpoint; None for ``<frames_path>.ckpt``.

    Returns
    -------
    tuple of pathlib.Path
        ``(frames_path, meta_path, partial_path, checkpoint_path)``, where ``partial_path``
        (``<frames_path>.partial``) is the frames file the engine appends to until it publishes.

    Raises
    ------
    ValueError
        If ``frames_path`` and ``meta_path`` name the same file.
    """
    frames, meta = Path(frames_path), Path(meta_path)
    if frames.resolve() == meta.resolve():
        raise ValueError("frames_path and meta_path must differ")
    meta.parent.mkdir(parents=True, exist_ok=True)
    ckpt = (
        Path(checkpoint_path)
        if checkpoint_path is not None
        else frames.with_name(frames.name + ".ckpt")
    )
    return frames, meta, frames.with_name(frames.name + ".partial"), ckpt


def legacy_record(engine: str, meta: dict[str, Any]) -> dict[str, Any]:
    """The flat record of :func:`hardspheres.mc.run_mc` and :func:`hardspheres.edmd.run_edmd`.

    Parameters
    ----------
    engine : str
        The ``"engine"`` entry (``"hardspheres.mc"``, ``"hardspheres.edmd"``).
    meta : dict
        The engine-neutral record of :meth:`ChunkedRun.metadata`.

    Returns
    -------
    dict
        ``engine``, ``parameters`` and ``seed``, then the engine's ``details``.
    """
    return {
        "engine": engine,
        "parameters": meta["parameters"],
        "seed": meta["seed"],
        **meta["details"],
    }


class ChunkedRun:
    """Base class of the hard-sphere engines (see the module docstring)."""

    name: str = ""
    time_unit: str = ""
    kind: str = ""
    version: int = 0
    #: settings that only decide how long to run or how often to checkpoint: never matched
    RUN_LENGTH_KEYS: tuple[str, ...] = ()

    # ------------------------------------------------------------------ files and resume
    def _init_files(self, frames_path, checkpoint_path) -> None:
        self.frames_path = Path(frames_path)
        self.checkpoint_path = Path(checkpoint_path)
        for p in (self.frames_path, self.checkpoint_path):
            p.parent.mkdir(parents=True, exist_ok=True)
        self.frames_bytes = 0
        self.frame_times: list[float] = []
        self.resumed_from: float | None = None

    def _match_params(self) -> dict[str, Any]:
        return {k: v for k, v in self.params.items() if k not in self.RUN_LENGTH_KEYS}

    def _resume(self) -> None:
        """Restore the newest matching checkpoint (if any) and truncate the frames to it."""
        ck = load_matching_checkpoint(
            self.checkpoint_path,
            kind=self.kind,
            version=self.version,
            parameters=self._match_params(),
            partial_path=self.frames_path,
        )
        if ck is not None:
            self.frames_bytes = int(ck["frames_bytes"])
            self.frame_times = [float(t) for t in ck["frame_times"]]
            self._restore(ck)
            self.resumed_from = self.time()
        # the partial frames file is grown in place (resume design: cut back to the checkpoint
        # here, published whole by publish()); it is never a rule output while it grows
        with open(self.frames_path, "ab") as fh:
            fh.truncate(self.frames_bytes)

    def _save(self, fh) -> None:
        """Flush the frames and write the checkpoint atomically."""
        fh.flush()
        os.fsync(fh.fileno())
        save_checkpoint(
            self.checkpoint_path,
            {
                "kind": self.kind,
                "version": self.version,
                "parameters": self._match_params(),
                "frames_bytes": self.frames_bytes,
                "frame_times": self.frame_times,
                "n_frames": len(self.frame_times),
                **self._state(),
            },
        )

    def _emit(self, fh, text: str, t: float) -> None:
        """Append one formatted frame taken at time ``t``."""
        self._append(fh, text)
        self.frames_bytes += len(text.encode())
        self.frame_times.append(float(t))

    @staticmethod
    def _append(fh, text: str) -> None:
        fh.write(text.encode())

    # ------------------------------------------------------------------ the contract
    def advance(self, until: float) -> None:
        """Run to ``until`` (no-op if reached), append the frames, checkpoint at the end."""
        # appended in place, not atomically: the checkpoint records the file's length and
        # _resume() cuts anything after it (see the module docstring)
        with open(self.frames_path, "ab") as fh:
            self._run_to(fh, until)
            self._save(fh)

    def metadata(self) -> dict[str, Any]:
        """The engine-neutral record (:data:`granseg.engine.METADATA_KEYS`)."""
        m = self._masses()
        return {
            "engine": self.name,
            "parameters": self.params,
            "seed": self.params["seed"],
            "length_unit": "R1",
            "length_scale": 1.0,
            "velocity_scale": 1.0,
            "time_unit": self.time_unit,
            "z_origin": self._z_origin(),
            "masses": {"1": float(m[0]), "2": float(m[1])},
            "analysis_start": self._analysis_start(),
            "time": self.time(),
            "n_frames": len(self.frame_times),
            "frame_times": list(self.frame_times),
            "initial_order": self.params["initial_order"],
            "versions": versions(),
            "details": self.details(),
        }

    def finalize(self) -> dict[str, Any]:
        """Check the final state and return :meth:`metadata`."""
        self._check_end()
        return self.metadata()

    def publish(self, frames_out, meta_out, meta: dict[str, Any]) -> None:
        """Move the frames to ``frames_out``, write ``meta`` and delete the checkpoint."""
        atomic_move(self.frames_path, frames_out)
        atomic_write_json(meta_out, meta)
        try:
            os.unlink(self.checkpoint_path)
        except FileNotFoundError:
            pass

    @classmethod
    def _settings(cls, settings: dict[str, Any]) -> dict[str, Any]:
        """Workflow settings without the loop's budget block."""
        return {k: v for k, v in settings.items() if k != "convergence"}
