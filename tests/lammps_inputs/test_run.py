"""The runner: LAMMPS errors surface with their message; timeouts and kills stop the process
group (the chunked chute's resume after a kill: test_engine.py)."""

import os
import time
from pathlib import Path

import pytest

from lammps_inputs.render import render_input
from lammps_inputs.run import LammpsError, LammpsTimeout, run_lammps


def _write(tmp_path, text):
    path = tmp_path / "in.test"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("units lj\nnot_a_command 1\n", "Unknown command"),
        ("units lj\natom_style sphere\npair_style granular/nonexistent\n", "pair style"),
        (
            "units lj\natom_style sphere\nboundary f f f\nregion b block 0 5 0 5 0 5\n"
            "create_box 1 b\ncreate_atoms 1 single 2 2 2\nvelocity all set 50 0 0\n"
            "fix i all nve/sphere\nthermo 10\nrun 100\n",
            "Lost atoms",
        ),
    ],
    ids=["bad-syntax", "missing-style", "lost-atoms"],
)
def test_lammps_error_surfaces_with_message(tmp_path, body, message):
    inp = _write(tmp_path, body)
    with pytest.raises(LammpsError) as info:
        run_lammps(inp, tmp_path / "log.lammps", workdir=tmp_path)
    assert message in info.value.message
    assert str(tmp_path / "log.lammps") in str(info.value)


def _processes_with(text):
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if text in cmd:
            found.append(int(pid))
    return found


def test_timeout_stops_the_whole_process_group(tmp_path):
    # the wheel's lmp is a Python wrapper that forks the real binary (docs/theory.md §11)
    inp = _write(tmp_path, "units lj\nvariable a loop 100000000\nlabel l\nnext a\njump SELF l\n")
    with pytest.raises(LammpsTimeout):
        run_lammps(inp, tmp_path / "log.lammps", workdir=tmp_path, timeout=3)
    time.sleep(0.5)
    assert _processes_with(str(inp)) == []


@pytest.mark.parametrize(
    ("kw", "marker"), [({"mpi_ranks": 2}, "2 MPI tasks"), ({"omp_threads": 2}, "2 OpenMP threads")]
)
def test_parallel_launch_gives_the_serial_collision(tmp_path, kw, marker):
    # same Hertz collision serially, on 2 MPI ranks (bundled MPICH) and on 2 OpenMP threads
    # (gran/hertz/history/omp): the same restitution to round-off
    from lammps_inputs import contact
    from lammps_inputs.cases import collision_params, read_collision_trace

    g = contact.hertz_gamma_n(1.0e5, 0.7, 0.5, 0.25, 1.0)
    p = collision_params(
        log_file="log.lammps",
        trace_file="trace.txt",
        speed=1.0,
        model="hertz",
        k_n=1.0e5,
        gamma_n=g,
    )
    render_input("collision.in.j2", p, tmp_path / "in.c")
    e = {}
    for name, extra in (("serial", {}), ("parallel", kw)):
        run_lammps(tmp_path / "in.c", tmp_path / "log.lammps", workdir=tmp_path, **extra)
        e[name] = read_collision_trace(tmp_path / "trace.txt", (1.0, 1.0), p["dt"])["e"]
    assert marker in (tmp_path / "log.lammps").read_text()
    assert e["parallel"] == pytest.approx(e["serial"], rel=1e-9)  # summation order only
