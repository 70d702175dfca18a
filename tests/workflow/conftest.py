"""Shared fixture of the workflow tests: the tiny pipeline (config/test.yaml) run once per session.

tests/workflow/test_workflow.py checks its outputs; tests/workflow/test_slurm.py runs some of the
same targets through a SLURM cluster and compares them with it, so the pipeline runs locally once.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def test_pipeline_run(tmp_path_factory) -> tuple[Path, Path]:
    """(working directory, config file) of one local ``--cores 2`` run of config/test.yaml."""
    work = tmp_path_factory.mktemp("wf")
    cfg = work / "config.yaml"
    cfg.write_text(
        yaml.safe_dump(yaml.safe_load((ROOT / "config" / "test.yaml").read_text()), sort_keys=False)
    )
    cmd = [
        *(sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")),
        *("-d", str(work), "--configfile", str(cfg), "--replace-workflow-config"),
        *("--cores", "2"),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    return work, cfg
