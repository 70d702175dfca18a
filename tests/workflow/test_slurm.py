"""The workflow on a real one-node SLURM cluster through the cluster profile.

The set-up brings up SLURM from Debian's packages (``slurm-wlm``, ``munge``; installed with
apt-get when ``slurmctld`` is missing and the test runs as root): munged on its own key and
socket, slurmctld and slurmd of a minimal slurm.conf (this host as the only node with the CPUs
and memory ``slurmd -C`` reports, ``select/cons_tres``, no accounting database) on free ports,
state in a temporary directory. It then runs targets of config/test.yaml through
``snakemake-executor-plugin-slurm`` with workflow/profiles/slurm and checks that every job went
through sbatch and that the outputs equal those of the local run of the same configuration
(tests/workflow/conftest.py) for the same seeds. The daemons are stopped at the end. Where SLURM
cannot be brought up the test is skipped with the reason.

The plugin's job step strips ``SLURM_CONF`` from the environment of the ``srun`` it runs inside each
job, so srun reads the default /etc/slurm/slurm.conf: the set-up writes the cluster's file there
(and removes it at the end), and skips when a slurm.conf of another cluster is already there.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
PROFILE = ROOT / "workflow" / "profiles" / "slurm"
SYSTEM_CONF = Path("/etc/slurm/slurm.conf")
PACKAGES = ("slurm-wlm", "munge")
MARK = "# granseg test cluster"


def _run(cmd: list[str], timeout: float = 60, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kw)


def _install_slurm() -> str | None:
    """Install the Debian packages if needed; the reason SLURM is unavailable, or None."""
    if shutil.which("slurmctld") and shutil.which("munged"):
        return None
    if os.geteuid() != 0:
        return (
            "slurmctld is not installed and the test is not root, so it cannot apt-get install it"
        )
    if shutil.which("apt-get") is None:
        return "slurmctld is not installed and there is no apt-get to install slurm-wlm and munge"
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    install = ["apt-get", "install", "-y", "-q", "--no-install-recommends", *PACKAGES]
    proc = _run(install, timeout=600, env=env)
    if proc.returncode != 0:  # a fresh machine has no package lists yet
        _run(["apt-get", "update", "-q"], timeout=600, env=env)
        proc = _run(install, timeout=600, env=env)
    if proc.returncode != 0 or not shutil.which("slurmctld"):
        return f"apt-get install {' '.join(PACKAGES)} failed: {proc.stderr.strip()[-500:]}"
    return None


def _free_ports(n: int) -> list[int]:
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def _slurm_conf(d: Path, node_line: str, ctld_port: int, slurmd_port: int) -> str:
    node = node_line.split()[0].split("=", 1)[1]
    return "\n".join(
        [
            MARK,
            "ClusterName=granseg",
            f"SlurmctldHost={node}(127.0.0.1)",
            f"SlurmctldPort={ctld_port}",
            f"SlurmdPort={slurmd_port}",
            "AuthType=auth/munge",
            f"AuthInfo=socket={d}/munge.socket",
            "CredType=cred/munge",
            "SlurmUser=root",
            "SlurmdUser=root",
            f"StateSaveLocation={d}/state",
            f"SlurmdSpoolDir={d}/spool",
            f"SlurmctldPidFile={d}/slurmctld.pid",
            f"SlurmdPidFile={d}/slurmd.pid",
            f"SlurmctldLogFile={d}/slurmctld.log",
            f"SlurmdLogFile={d}/slurmd.log",
            # no cgroups (containers), no accounting database
            "ProctrackType=proctrack/linuxproc",
            "TaskPlugin=task/none",
            "SelectType=select/cons_tres",
            "SelectTypeParameters=CR_Core_Memory",
            "SchedulerType=sched/backfill",
            "JobAcctGatherType=jobacct_gather/none",
            "AccountingStorageType=accounting_storage/none",
            "JobCompType=jobcomp/none",
            "MpiDefault=none",
            "ReturnToService=2",
            # squeue must still see a finished job when the plugin polls
            "MinJobAge=600",
            "InactiveLimit=0",
            "KillWait=5",
            f"{node_line} NodeAddr=127.0.0.1 State=UNKNOWN",
            "PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP",
            "",
        ]
    )


def _stop(pid_file: Path) -> None:
    try:
        pid = int(pid_file.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return
    try:
        os.kill(pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.2)
    os.kill(pid, signal.SIGKILL)


@pytest.fixture(scope="session")
def slurm_cluster(tmp_path_factory):
    """Environment for the SLURM client commands of a running one-node cluster, plus timings."""
    t0 = time.monotonic()
    reason = _install_slurm()
    if reason:
        pytest.skip(f"SLURM not available: {reason}")
    t_install = time.monotonic() - t0
    if SYSTEM_CONF.exists() and MARK not in SYSTEM_CONF.read_text(errors="replace"):
        pytest.skip(
            f"SLURM not started: {SYSTEM_CONF} belongs to another cluster, and the plugin's srun "
            "inside a job would read it"
        )
    d = tmp_path_factory.mktemp("slurm")
    for sub in ("state", "spool"):
        (d / sub).mkdir()
    started: list[Path] = []
    wrote_conf = False
    env = {**os.environ, "SLURM_CONF": str(d / "slurm.conf")}
    try:
        key = _run(["mungekey", "--create", f"--keyfile={d}/munge.key"])
        munged = _run(
            [
                *("munged", "--force", f"--socket={d}/munge.socket", f"--key-file={d}/munge.key"),
                *(f"--log-file={d}/munged.log", f"--pid-file={d}/munged.pid"),
                f"--seed-file={d}/munged.seed",
            ]
        )
        started.append(d / "munged.pid")
        if key.returncode or munged.returncode:
            pytest.skip(f"SLURM not started: munged failed: {key.stderr}{munged.stderr}".strip())
        node = _run(["slurmd", "-C"]).stdout.splitlines()[0]
        conf = _slurm_conf(d, node, *_free_ports(2))
        (d / "slurm.conf").write_text(conf)
        SYSTEM_CONF.parent.mkdir(parents=True, exist_ok=True)
        SYSTEM_CONF.write_text(conf)
        wrote_conf = True
        for daemon, pid in (("slurmctld", "slurmctld.pid"), ("slurmd", "slurmd.pid")):
            proc = _run([daemon, "-f", str(d / "slurm.conf")], env=env)
            started.append(d / pid)
            if proc.returncode:
                log = (d / f"{daemon}.log").read_text(errors="replace")[-1000:]
                pytest.skip(f"SLURM not started: {daemon} failed: {proc.stderr}{log}")
        deadline = time.monotonic() + 60
        state = ""
        while time.monotonic() < deadline:
            state = _run(["sinfo", "-h", "-N", "-o", "%t"], env=env).stdout.strip()
            if state == "idle":
                break
            time.sleep(0.5)
        else:
            log = (d / "slurmctld.log").read_text(errors="replace")[-1000:]
            pytest.skip(f"SLURM not started: the node is {state!r}, not idle, after 60 s: {log}")
        yield {"env": env, "install_s": t_install, "start_s": time.monotonic() - t0 - t_install}
    finally:
        jobs = _run(["squeue", "-h", "-o", "%i"], env=env).stdout.split() if wrote_conf else []
        if jobs:
            _run(["scancel", *jobs], env=env)
        for pid_file in reversed(started):
            _stop(pid_file)
        if wrote_conf:
            SYSTEM_CONF.unlink(missing_ok=True)


#: The slice of config/test.yaml run through SLURM: one mc and one edmd case (the one that stops
#: converged well inside its wall budget, so that its result depends on the seed alone), each
#: to its theory, and a figure of the mc case: 7 jobs.
CASES = ("rho0.5_T1", "edmd_R0.7")
FIGURE = "fig04"


def _targets(cfg: dict) -> list[str]:
    out = cfg["results_dir"]
    assert set(CASES) <= set(cfg["cases"]) and FIGURE in cfg["figures"], "config/test.yaml changed"
    return [f"{out}/{c}/theory.csv" for c in CASES] + [f"{out}/figures/{FIGURE}.csv"]


def test_test_config_through_slurm_equals_the_local_run(slurm_cluster, test_pipeline_run, tmp_path):
    local, cfg_path = test_pipeline_run
    cfg = yaml.safe_load(cfg_path.read_text())
    cases, targets = CASES, _targets(cfg)
    work = tmp_path / "slurm_run"
    work.mkdir()
    shutil.copy(cfg_path, work / "config.yaml")
    cmd = [
        *(sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d", str(work)),
        *("--configfile", str(work / "config.yaml"), "--replace-workflow-config"),
        *("--workflow-profile", str(PROFILE)),
        # the profile as it is, except: no account on this cluster, fast first status check,
        # failures at once instead of retried, and the SLURM logs of successful jobs kept
        *("--slurm-no-account", "--slurm-init-seconds-before-status-checks", "2"),
        *("--retries", "0", "--slurm-keep-successful-logs"),
        *targets,
    ]
    t0 = time.monotonic()
    proc = subprocess.run(
        cmd, capture_output=True, text=True, timeout=900, env=slurm_cluster["env"]
    )
    wall = time.monotonic() - t0
    text = proc.stdout + proc.stderr
    submitted = re.findall(r"Job \d+ has been submitted with SLURM jobid (\d+)", text)
    planned = re.search(r"^total\s+(\d+)$", text, flags=re.M)
    print(
        f"\nSLURM end to end: {wall:.0f} s wall for {len(targets)} targets, {len(submitted)} jobs "
        f"submitted through sbatch (apt-get {slurm_cluster['install_s']:.0f} s, cluster start "
        f"{slurm_cluster['start_s']:.0f} s)"
    )
    assert proc.returncode == 0, f"snakemake on SLURM failed:\n{text[-6000:]}"
    # every planned job ran as its own SLURM job (no local rules), each with its SLURM log
    assert planned is not None and len(submitted) == int(planned.group(1)) >= 7
    logs = {p.stem for p in (work / "logs" / "slurm").rglob("*.log")}
    assert set(submitted) <= logs

    out = cfg["results_dir"]
    for case in cases:
        engine = cfg["cases"][case]["engine"]
        names = ["profiles.csv", "convergence.csv", "theory.csv"]
        if (local / out / case / "theory_variants.csv").exists():
            names.append("theory_variants.csv")
        for name in names:
            a = pd.read_csv(local / out / case / name)
            b = pd.read_csv(work / out / case / name)
            pd.testing.assert_frame_equal(a, b, check_exact=True, obj=f"{case}/{name}")
        sim = [
            json.loads((root / out / case / engine / "simulation.json").read_text())
            for root in (local, work)
        ]
        for key in ("seed", "parameters", "time", "n_frames", "analysis_start"):
            assert sim[0][key] == sim[1][key], (case, key)
        assert sim[1]["seed"] == cfg["cases"][case]["seed"]
        assert sim[0]["convergence"]["reason"] == sim[1]["convergence"]["reason"]
    fig = targets[-1]
    pd.testing.assert_frame_equal(
        pd.read_csv(local / fig), pd.read_csv(work / fig), check_exact=True, obj=fig
    )
    print(f"outputs equal to the local run's: {', '.join(cases)} and {Path(fig).name}")
