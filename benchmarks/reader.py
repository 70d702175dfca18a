"""Benchmark: reading a dump's frames, parsed by MDAnalysis against the parse cache.

Prints one line per measurement, ``<name>: <value> <unit>``, for a synthetic dump of the size of a
default Monte Carlo case (600 spheres) and of a default DEM case (396 atoms with velocities):

* ``parse_mdanalysis_<case>``: :func:`analysis.reading.reader.read_frames` on the text dump
  (MDAnalysis's LAMMPSDUMP reader; the peer every reader of the pipeline used before the cache), in
  ms/frame;
* ``parse_cache_<case>``: the same frames from the parse cache (:func:`write_frame_cache`), which
  ``bin_profiles``, ``dynamics`` and ``widom`` read, in ms/frame (digest check included);
* ``write_frame_<case>``: :func:`granseg.frames.write_frame`, in ms/frame.

Run: ``.venv/bin/python benchmarks/reader.py [n_frames]`` (default 300 frames; ``--quick`` or
``GRANSEG_BENCH_QUICK=1``: 20 frames, what ``tests/test_benchmarks.py`` runs).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from _bench import add_quick_flag

from analysis.reading.reader import read_frames, write_frame_cache
from granseg.frames import Frame, write_frame


def _frames(n_frames: int, n_atoms: int, velocities: bool, seed: int) -> list[Frame]:
    rng = np.random.default_rng(seed)
    return [
        Frame(
            step=k,
            box=np.array([[0.0, 25.0], [0.0, 25.0], [0.0, 75.0]]),
            ids=np.arange(1, n_atoms + 1),
            types=rng.integers(1, 3, n_atoms),
            radius=np.full(n_atoms, 0.5),
            pos=rng.uniform(0.0, 25.0, (n_atoms, 3)),
            vel=rng.normal(size=(n_atoms, 3)) if velocities else None,
        )
        for k in range(n_frames)
    ]


def main(n_frames: int = 300) -> None:
    cases = {"mc_N600": (600, False), "dem_N396": (396, True)}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (n_atoms, vel) in cases.items():
            frames = _frames(n_frames, n_atoms, vel, seed=1)
            path = Path(tmp) / f"{name}.dump"
            t0 = time.perf_counter()
            with open(path, "w") as fh:
                for frame in frames:
                    write_frame(fh, frame)
            t1 = time.perf_counter()
            parsed = list(read_frames(path))
            t2 = time.perf_counter()
            write_frame_cache(path, parsed)
            t3 = time.perf_counter()
            cached = list(read_frames(path))
            t4 = time.perf_counter()
            assert len(cached) == len(parsed)
            per = 1e3 / n_frames
            print(f"write_frame_{name}: {(t1 - t0) * per:.3f} ms/frame")
            print(f"parse_mdanalysis_{name}: {(t2 - t1) * per:.3f} ms/frame")
            print(f"parse_cache_{name}: {(t4 - t3) * per:.3f} ms/frame")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n_frames", type=int, nargs="?", default=None, help="frames (default 300)")
    add_quick_flag(ap, "20 frames (also GRANSEG_BENCH_QUICK=1)")
    args = ap.parse_args()
    main(args.n_frames or (20 if args.quick else 300))
