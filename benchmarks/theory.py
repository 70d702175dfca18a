"""Benchmark: wall time of one equilibrium-profile solve (target: <= 20 ms).

Prints one line per measurement, ``<name>: <value> ms`` (the median of repeated solves, after
one warm-up solve that loads the compiled kernels). Cases:

* ``isothermal_profile_R0.7``: Eq. 11, R = 0.7, equal density, T = 1, nu(z0) = 0.4,
  81 heights on [0, 40], z0 = 3 (a Fig. 12 style MC comparison);
* ``chute_profile_R0.7``: Eqs. 27-30 with a quadratic T(z), beta = 25 deg, same state (Fig. 15-18);
* ``chute_profile_R1_rho0.5``: equal sizes, rho = 0.5 (Fig. 5-8);
* ``chute_profile_R0.7_reference_transport``: as the second, with B_i through the NumPy API
  ``theory.transport.transport_coefficients`` (the same kernel, called from Python at every
  right-hand-side evaluation) instead of inside the compiled right-hand side;
* ``chute_profile_R0.7_ghd``: as ``chute_profile_R0.7`` with the inelastic GHD closure
  (``closure="ghd"``, e = 0.9: the HCS and first-Sonine coefficients at every right-hand-side
  evaluation, compiled);
* ``ghd_state_R0.7``: one GHD state (HCS T1/T2, cooling rate, D_ij, D_i^T;
  ``theory._ghd_kernels.coefficients``) per call, in us, the mean over a batch of 20000 states
  at nu = 0.4, e = 0.9; beside it ``ghd_state_mfix_oracle``, the same state through MFIX's
  GhdTheory routines (the peer, built outside the repository: tests/data/ghd_mfix_oracle.md),
  when ``GRANSEG_GHD_ORACLE`` names its driver executable (process start included, amortised
  over the batch);
* ``fit_linear_effective_temperature_R0.9``: one Fig. 20 style fit (16 points), in ms;
* ``transient_solve_R0.7_chute``: one transient segregation solve (theory.transient), R = 0.7,
  quadratic T(z), beta = 25 deg, 40 cells on [0, 10], from a mixed start to t = 300 (about 25
  relaxation times), in s.

Run: ``NUMBA_CACHE_DIR=.numba_cache .venv/bin/python benchmarks/theory.py [--quick]``
(``--quick`` or ``GRANSEG_BENCH_QUICK=1``: one timed solve per case and the transient solve to
t = 30 only; the same code paths, noisier numbers; what ``tests/test_benchmarks.py`` runs).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np
from _bench import add_quick_flag  # before the folder leaves the import path, below

# this file is named like the package it measures: drop its own folder from the import path
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]
os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(_HERE, "..", ".numba_cache"))

from theory import equilibrium as eq  # noqa: E402
from theory import fits  # noqa: E402
from theory.transport import transport_coefficients  # noqa: E402

FOUR_PI_3 = 4.0 * np.pi / 3.0


def state_from_nu(nu: float, R: float, x1: float = 0.5) -> np.ndarray:
    n_tot = nu / (FOUR_PI_3 * (x1 + (1.0 - x1) * R**3))
    return np.array([x1 * n_tot, (1.0 - x1) * n_tot])


def median_ms(fn: Callable[[], object], repeat: int) -> float:
    fn()  # warm-up: compiled kernels, caches
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def ghd_states(n0: np.ndarray, radii, masses, count: int) -> None:
    """Per-state time of the compiled GHD coefficients, and of the MFIX peer when available."""
    from theory import _ghd_kernels as GK  # noqa: PLC0415

    n = np.ascontiguousarray(np.tile(n0, (count, 1)))
    T, tau = np.ones(count), np.zeros(count)
    args = (float(radii[0]), float(radii[1]), float(masses[0]), float(masses[1]), 0.9, 0.9, 0.9)
    GK.coefficients_many(n[:2], *args, T[:2], tau[:2])  # compile / load
    t = time.perf_counter()
    GK.coefficients_many(n, *args, T, tau)
    print(f"ghd_state_R0.7: {1e6 * (time.perf_counter() - t) / count:.2f} us", flush=True)
    oracle = os.environ.get("GRANSEG_GHD_ORACLE")
    if not oracle:
        return
    import subprocess  # noqa: PLC0415
    import tempfile  # noqa: PLC0415

    phi = FOUR_PI_3 * n0 * np.asarray(radii) ** 3
    row = f"B,{radii[0]},{radii[1]},{masses[0]},{masses[1]},{phi[0]},{phi[1]},0.9,0.9,0.9,1\n"
    with tempfile.TemporaryDirectory() as tmp:
        states = os.path.join(tmp, "states.csv")
        with open(states, "w") as fh:
            fh.write(row * count)
        t = time.perf_counter()
        subprocess.run(
            [oracle, states, os.path.join(tmp, "extra.csv")],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        us = 1e6 * (time.perf_counter() - t) / count
    print(f"ghd_state_mfix_oracle: {us:.2f} us", flush=True)


def main(quick: bool = False) -> None:
    z = np.linspace(0.0, 40.0, 81)
    z0 = 3.0
    n0 = state_from_nu(0.4, 0.7)
    radii, masses = [1.0, 0.7], [1.0, 0.343]
    T_quad = fits.PolynomialTemperature((0.6, 0.04, -0.0005))
    n0_eq = state_from_nu(0.4, 1.0)

    cases = {
        "isothermal_profile_R0.7": (
            lambda: eq.isothermal_profile(z, z0, n0, radii, masses, 1.0),
            20,
        ),
        "chute_profile_R0.7": (
            lambda: eq.chute_profile(z, z0, n0, radii, masses, T_quad, beta_deg=25.0),
            20,
        ),
        "chute_profile_R1_rho0.5": (
            lambda: eq.chute_profile(z, z0, n0_eq, [1, 1], [1, 0.5], T_quad, beta_deg=25.0),
            20,
        ),
        "chute_profile_R0.7_reference_transport": (
            lambda: eq.chute_profile(
                z, z0, n0, radii, masses, T_quad, beta_deg=25.0, transport=transport_coefficients
            ),
            3,
        ),
    }
    cases["chute_profile_R0.7_ghd"] = (
        lambda: eq.chute_profile(
            z, z0, n0, radii, masses, T_quad, beta_deg=25.0, closure="ghd", restitution=0.9
        ),
        10,
    )
    for name, (fn, repeat) in cases.items():
        print(f"{name}: {median_ms(fn, 1 if quick else repeat):.2f} ms", flush=True)
    ghd_states(n0, radii, masses, 2000 if quick else 20000)

    R = 0.9
    n09 = state_from_nu(0.4, R)
    zd = np.linspace(3.5, 15.0, 16)
    truth = eq.chute_profile(
        zd, z0, n09, [1, R], [1, R**3], fits.LinearTemperature(0.4, 0.03), beta_deg=24.0
    )
    y = np.log(truth[0] / truth[1]) + np.random.default_rng(0).normal(0, 0.02, zd.size)

    def fit() -> None:
        fits.fit_linear_effective_temperature(
            zd, y, np.full(zd.size, 0.02), z0, n09, [1, R], [1, R**3], 24.0
        )

    ms = median_ms(fit, 1 if quick else 3)
    print(f"fit_linear_effective_temperature_R0.9: {ms:.1f} ms", flush=True)

    from theory import transient  # noqa: PLC0415

    grid = transient.uniform_grid(0.0, 10.0, 40)
    t_end = 30.0 if quick else 300.0

    def solve() -> None:
        transient.segregation_transient(
            grid,
            np.full((2, 40), 0.04),
            radii,
            masses,
            fits.PolynomialTemperature((2.0, -0.08)),
            beta_deg=25.0,
            t_end=t_end,
            t_eval=[0.0, t_end],
        )

    print(f"transient_solve_R0.7_chute: {median_ms(solve, 1) / 1e3:.2f} s", flush=True)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_quick_flag(ap, "one timed solve per case, transient to t = 30 (also GRANSEG_BENCH_QUICK=1)")
    main(ap.parse_args().quick)
