r"""The LAMMPS DEM chute as an engine of the run-until-converged loop (``granseg.engine``).

:class:`DEMEngine` renders ``chute.in.j2`` once into its work directory and then continues LAMMPS
chunk by chunk: :meth:`DEMEngine.advance` runs ``lmp -var end_step N`` from the newest restart
file (:func:`lammps_inputs.run.run_lammps`), and every stage of the input stops at ``end_step``.
Each run appends its frames to the dump and its blocks to the in-run chunk files and writes a
restart file at its end, so the next chunk continues exactly where this one stopped.

Time
----
t = 0 is the moment the randomly placed (``initial_order`` ``mixed``) or layered (``sorted``,
``reverse``) filling is released under untilted gravity. The pile settles for ``t_settle``, is
kicked at ``kick_angle`` for ``t_kick`` and flows at ``beta_deg`` from then on; the end of the
kick is ``analysis_start``. Times are in sqrt(d/g) (LAMMPS lj units, large diameter d). The dump
holds a frame of every sphere every ``dump_interval`` from t = 0 (frame k at step
k × ``dump_every``, time k × ``dump_every`` × dt).

Resume
------
Opening a work directory whose rendered input equals the one these settings render resumes from
its newest readable restart file (dump frames and chunk blocks after that step are cut); any
other input (changed settings) removes the restart files with a :class:`RuntimeWarning` and the
next :meth:`~DEMEngine.advance` starts afresh. Settings that only decide the run length
(``convergence``, ``t_flow``, ``t_production``) and the launch settings (``mpi_ranks``,
``omp_threads``) are not part of the input, so changing them continues the run.
"""

from __future__ import annotations

import functools
import math
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from granseg.io import provenance
from lammps_inputs import contact
from lammps_inputs.cases import INITIAL_ORDERS, chute_params
from lammps_inputs.render import render_input, render_string
from lammps_inputs.run import (
    _truncate_chunks,
    _truncate_dump,
    declared_files,
    latest_restart,
    run_lammps,
)

__all__ = ["RUN_FILES", "RUN_LENGTH_KEYS", "DEMEngine", "read_dump_steps"]

#: File names inside the work directory.
RUN_FILES = {
    "dump_file": "frames.dump",
    "chunk_file_1": "chunks_1.txt",
    "chunk_file_2": "chunks_2.txt",
    "restart_file_a": "restart.a",
    "restart_file_b": "restart.b",
    "restart_file_end": "restart.end",
}

#: Settings that decide only how long or how the run is launched (never in the input).
RUN_LENGTH_KEYS = ("convergence", "t_flow", "t_production", "mpi_ranks", "omp_threads")

_LJ_LENGTH = contact.LJ_TO_THEORY["length"]


def read_dump_steps(path: str | Path) -> list[int]:
    """The ``ITEM: TIMESTEP`` values of a LAMMPS dump, in file order."""
    steps: list[int] = []
    with open(path) as fh:
        for line in fh:
            if line.startswith("ITEM: TIMESTEP"):
                steps.append(int(fh.readline()))
    return steps


def _first_frame(path: Path) -> dict[str, np.ndarray]:
    """Columns of the first frame of a dump (``type``, ``z``, ``radius``, ...)."""
    with open(path) as fh:
        n = None
        for line in fh:
            if line.startswith("ITEM: NUMBER OF ATOMS"):
                n = int(fh.readline())
            elif line.startswith("ITEM: ATOMS"):
                cols = line.split()[2:]
                rows = np.array([fh.readline().split() for _ in range(n)], dtype=float)
                return {c: rows[:, i] for i, c in enumerate(cols)}
    raise RuntimeError(f"{path}: no dump frames")


@functools.cache
def _lammps_version() -> str:
    """Version line of ``lmp``, asked once per process (it starts the executable)."""
    from lammps_inputs.workflow import lammps_version

    return lammps_version() or "unknown"


def _versions() -> dict[str, str | None]:
    """The provenance record of the DEM engine (:func:`granseg.io.provenance`).

    Versions of granseg, NumPy, Python and the LAMMPS executable, and ``git describe`` of the
    source tree.
    """
    return provenance(extra={"lammps": _lammps_version()})


