"""The runner: LAMMPS errors surface with their message; timeouts and kills stop the process
group; a killed chute resumes from its newest restart file and finishes."""

import os
import signal
import threading
import time
from pathlib import Path

import pytest

from lammps_inputs.cases import CHUTE_FILE_KEYS, chute_params
from lammps_inputs.render import render_input
from lammps_inputs.run import LammpsError, LammpsTimeout, declared_files, run_lammps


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
    # the wheel's lmp is a Python wrapper that forks the real binary (theory.md §11)
    inp = _write(tmp_path, "units lj\nvariable a loop 100000000\nlabel l\nnext a\njump SELF l\n")
    with pytest.raises(LammpsTimeout):
        run_lammps(inp, tmp_path / "log.lammps", workdir=tmp_path, timeout=3)
    time.sleep(0.5)
    assert _processes_with(str(inp)) == []


FILES = {
    "log_file": "log.lammps",
    "dump_file": "prod.dump",
    "chunk_file_1": "chunks.1.txt",
    "chunk_file_2": "chunks.2.txt",
    "restart_file_a": "restart.a",
    "restart_file_b": "restart.b",
}
assert set(FILES) == set(CHUTE_FILE_KEYS)


def _dump_steps(path):
    steps, lines = [], Path(path).read_text().splitlines()
    for i, line in enumerate(lines):
        if line == "ITEM: TIMESTEP":
            steps.append(int(lines[i + 1]))
    return steps


def _chunk_steps(path):
    steps, remaining = [], 0
    for line in Path(path).read_text().splitlines():
        if line.startswith("#"):
            continue
        if remaining == 0:
            steps.append(int(line.split()[0]))
            remaining = int(line.split()[1])
        else:
            remaining -= 1
    return steps


def test_killed_run_resumes_and_finishes(tmp_path):
    p = chute_params(
        seed=7,
        files=FILES,
        n_1=300,
        n_2=300,
        density_ratio=0.5,
        t_settle=1.0,
        t_kick=0.5,
        t_flow=0.5,
        t_production=12.0,
        dump_interval=1.0,
        restart_interval=1.0,
    )
    inp = tmp_path / "in.chute"
    render_input("chute.in.j2", p, inp)
    assert declared_files(inp)["restart_files"] == ["restart.a", "restart.b"]
    end_flow = p["steps_settle"] + p["steps_kick"] + p["steps_flow"]
    end = end_flow + p["steps_production"]

    failure = {}

    def first_run():
        try:
            run_lammps(inp, tmp_path / "log.lammps", workdir=tmp_path)
        except LammpsError as exc:
            failure["exc"] = exc

    worker = threading.Thread(target=first_run)
    worker.start()
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and worker.is_alive():
        dump = tmp_path / "prod.dump"
        if dump.exists() and len(_dump_steps(dump)) >= 3:
            break
        time.sleep(0.05)
    # kill mid-way, by process group, like a cluster scheduler would
    pids = _processes_with(str(inp))
    assert pids, "the run finished before it could be killed; lengthen t_production"
    os.killpg(os.getpgid(pids[0]), signal.SIGKILL)
    worker.join(60)
    assert "exc" in failure  # the runner reports the killed run as a LAMMPS failure
    frames_before = _dump_steps(tmp_path / "prod.dump")
    assert frames_before[-1] < end

    result = run_lammps(inp, tmp_path / "log.lammps", workdir=tmp_path)
    assert result["resumed_from"] is not None
    assert end_flow <= result["restart_step"] < end
    log = (tmp_path / "log.lammps").read_text()
    assert "resuming from" in log and f"CHUTE_DONE step {end}" in log
    # the finished files hold every output step exactly once, as an uninterrupted run would
    expected_frames = list(range(end_flow, end + 1, p["dump_every"]))
    assert _dump_steps(tmp_path / "prod.dump") == expected_frames
    expected_blocks = list(range(end_flow + p["chunk_freq"], end + 1, p["chunk_freq"]))
    for name in ("chunks.1.txt", "chunks.2.txt"):
        assert _chunk_steps(tmp_path / name) == expected_blocks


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
