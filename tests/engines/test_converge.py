"""Tests of the run-until-converged loop (granseg.converge) on a deterministic toy engine and a
synthetic gate: a test of the loop's decisions, budgets and resume, not of the gate."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granseg.converge import Budget, budget_from_settings, run_until_converged
from tests.engines.toy_engine import ToyEngine, gate, observables

# x relaxes from 5 to 1 with tau = 4 s; |x - 1| < 0.05 first near t = 4 ln(80) = 17.5 s
SETTINGS = dict(dt=0.5, seed=3, x0=5.0, x_inf=1.0, tau=4.0, noise=0.01)
GATE = dict(x_inf=1.0, tol=0.05, tau=4.0, min_production_tau=3.0)


def _run(workdir: Path, budget: Budget, settings=SETTINGS, **kw):
    workdir.mkdir(parents=True, exist_ok=True)
    eng = ToyEngine.open(dict(settings), workdir)
    return run_until_converged(
        eng,
        gate=gate,
        observables=observables,
        budget=budget,
        gate_kwargs=GATE,
        output_path=workdir / "simulation.json",
        **kw,
    )


BUDGET = Budget(chunk=5.0, min_time=10.0, max_time=200.0, max_wall_s=1e6)


def test_stops_when_converged_and_the_window_is_long_enough(tmp_path):
    rec = _run(tmp_path, BUDGET)
    c = rec["convergence"]
    assert c["converged"] is True and c["reason"] == "converged"
    # steady from ~17.5 s, a window of 3 tau = 12 s is needed: stop at the first chunk end after
    assert 17.0 <= c["t_start"] <= 19.0 and c["needed_time"] == 0.0
    stop = 5.0 * -(-(c["t_start"] + 12.0) // 5.0)
    assert c["time"] == stop == c["history"][-1]["time"]
    n = int(stop // 5.0)
    # assessed from min_time = 10 on, after every chunk
    assert [h["time"] for h in c["history"]] == [5.0 * k for k in range(2, n + 1)]
    # chunks where the steady state had begun but the window was too short did not stop the run
    assert [h["t_start"] is not None for h in c["history"]] == [False, False] + [True] * (n - 3)
    assert [h["stop"] for h in c["history"]] == [False] * (n - 2) + [True]
    assert [h["needed_time"] for h in c["history"]][2:-1] == [
        c["t_start"] + 12.0 - 5.0 * k for k in range(4, n)
    ]
    on_disk = json.loads((tmp_path / "simulation.json").read_text())
    assert on_disk["convergence"] == c and on_disk["engine"] == "toy"


def test_stops_at_the_simulated_time_budget_unconverged(tmp_path):
    rec = _run(tmp_path, Budget(chunk=5.0, min_time=0.0, max_time=12.0, max_wall_s=1e6))
    c = rec["convergence"]
    assert c["converged"] is False and c["reason"] == "max_time"
    assert c["time"] == 12.0  # the last chunk is cut at the budget
    assert (
        json.loads((tmp_path / "simulation.json").read_text())["convergence"]["converged"] is False
    )


def test_stops_at_the_wall_time_budget_unconverged(tmp_path):
    ticks = iter(range(0, 10_000, 7))  # every clock read advances 7 s
    rec = _run(
        tmp_path,
        Budget(chunk=1.0, min_time=0.0, max_time=200.0, max_wall_s=20.0),
        clock=lambda: float(next(ticks)),
    )
    c = rec["convergence"]
    assert c["converged"] is False and c["reason"] == "max_wall_s"
    assert c["time"] < 10.0 and c["wall_s_total"] >= 14.0


def test_min_time_holds_a_converged_run(tmp_path):
    rec = _run(tmp_path, Budget(chunk=5.0, min_time=60.0, max_time=200.0, max_wall_s=1e6))
    assert rec["convergence"]["converged"] and rec["convergence"]["time"] == 60.0


def _killed_then_resumed(tmp_path, name, **kill):
    ref = _run(tmp_path / "ref", BUDGET)
    d = tmp_path / name
    d.mkdir()
    settings = {**SETTINGS, **kill}
    script = textwrap.dedent(f"""
        from pathlib import Path
        from granseg.converge import Budget, run_until_converged
        from tests.engines.toy_engine import ToyEngine, gate, observables
        eng = ToyEngine.open({settings!r}, Path({str(d)!r}))
        run_until_converged(eng, gate=gate, observables=observables,
                            budget=Budget(**{BUDGET.__dict__!r}), gate_kwargs={GATE!r},
                            output_path=Path({str(d)!r}) / "simulation.json")
    """)
    proc = subprocess.run(
        [sys.executable, "-c", script],
        env={**os.environ, "TOY_KILL": "1"},
        cwd=Path(__file__).resolve().parents[2],
        timeout=120,
    )
    assert proc.returncode == -9  # SIGKILL-ed itself
    assert not (d / "simulation.json").exists()
    rec = _run(d, BUDGET, settings=settings)
    assert (d / "frames.txt").read_bytes() == (tmp_path / "ref" / "frames.txt").read_bytes()
    strip = [
        {k: v for k, v in h.items() if k != "wall_s_total"} for h in rec["convergence"]["history"]
    ]
    ref_strip = [
        {k: v for k, v in h.items() if k != "wall_s_total"} for h in ref["convergence"]["history"]
    ]
    assert strip == ref_strip
    for key in ("converged", "reason", "time", "t_start", "needed_time", "report"):
        assert rec["convergence"][key] == ref["convergence"][key]


def test_resume_after_sigkill_between_chunks_gives_the_same_result(tmp_path):
    _killed_then_resumed(tmp_path, "between", kill_at=15.0, kill_after_advance=True)


def test_resume_after_sigkill_mid_chunk_gives_the_same_result(tmp_path):
    _killed_then_resumed(tmp_path, "mid", kill_at=17.5)


def test_a_finished_run_reruns_to_the_same_record_without_advancing(tmp_path):
    ref = _run(tmp_path, BUDGET)
    size = (tmp_path / "frames.txt").stat().st_size
    again = _run(tmp_path, BUDGET)
    assert (tmp_path / "frames.txt").stat().st_size == size
    assert again["convergence"]["time"] == ref["convergence"]["time"]
    assert again["convergence"]["history"] == ref["convergence"]["history"]


def test_a_larger_budget_continues_an_unconverged_run(tmp_path):
    short = _run(tmp_path, Budget(chunk=5.0, min_time=0.0, max_time=10.0, max_wall_s=1e6))
    assert not short["convergence"]["converged"]
    rec = _run(tmp_path, BUDGET)
    assert rec["convergence"]["converged"] and rec["convergence"]["time"] >= 30.0
    assert (tmp_path / "frames.txt").read_bytes() == (
        _run(tmp_path / "fresh", BUDGET),
        (tmp_path / "fresh" / "frames.txt").read_bytes(),
    )[1]


@pytest.mark.parametrize(
    "block, field",
    [
        ({"chunk": 0.0, "min_time": 0, "max_time": 10, "max_wall_s": 10}, "convergence.chunk"),
        ({"chunk": 5.0, "min_time": 0, "max_time": 1, "max_wall_s": 10}, "convergence.max_time"),
        ({"chunk": 5.0, "min_time": 0, "max_time": 10, "max_wall_s": -1}, "convergence.max_wall_s"),
        ({"chunk": 5.0, "min_time": 0, "max_time": 10}, "max_wall_s"),
        ({"chunk": 5.0, "min_time": 0, "max_time": 10, "max_wall_s": 1, "oops": 1}, "oops"),
    ],
)
def test_bad_budget_is_named(block, field):
    with pytest.raises(ValueError, match=field):
        budget_from_settings(block)


# --- FrameObservables: each frame parsed once over a run ---------------------------------------


class _DumpEngine:
    """Engine stand-in: a dump file grown or truncated by the test, with its metadata."""

    def __init__(self, path):
        self.frames_path = path
        self.steps: list[int] = []

    def write(self, steps, rng) -> None:
        from granseg.frames import Frame, write_frame

        with open(self.frames_path, "a") as fh:
            for step in steps:
                n = 12
                write_frame(
                    fh,
                    Frame(
                        step=step,
                        box=np.array([[0.0, 6.0], [0.0, 6.0], [0.0, 20.0]]),
                        ids=np.arange(1, n + 1),
                        types=np.array([1, 2] * (n // 2)),
                        radius=np.full(n, 0.5),
                        pos=rng.uniform(0.5, 5.5, (n, 3)),
                        vel=rng.normal(size=(n, 3)),
                    ),
                )
                self.steps.append(step)

    def truncate(self, keep: int) -> None:
        from analysis.reading.reader import scan_dump

        index = scan_dump(self.frames_path)
        lines = self.frames_path.read_text().splitlines(keepends=True)
        self.frames_path.write_text("".join(lines[: keep * (9 + index.n_atoms)]))
        self.steps = self.steps[:keep]

    def metadata(self) -> dict:
        return {
            "length_scale": 2.0,
            "velocity_scale": 2.0**0.5,
            "frame_times": [0.5 * s for s in self.steps],
            "masses": {"1": 1.0, "2": 0.5},
            "z_origin": 0.25,
        }


def test_frame_observables_parses_only_new_frames_and_matches_a_full_read(tmp_path, monkeypatch):
    import analysis.observables.frame as frame
    from analysis.observables.frame import FrameObservables, frame_observables_of

    rng = np.random.default_rng(5)
    eng = _DumpEngine(tmp_path / "frames.dump")
    eng.write(range(0, 5), rng)
    parsed = []
    real = frame.read_frames

    def counting(*args, **kwargs):
        for fr in real(*args, **kwargs):
            parsed.append(fr.step)
            yield fr

    monkeypatch.setattr(frame, "read_frames", counting)
    obs = FrameObservables()
    obs(eng)
    eng.write(range(5, 8), rng)
    t, inc = obs(eng)
    assert parsed == list(range(8))  # the first five frames were not parsed again
    t_full, full = frame_observables_of(eng)
    np.testing.assert_array_equal(t, t_full)
    np.testing.assert_allclose(t, 0.5 * np.arange(8) * 2.0 / 2.0**0.5)
    pd.testing.assert_frame_equal(inc, full)
    # truncated (e.g. to a checkpoint) and regrown with other frames: the cache is dropped
    eng.truncate(3)
    eng.write(range(3, 6), np.random.default_rng(9))
    parsed.clear()
    _, after = obs(eng)
    assert parsed == list(range(6))
    pd.testing.assert_frame_equal(after, frame_observables_of(eng)[1])
