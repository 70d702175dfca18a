"""Throughput of the hard-sphere Monte Carlo (hardspheres.mc), in trial moves per second.

Prints one line per measurement, ``<name>: <value> moves/s``, measured on the production
part of a run (step sizes tuned and frozen, after equilibration), one core. Each system is
given twice: per wall-clock second, and (``_cpu``) per second of CPU time of the thread,
which is less sensitive to other processes sharing the machine:

- ``mc_N600``: the default Fig. 3 system (300 + 300 equal spheres, rho = 0.5, T = 1,
  box 50 R1 = 25 large diameters, lid 100 R1, 10 % swaps);
- ``mc_N10000_nu0.3``: 10^4 equal spheres at packing fraction 0.3 (T = 1e6, so gravity is
  negligible and the fluid is uniform; the lid height gives nu = 0.3 in a 50 x 50 box).

Usage: ``python benchmarks/mc.py [--quick]`` (``--quick`` or ``GRANSEG_BENCH_QUICK=1``: runs a
fifth as long, noisier numbers; what ``tests/test_benchmarks.py`` runs).
"""

from __future__ import annotations

import argparse
import math
import tempfile
import warnings
from pathlib import Path

from _bench import add_quick_flag

from hardspheres.mc import run_mc


def _measure(
    tmp: Path,
    name: str,
    *,
    n1: int,
    n2: int,
    temperature: float,
    lid: float,
    density_ratio: float,
    swap: float,
    equil: int,
    prod: int,
) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # lid warnings are not the point here
        meta = run_mc(
            tmp / f"{name}.dump",
            tmp / f"{name}.json",
            n1=n1,
            n2=n2,
            radius_ratio=1.0,
            density_ratio=density_ratio,
            temperature=temperature,
            box_width=50.0,
            lid_height=lid,
            equilibration_sweeps=equil,
            production_sweeps=prod,
            frame_interval=prod,
            checkpoint_interval=10 * (equil + prod),
            swap_fraction=swap,
            target_acceptance=0.4,
            seed=1,
            progress=False,
        )
    return meta["moves_per_s_production"], meta["moves_per_cpu_s_production"]


def main(quick: bool = False) -> None:
    f = 0.2 if quick else 1.0
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        # warm-up: compile or load the numba kernels outside the timings
        _measure(
            tmp,
            "warm",
            n1=10,
            n2=10,
            temperature=1.0,
            lid=20.0,
            density_ratio=0.5,
            swap=0.1,
            equil=10,
            prod=10,
        )
        v, c = _measure(
            tmp,
            "n600",
            n1=300,
            n2=300,
            temperature=1.0,
            lid=100.0,
            density_ratio=0.5,
            swap=0.1,
            equil=int(3000 * f),
            prod=int(10000 * f),
        )
        print(f"mc_N600: {v:.4g} moves/s", flush=True)
        print(f"mc_N600_cpu: {c:.4g} moves/s", flush=True)
        n = 10_000
        lid = n * 4.0 / 3.0 * math.pi / (0.3 * 50.0**2)  # nu = 0.3 in a 50 x 50 box
        v, c = _measure(
            tmp,
            "n10000",
            n1=n,
            n2=0,
            temperature=1e6,
            lid=lid,
            density_ratio=1.0,
            swap=0.0,
            equil=int(300 * f),
            prod=int(500 * f),
        )
        print(f"mc_N10000_nu0.3: {v:.4g} moves/s", flush=True)
        print(f"mc_N10000_nu0.3_cpu: {c:.4g} moves/s", flush=True)


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_quick_flag(p, "shorter runs, noisier (also GRANSEG_BENCH_QUICK=1)")
    main(p.parse_args().quick)
