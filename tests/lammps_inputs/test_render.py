"""Rendering: StrictUndefined, the parameter header, atomic writes, parameter checks."""

import jinja2
import pytest

from lammps_inputs.cases import CHUTE_FILE_KEYS, chute_params, collision_params
from lammps_inputs.render import render_input, render_string

FILES = {k: f"{k}.out" for k in CHUTE_FILE_KEYS}


def test_missing_parameter_is_an_error(tmp_path):
    p = chute_params(seed=3, files=FILES, n_1=10, n_2=10)
    del p["chute_angle"]
    out = tmp_path / "in.chute"
    with pytest.raises(jinja2.exceptions.UndefinedError, match="chute_angle"):
        render_input("chute.in.j2", p, out)
    assert not out.exists()  # nothing half-written


def test_header_lists_every_parameter_and_seed(tmp_path):
    p = chute_params(seed=12345, files=FILES, n_1=10, n_2=20, density_ratio=0.5)
    text = render_input("chute.in.j2", p, tmp_path / "in.chute")
    assert (tmp_path / "in.chute").read_text() == text
    head = text.split("\n# @log_file")[0]  # the header ends where the template's text begins
    header = [line for line in head.splitlines() if line.startswith("#   ")]
    keys = {line.split("=")[0].strip("# ").strip() for line in header}
    assert keys == set(p)
    assert text.splitlines()[1] == "# seed = 12345"
    # every file LAMMPS writes comes from the parameters
    body = "\n".join(line for line in text.splitlines() if not line.startswith("#"))
    for k in CHUTE_FILE_KEYS:
        assert FILES[k] in body


def test_seed_is_required():
    p = collision_params(log_file="l", trace_file="t", speed=1.0)
    del p["seed"]
    with pytest.raises(KeyError, match="seed"):
        render_string("collision.in.j2", p)


def test_unknown_choice_fails_rendering():
    p = chute_params(seed=1, files=FILES, n_1=10, n_2=10)
    p["pair_model"] = "walton-braun"
    with pytest.raises(jinja2.TemplateRuntimeError, match="pair_model"):
        render_string("chute.in.j2", p)


def test_too_large_timestep_is_rejected():
    # density case rho = 0.5: shortest contact is the light pair, t_c = 0.01581 (theory.md §8.1)
    with pytest.raises(ValueError, match="too large"):
        chute_params(seed=1, files=FILES, n_1=10, n_2=10, density_ratio=0.5, dt=1.0e-3)
    p = chute_params(seed=1, files=FILES, n_1=10, n_2=10, density_ratio=0.5, dt=1.0e-4)
    assert p["dt"] == 1.0e-4
    assert p["contact_time_min"] / p["dt"] == pytest.approx(158.1, abs=0.1)
    assert p["contact_pair_min"] == "2-2"


def test_stage_lengths_are_whole_output_blocks():
    p = chute_params(seed=1, files=FILES, n_1=10, n_2=10, t_production=7.3, dump_interval=0.7)
    for key in ("steps_settle", "steps_kick", "steps_flow", "steps_production", "restart_every"):
        assert p[key] % p["dump_every"] == 0
    assert p["dump_every"] % p["chunk_every"] == 0
    assert p["chunk_repeat"] * p["chunk_every"] == p["chunk_freq"]
    assert p["steps_production"] * p["dt"] >= 7.3
