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
    # density case rho = 0.5: shortest contact is the light pair (m_eff = 1/4); without
    # limit_damping t_c = sqrt(pi^2 + ln^2 e) sqrt(m_eff/k) = 0.01581 (docs/theory.md §8.1), with it
    # the force pulse ends at the phase pi - 2 atan s: 0.01459 for the coefficient 0.6792
    with pytest.raises(ValueError, match="too large"):
        chute_params(seed=1, files=FILES, n_1=10, n_2=10, density_ratio=0.5, dt=1.0e-3)
    for limit, steps in ((False, 158.1), (True, 145.9)):
        p = chute_params(
            seed=1, files=FILES, n_1=10, n_2=10, density_ratio=0.5, dt=1.0e-4, limit_damping=limit
        )
        assert p["dt"] == 1.0e-4
        assert p["contact_time_min"] / p["dt"] == pytest.approx(steps, abs=0.1)
        assert p["contact_pair_min"] == "2-2"


def test_stage_lengths_are_whole_output_blocks():
    p = chute_params(seed=1, files=FILES, n_1=10, n_2=10, t_kick=7.3, dump_interval=0.7)
    for key in ("steps_settle", "steps_kick", "restart_every"):
        assert p[key] % p["dump_every"] == 0
    assert p["dump_every"] % p["chunk_every"] == 0
    assert p["chunk_repeat"] * p["chunk_every"] == p["chunk_freq"]
    assert p["steps_kick"] * p["dt"] >= 7.3


def test_contacts_never_pull_and_the_top_is_open():
    # limit_damping on the pair and on the floor, with the coefficient that realises e = 0.7
    # (0.6792, docs/theory.md §8.1); the z boundary shrink-wraps its top instead of losing atoms
    text = render_string("chute.in.j2", chute_params(seed=1, files=FILES, n_1=10, n_2=10))
    pair = [ln for ln in text.splitlines() if ln.startswith("pair_coeff")]
    walls = [ln for ln in text.splitlines() if "wall/gran" in ln and not ln.startswith("#")]
    assert pair and walls
    for line in pair + walls:
        assert "hooke 10000.0 0.67919" in line and "damping coeff_restitution limit_damping" in line
    boundary = [ln for ln in text.splitlines() if ln.startswith("boundary")]
    assert boundary == ["boundary        p p fm"]
    p = chute_params(seed=1, files=FILES, n_1=10, n_2=10, limit_damping=False)
    assert "limit_damping" not in render_string("chute.in.j2", p).split("pair_coeff", 1)[1]
    assert p["e_coeff"] == 0.7


@pytest.mark.parametrize(("order", "lower"), [("sorted", 1), ("reverse", 2)])
def test_initial_order_layers(order, lower):
    # each species in its own layer, heights in proportion to the numbers (30 + 10 spheres)
    p = chute_params(seed=1, files=FILES, n_1=30, n_2=10, initial_order=order)
    upper = 3 - lower
    assert p[f"fill_{lower}_zlo"] == p["fill_zlo"] and p[f"fill_{upper}_zhi"] == p["fill_zhi"]
    assert p[f"fill_{lower}_zhi"] == p[f"fill_{upper}_zlo"]
    n_lower = 30 if lower == 1 else 10
    frac = (p[f"fill_{lower}_zhi"] - p["fill_zlo"]) / (p["fill_zhi"] - p["fill_zlo"])
    assert frac == pytest.approx(n_lower / 40)
    text = render_string("chute.in.j2", p)
    assert f"create_atoms    {lower} random" in text.split(f"fill_{lower} overlap")[0]
    mixed = render_string("chute.in.j2", chute_params(seed=1, files=FILES, n_1=30, n_2=10))
    assert "region          fill_1" not in mixed


def test_initial_order_is_validated():
    with pytest.raises(ValueError, match="initial_order"):
        chute_params(seed=1, files=FILES, n_1=3, n_2=3, initial_order="layered")
    with pytest.raises(ValueError, match="initial_order"):
        chute_params(
            seed=1, files=FILES, n_1=3, n_2=3, initial_order="sorted", fill_method="lattice"
        )
