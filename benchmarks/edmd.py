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

Peer (``--dynamo DIR``, a directory holding the ``dynamod`` and ``dynarun`` executables of a
DynamO build, which is not part of this repository): the same elastic periodic boxes at ν = 0.3
(N = 10976 FCC start, ``dynamod -m 0 -C 14``; N = 600, ``-x 6 -y 5 -z 5 --rectangular-box``),
equilibrated for 10⁶ events, then timed by DynamO itself over ``--events`` events (its
``Avg. events/s`` line, events over wall seconds). granseg runs the same N and density in the
same call, and ``edmd/dynamo_*`` prints the ratio.

``--quick`` (or ``GRANSEG_BENCH_QUICK=1``): 2e4 collisions per measurement after short warm-ups
(t = 5 and t = 1 of the chutes, 10⁴ box collisions); the same systems and code paths in a few
seconds, noisier numbers (what ``tests/test_benchmarks.py`` runs).
"""

from __future__ import annotations

import argparse
import math
import re
import subprocess
import tempfile
import time
from pathlib import Path

from _bench import add_quick_flag

from hardspheres.edmd import EDMDSystem, chute_system


def _measure(system, n_events: int) -> tuple[float, float]:
    system.reset_stats()
    t0 = time.perf_counter()
    system.run(n_events=n_events)
    dt = time.perf_counter() - t0
    c = system.event_counts()
    popped = system.n_collisions + c["cell_crossing"] + c["stale"]
    return system.n_collisions / dt, popped / dt


def _dynamo_rate(bindir: Path, layout: list[str], n_events: int, work: Path) -> float:
    """Events per second that DynamO reports for an elastic box at ν = 0.3 (see module doc)."""
    rho = 0.3 * 6.0 / math.pi
    init, eq = work / "init.xml.bz2", work / "eq.xml.bz2"
    run = dict(check=True, capture_output=True, text=True, cwd=work)
    subprocess.run(
        [
            str(bindir / "dynamod"),
            "-m",
            "0",
            *layout,
            "-d",
            f"{rho:.7f}",
            "-s",
            "1",
            "-o",
            str(init),
        ],
        **run,
    )
    subprocess.run(
        [str(bindir / "dynarun"), str(init), "-c", "1000000", "-E", "-s", "2", "-o", str(eq)], **run
    )
    out = subprocess.run(
        [
            str(bindir / "dynarun"),
            str(eq),
            "-c",
            str(n_events),
            "-s",
            "3",
            "-o",
            str(work / "end.xml.bz2"),
            "--out-data-file",
            str(work / "out.xml.bz2"),
        ],
        **run,
    ).stdout
    m = re.findall(r"Avg\. events/s\s+([0-9.eE+-]+)", out)
    if not m:
        raise RuntimeError(f"no 'Avg. events/s' line in DynamO's output:\n{out[-2000:]}")
    return float(m[-1])


def _box_rate(n: int, n_events: int) -> float:
    box = EDMDSystem.random_box(n, 0.3 * 6.0 / math.pi, seed=1)
    box.run(n_events=10 * n)
    rate, _ = _measure(box, n_events)
    return rate


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--events", type=int, default=2_000_000, help="collisions per measurement")
    ap.add_argument(
        "--dynamo",
        type=Path,
        metavar="DIR",
        help="directory with dynamod and dynarun of a DynamO build: time the peer "
        "on the same elastic boxes, side by side",
    )
    add_quick_flag(
        ap, "2e4 collisions per measurement after short warm-ups (also GRANSEG_BENCH_QUICK=1)"
    )
    args = ap.parse_args(argv)
    warm = {"steady": 100.0, "beta25": 5.0, "box": 100_000}
    if args.quick:
        args.events = min(args.events, 20_000)
        warm = {"steady": 5.0, "beta25": 1.0, "box": 10_000}

    if args.dynamo is not None:
        for n, layout in (
            (10976, ["-C", "14"]),
            (600, ["-x", "6", "-y", "5", "-z", "5", "--rectangular-box"]),
        ):
            with tempfile.TemporaryDirectory() as tmp:
                peer = _dynamo_rate(args.dynamo, layout, args.events, Path(tmp))
            ours = _box_rate(n, args.events)
            print(f"dynamo_box_N{n}_nu0.3: {peer:.4g} events/s", flush=True)
            print(f"edmd_box_N{n}_nu0.3: {ours:.4g} events/s", flush=True)
            print(f"edmd/dynamo_box_N{n}: {ours / peer:.3g} ratio", flush=True)

    common = dict(
        n1=300,
        n2=300,
        radius_ratio=1.0,
        density_ratio=0.5,
        restitution=0.9,
        restitution_base=0.9,
        box_width=30.0,
        base_bead_radius=0.5,
        lid_height=None,
        seed=1,
    )
    chute = chute_system(beta_deg=12.0, base_layout="square", base_spacing=1.5, **common)
    chute.run(n_events=1000)  # compile
    chute.run(t_stop=warm["steady"])
    rate, rate_all = _measure(chute, args.events)
    print(f"edmd_chute_N600: {rate:.4g} events/s", flush=True)
    print(f"edmd_chute_N600_all: {rate_all:.4g} events/s", flush=True)

    chute = chute_system(beta_deg=25.0, base_layout="random", base_jitter=0.5, **common)
    chute.run(t_stop=warm["beta25"])
    rate, rate_all = _measure(chute, min(args.events, 200_000))
    print(f"edmd_chute_N600_beta25: {rate:.4g} events/s", flush=True)
    print(f"edmd_chute_N600_beta25_all: {rate_all:.4g} events/s", flush=True)

    box = EDMDSystem.random_box(10_000, 0.3 * 6.0 / math.pi, seed=1)
    box.run(n_events=warm["box"])
    rate, rate_all = _measure(box, args.events)
    print(f"edmd_box_N10000_nu0.3: {rate:.4g} events/s", flush=True)
    print(f"edmd_box_N10000_nu0.3_all: {rate_all:.4g} events/s", flush=True)


if __name__ == "__main__":
    main()
