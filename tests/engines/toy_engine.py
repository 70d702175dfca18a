"""A deterministic toy engine meeting granseg.engine.Engine, for tests of the convergence loop.

Its one observable relaxes as x(t) = x_inf + (x0 - x_inf) exp(-t/tau) plus seeded noise, one
frame (a text line ``t x``) every ``dt``; the checkpoint (JSON: time, RNG state, bytes of the
frames file) is written at the end of every ``advance``. ``kill_at`` makes the process SIGKILL
itself when the engine reaches that time (mid-chunk) or, with ``kill_after_advance``, right
after the checkpoint of the advance that reaches it (between chunks).
"""

from __future__ import annotations

import json
import math
import os
import signal
from pathlib import Path

import numpy as np

from granseg.io import atomic_write_json


class ToyEngine:
    name = "toy"
    time_unit = "s"

    def __init__(self, settings: dict, workdir: Path) -> None:
        self.settings = settings
        self.frames_path = workdir / "frames.txt"
        self.ckpt = workdir / "toy.ckpt"
        self.dt = float(settings["dt"])
        self.k = 0
        self.rng = np.random.default_rng(settings["seed"])
        size = 0
        if self.ckpt.exists():
            ck = json.loads(self.ckpt.read_text())
            if ck["settings"] == settings:
                self.k = ck["k"]
                self.rng.bit_generator.state = ck["rng"]
                size = ck["bytes"]
        with open(self.frames_path, "ab") as fh:
            fh.truncate(size)

    @classmethod
    def open(cls, settings: dict, workdir: Path) -> ToyEngine:
        return cls(settings, workdir)

    def time(self) -> float:
        return self.k * self.dt

    def advance(self, until: float) -> None:
        s = self.settings
        with open(self.frames_path, "ab") as fh:
            while self.time() < until - 1e-9 * self.dt:
                self.k += 1
                t = self.time()
                x = s["x_inf"] + (s["x0"] - s["x_inf"]) * math.exp(-t / s["tau"])
                x += s["noise"] * self.rng.standard_normal()
                fh.write(f"{t:.12g} {x:.12g}\n".encode())
                fh.flush()
                if (
                    s.get("kill_at") is not None
                    and not s.get("kill_after_advance")
                    and abs(t - s["kill_at"]) < 1e-9
                    and os.environ.get("TOY_KILL")
                ):
                    os.kill(os.getpid(), signal.SIGKILL)
            fh.flush()
            os.fsync(fh.fileno())
            size = fh.tell()
        atomic_write_json(
            self.ckpt,
            {"settings": s, "k": self.k, "rng": self.rng.bit_generator.state, "bytes": size},
        )
        if (
            s.get("kill_after_advance")
            and abs(self.time() - s["kill_at"]) < 1e-9
            and os.environ.get("TOY_KILL")
        ):
            os.kill(os.getpid(), signal.SIGKILL)

    def metadata(self) -> dict:
        return {
            "engine": self.name,
            "parameters": self.settings,
            "seed": self.settings["seed"],
            "length_unit": "R1",
            "length_scale": 1.0,
            "velocity_scale": 1.0,
            "time_unit": self.time_unit,
            "z_origin": 0.0,
            "masses": {"1": 1.0, "2": 1.0},
            "analysis_start": 0.0,
            "time": self.time(),
            "n_frames": self.k,
            "frame_times": [self.dt * (i + 1) for i in range(self.k)],
            "initial_order": "mixed",
            "versions": {},
            "details": {},
        }

    def finalize(self) -> dict:
        return self.metadata()


def observables(engine: ToyEngine):
    data = np.loadtxt(engine.frames_path, ndmin=2)
    return data[:, 0], data[:, 1]


class Report:
    def __init__(self, converged, t_start, needed_time):
        self.converged, self.t_start, self.needed_time = converged, t_start, needed_time

    def to_dict(self):
        return {
            "converged": self.converged,
            "t_start": self.t_start,
            "needed_time": self.needed_time,
        }


def gate(t, x, *, x_inf: float, tol: float, tau: float, min_production_tau: float):
    """Synthetic gate: steady from the first time |x - x_inf| < tol; converged once the window
    after it spans min_production_tau * tau; needed_time is the further time to that."""
    inside = np.flatnonzero(np.abs(x - x_inf) < tol)
    if inside.size == 0:
        return Report(False, None, None)
    t_start = float(t[inside[0]])
    needed = max(0.0, t_start + min_production_tau * tau - float(t[-1]))
    return Report(needed == 0.0, t_start, needed)