def _validated(settings: dict[str, Any]) -> dict[str, Any]:
    order = settings.get("initial_order", "mixed")
    if order not in INITIAL_ORDERS:
        raise ValueError(f"initial_order must be one of {list(INITIAL_ORDERS)}, got {order!r}")
    return {**settings, "initial_order": order}


class DEMEngine:
    """One LAMMPS DEM chute case, advanced chunk by chunk (see the module docstring).

    Use :meth:`open`; the constructor is internal. Attributes: ``params`` (the template
    parameters), ``settings`` (the case settings without :data:`RUN_LENGTH_KEYS`),
    ``workdir``, ``input_path``, ``log_path``, ``frames_path`` (the growing dump) and
    ``chunk_paths``.
    """

    name = "dem"
    time_unit = "sqrt(d/g)"

    def __init__(
        self,
        settings: dict[str, Any],
        workdir: Path,
        *,
        log_path: Path | None = None,
        timeout: float | None = None,
    ) -> None:
        self.workdir = Path(workdir).resolve()
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.log_path = (
            Path(log_path).resolve() if log_path is not None else self.workdir / "log.lammps"
        )
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self.settings = {k: v for k, v in settings.items() if k not in RUN_LENGTH_KEYS}
        self.launch = {
            "mpi_ranks": int(settings.get("mpi_ranks", 1)),
            "omp_threads": int(settings.get("omp_threads", 1)),
        }
        self.timeout = timeout
        files = {**RUN_FILES, "log_file": os.path.relpath(self.log_path, self.workdir)}
        # the in-run bins are given in R1 (the profiles' width); the template wants d
        bin_width = float(self.settings.get("bin_width", 0.5)) / _LJ_LENGTH
        self.params = chute_params(
            files=files,
            bin_width=bin_width,
            **{k: v for k, v in self.settings.items() if k != "bin_width"},
        )
        self.input_path = self.workdir / "in.chute"
        self.frames_path = self.workdir / RUN_FILES["dump_file"]
        self.chunk_paths = (
            self.workdir / RUN_FILES["chunk_file_1"],
            self.workdir / RUN_FILES["chunk_file_2"],
        )
        self.dt = float(self.params["dt"])
        self.block = int(self.params["dump_every"])
        self.end_kick = int(self.params["steps_settle"] + self.params["steps_kick"])
        self.runs: list[dict[str, Any]] = []
        self._step = 0
        #: step of the restart file this engine was opened at (None: a fresh start)
        self.opened_at: int | None = None

    # ------------------------------------------------------------------ opening
    @classmethod
    def open(
        cls,
        settings: dict[str, Any],
        workdir: Path,
        *,
        log_path: Path | None = None,
        timeout: float | None = None,
    ) -> DEMEngine:
        """Resume the case in ``workdir`` or prepare a fresh start (module docstring).

        Parameters
        ----------
        settings : dict
            The ``dem:`` block with the case's ``n1``, ``n2``, ``radius_ratio``,
            ``density_ratio``, ``beta_deg``, ``seed`` and ``initial_order`` (default
            ``mixed``); optional ``bin_width`` [R1] of the in-run bins (default 0.5).
        workdir : pathlib.Path
            Run directory (input, restart files, dump, chunk files, log).
        log_path : pathlib.Path, optional
            The LAMMPS log (default ``workdir/log.lammps``); appended to by every chunk.
        timeout : float, optional
            Wall-clock limit of one :meth:`advance` [s].

        Raises
        ------
        ValueError
            On an unknown ``initial_order`` or settings :func:`chute_params` refuses.
        """
        eng = cls(_validated(dict(settings)), Path(workdir), log_path=log_path, timeout=timeout)
        eng._prepare()
        return eng

    def _restart_paths(self) -> list[Path]:
        return [self.workdir / n for n in declared_files(self.input_path)["restart_files"]]

    def _prepare(self) -> None:
        """Render the input; keep matching restart files (cutting later output), drop others."""
        text = render_string("chute.in.j2", self.params)
        previous = self.input_path.read_text() if self.input_path.exists() else None
        if previous is not None and previous != text:
            for name in ("restart_file_a", "restart_file_b", "restart_file_end"):
                (self.workdir / RUN_FILES[name]).unlink(missing_ok=True)
            warnings.warn(
                f"{self.input_path}: the settings changed since its restart files were "
                "written; the case starts afresh",
                RuntimeWarning,
                stacklevel=3,
            )
        render_input("chute.in.j2", self.params, self.input_path)
        latest = latest_restart(self._restart_paths())
        if latest is None:
            self._step = 0
            return
        self._step = self.opened_at = latest[1]
        _truncate_dump(self.frames_path, self._step)
        for p in self.chunk_paths:
            _truncate_chunks(p, self._step)

    @property
    def outputs(self) -> dict[str, Path]:
        """Further rule outputs by name: the in-run chunk files of species 1 and 2."""
        return {"chunks_1": self.chunk_paths[0], "chunks_2": self.chunk_paths[1]}

    # ------------------------------------------------------------------ the contract
    def time(self) -> float:
        """Flow time reached since the release of the filling [sqrt(d/g)]."""
        return self._step * self.dt

    def step_for(self, until: float) -> int:
        """First whole output block at or after time ``until`` (at least one block)."""
        return self.block * max(1, int(math.ceil(until / (self.block * self.dt) - 1e-9)))

    def advance(self, until: float) -> None:
        """Run LAMMPS to the first output block at or after ``until`` [sqrt(d/g)].

        Continues from the newest restart file; the dump and chunk files are cut to its step
        first (:func:`lammps_inputs.run.run_lammps`), so a chunk killed at any point is rerun
        identically. A no-op when ``until`` is reached.

        Raises
        ------
        lammps_inputs.run.LammpsError
            LAMMPS failed (its ERROR lines and the log path in the message).
        RuntimeError
            The run ended elsewhere than at the requested step.
        """
        end = self.step_for(until)
        if end <= self._step:
            return
        result = run_lammps(
            self.input_path,
            self.log_path,
            workdir=self.workdir,
            timeout=self.timeout,
            variables={"end_step": end},
            continue_finished=True,
            **self.launch,
        )
        latest = latest_restart(self._restart_paths())
        if latest is None or latest[1] != end:
            raise RuntimeError(
                f"{self.input_path}: LAMMPS stopped without a restart file at step {end} "
                f"(newest: {latest}); see {self.log_path}"
            )
        self._step = end
        self.runs.append(
            {
                "end_step": end,
                "resumed_from": result["resumed_from"],
                "restart_step": result["restart_step"],
                "wall_time": result["wall_time"],
                "performance": result["performance"],
                "warnings": result["warnings"],
                "command": result["command"],
            }
        )

    def frame_steps(self) -> list[int]:
        """Steps of the frames in the dump: every ``dump_every`` from 0 to the step reached.

        Empty before the first chunk (a fresh start removes any frames left in the file).
        """
        if self._step == 0:
            return []
        return list(range(0, self._step + 1, self.block))

    def z_origin(self) -> float:
        """Base plane [d]: the cut height of the base pile (RSA: the beads' centre plane)."""
        p = self.params
        if p["base_method"] == "pile":
            return float(p["base_layer_cut"] * p["base_diameter"])
        return 0.5 * float(p["base_diameter"])

    def masses(self) -> tuple[float, float]:
        """(m1, m2) [m1], m2 = ρ̄R̄³ (docs/theory.md §0)."""
        s = self.settings
        return 1.0, float(s.get("density_ratio", 1.0)) * float(s.get("radius_ratio", 1.0)) ** 3

    def metadata(self) -> dict[str, Any]:
        """The engine-neutral record (``granseg.engine.METADATA_KEYS``); extras in ``details``."""
        m1, m2 = self.masses()
        return {
            "engine": self.name,
            "parameters": dict(self.settings),
            "seed": int(self.settings["seed"]),
            "length_unit": "d",
            "length_scale": _LJ_LENGTH,
            "velocity_scale": contact.LJ_TO_THEORY["velocity"],
            "time_unit": self.time_unit,
            "z_origin": self.z_origin(),
            "masses": {"1": m1, "2": m2},
            "analysis_start": self.end_kick * self.dt,
            "time": self.time(),
            "n_frames": len(self.frame_steps()),
            "frame_times": [s * self.dt for s in self.frame_steps()],
            "initial_order": self.settings["initial_order"],
            "versions": _versions(),
            "details": self.details(),
        }

    def details(self) -> dict[str, Any]:
        """DEM specifics: timestep, steps, contacts, box, files, base, the chunks run."""
        p = self.params
        m1, m2 = self.masses()
        pairs = contact.pair_table(
            p["model"],
            k_n=p["k_n"],
            e=p["e"],
            diameters=(1.0, p["diameter_2"], p["base_diameter"]),
            masses=(m1, m2, 1.0),
            gamma_n=p.get("gamma_n"),
            v_ref=p.get("v_ref", 1.0),
            v_max=max(3.0, math.sqrt(2.0 * (p["fill_zhi"] - p["fill_zlo"]))),
            include_base_base=p["base_method"] == "pile",
            limit_damping=p["limit_damping"],
        )
        out: dict[str, Any] = {
            "units": "lj: large diameter d, large mass m1, g (dump, chunk files, z_origin)",
            "dt": self.dt,
            "steps": {
                "end_settle": int(p["steps_settle"]),
                "end_kick": self.end_kick,
                "reached": self._step,
                "dump_every": self.block,
                "chunk_every": int(p["chunk_every"]),
                "chunk_repeat": int(p["chunk_repeat"]),
                "chunk_freq": int(p["chunk_freq"]),
                "restart_every": int(p["restart_every"]),
            },
            "kick_end_time": self.end_kick * self.dt,
            "contact_table": [
                {
                    "pair": c.name,
                    "m_eff": c.m_eff,
                    "r_eff": c.r_eff,
                    "contact_time": c.contact_time,
                    "steps_per_contact": c.contact_time / self.dt,
                    "restitution": c.restitution,
                }
                for c in pairs
            ],
            "box": {"lx": p["lx"], "ly": p["ly"], "lz": p["lz"], "boundary": "p p fm"},
            "z_origin_R1": self.z_origin() * _LJ_LENGTH,
            "chunk_paths": [str(c) for c in self.chunk_paths],
            "chunk_bin_width_R1": p["bin_width"] * _LJ_LENGTH,
            "input_path": str(self.input_path),
            "log_path": str(self.log_path),
            "workdir": str(self.workdir),
            "template_params": p,
            "opened_at_step": self.opened_at,
            "runs": list(self.runs),
        }
        if self.frames_path.exists() and self.frames_path.stat().st_size > 0:
            first = _first_frame(self.frames_path)
            types = first["type"].astype(int)
            base = types == 3
            out["inserted"] = {
                "n1": int(np.count_nonzero(types == 1)),
                "n2": int(np.count_nonzero(types == 2)),
                "base": int(np.count_nonzero(base)),
            }
            if base.any():
                out["base_top_centre"] = float(first["z"][base].max())
                out["base_top_surface"] = float((first["z"] + first["radius"])[base].max())
        return out

    def finalize(self) -> dict[str, Any]:
        """Check the dump (frames every block from 0, the configured counts) and return metadata.

        Raises
        ------
        RuntimeError
            Frames missing or out of order, or other sphere counts than ``n1``, ``n2``.
        """
        steps = read_dump_steps(self.frames_path)
        expected = self.frame_steps()
        if steps != expected:
            raise RuntimeError(
                f"{self.frames_path}: frames at steps {steps[:3]}...{steps[-3:]} ({len(steps)}), "
                f"expected {len(expected)} every {self.block} steps from 0 to {self._step}"
            )
        meta = self.metadata()
        got = meta["details"]["inserted"]
        want = (int(self.settings["n1"]), int(self.settings["n2"]))
        if (got["n1"], got["n2"]) != want:
            raise RuntimeError(
                f"{self.frames_path}: {got['n1']} type-1 and {got['n2']} type-2 spheres, "
                f"expected {want[0]} + {want[1]}"
            )
        return meta
