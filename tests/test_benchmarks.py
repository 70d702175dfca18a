"""Every benchmark of ``make bench`` still runs: each script in quick mode, as a subprocess.

``GRANSEG_BENCH_QUICK=1`` makes each script run small, short systems through the same code
paths as the full measurement (a few seconds each), so a change that breaks a benchmark (a
renamed argument, a refused restart) fails here instead of at the next ``make bench``. The
numbers are not checked, only that the script exits 0 and prints its measurements as
``<name>: <value> <unit>`` lines (README, "benchmarks/").
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the scripts ``make bench`` runs, in its order (checked against the Makefile below)
BENCHMARKS = ("mc", "theory", "edmd", "lammps", "reader")
#: ``<name>: <value> <unit>``; names may hold ``/`` (ratios such as ``rendered/reference``)
LINE = re.compile(r"^[A-Za-z0-9_./:-]+: [-+0-9.eE]+(nan)? \S+")


def test_the_list_is_what_make_bench_runs():
    make = (ROOT / "Makefile").read_text()
    target = make.split("\nbench:", 1)[1].split("\n\n", 1)[0]
    assert re.findall(r"benchmarks/(\w+)\.py", target) == list(BENCHMARKS)


@pytest.mark.parametrize("name", BENCHMARKS)
def test_benchmark_runs_in_quick_mode(name, tmp_path):
    env = {
        **os.environ,
        "GRANSEG_BENCH_QUICK": "1",
        "MPLBACKEND": "Agg",
        "NUMBA_CACHE_DIR": os.environ.get("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache")),
        "TMPDIR": str(tmp_path),  # the LAMMPS benchmark's run files, removed with tmp_path
    }
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / f"{name}.py")],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, f"{name}.py exited {proc.returncode}:\n{proc.stderr[-3000:]}"
    lines = [line for line in proc.stdout.splitlines() if line.strip()]
    bad = [line for line in lines if not LINE.match(line)]
    assert not bad, f"{name}.py printed lines not of the form '<name>: <value> <unit>': {bad}"
    assert lines, f"{name}.py printed no measurement"
