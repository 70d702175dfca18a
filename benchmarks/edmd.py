"""Benchmark of the event-driven MD engine (hardspheres.edmd): collisions per second.

Prints one line per measurement, ``<name>: <value> events/s``, where an event is an executed
collision (pair, base bead, floor or lid). Cell crossings and stale (invalidated) predictions
are bookkeeping, reported separately as ``<name>_all`` (every popped event). Run with
``nice -n 15 .venv/bin/python benchmarks/edmd.py`` (single thread; numba compile excluded).

* ``edmd_chute_N600``: 300 + 300 equal-size spheres, ρ̄ = 0.5, e = 0.9, 30 × 30 R1 base of
  r_b = 0.5 beads on a square lattice of spacing 1.5 bead diameters, at β = 12°, where this
  flow is steady (at 25° every base tried runs away, see the EDMD report), measured after
  t = 100 (steady flow). ``edmd_chute_N600_beta25``: the same at β = 25° on a random base
  (jitter 0.5), measured over the first 2e5 collisions after t = 5 of the accelerating flow.
* ``edmd_box_N10000_nu0.3``: 10⁴ elastic monodisperse spheres, ν = 0.3, periodic cube, no
  gravity, measured after 10 collisions per particle.
"""

from __future__ import annotations

import argparse
import math
import time

from hardspheres.edmd import EDMDSystem, chute_system


def _measure(system, n_events: int) -> tuple[float, float]:
    system.reset_stats()
    t0 = time.perf_counter()
    system.run(n_events=n_events)
    dt = time.perf_counter() - t0
    c = system.event_counts()
    popped = system.n_collisions + c["cell_crossing"] + c["stale"]
    return system.n_collisions / dt, popped / dt


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--events", type=int, default=2_000_000, help="collisions per measurement")
    args = ap.parse_args(argv)

    common = dict(n1=300, n2=300, radius_ratio=1.0, density_ratio=0.5, restitution=0.9,
                  restitution_base=0.9, box_width=30.0, base_bead_radius=0.5, lid_height=None,
                  seed=1)
    chute = chute_system(beta_deg=12.0, base_layout="square", base_spacing=1.5, **common)
    chute.run(n_events=1000)  # compile
    chute.run(t_stop=100.0)
    rate, rate_all = _measure(chute, args.events)
    print(f"edmd_chute_N600: {rate:.4g} events/s", flush=True)
    print(f"edmd_chute_N600_all: {rate_all:.4g} events/s", flush=True)

    chute = chute_system(beta_deg=25.0, base_layout="random", base_jitter=0.5, **common)
    chute.run(t_stop=5.0)
    rate, rate_all = _measure(chute, min(args.events, 200_000))
    print(f"edmd_chute_N600_beta25: {rate:.4g} events/s", flush=True)
    print(f"edmd_chute_N600_beta25_all: {rate_all:.4g} events/s", flush=True)

    box = EDMDSystem.random_box(10_000, 0.3 * 6.0 / math.pi, seed=1)
    box.run(n_events=100_000)
    rate, rate_all = _measure(box, args.events)
    print(f"edmd_box_N10000_nu0.3: {rate:.4g} events/s", flush=True)
    print(f"edmd_box_N10000_nu0.3_all: {rate_all:.4g} events/s", flush=True)


if __name__ == "__main__":
    main()
