"""Rendering: StrictUndefined, the parameter header, atomic writes, parameter checks."""

import inspect
import json
from pathlib import Path

import jinja2
import pytest
import yaml

from lammps_inputs import contact
from lammps_inputs.cases import CHUTE_FILE_KEYS, chute_params, collision_params
from lammps_inputs.engine import RUN_LENGTH_KEYS, DEMEngine
from lammps_inputs.render import _ENV, render_input, render_string

ROOT = Path(__file__).resolve().parents[2]

FILES = {k: f"{k}.out" for k in CHUTE_FILE_KEYS}


def test_missing_parameter_is_an_error(tmp_path):
    p = chute_params(seed=3, files=FILES, n1=10, n2=10)
    del p["beta_deg"]
    out = tmp_path / "in.chute"
    with pytest.raises(jinja2.exceptions.UndefinedError, match="beta_deg"):
        render_input("chute.in.j2", p, out)
    assert not out.exists()  # nothing half-written


def test_header_lists_every_parameter_and_seed(tmp_path):
    p = chute_params(seed=12345, files=FILES, n1=10, n2=20, density_ratio=0.5)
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


def test_unknown_model_fails_rendering():
    # the template refuses a model it has no commands for, in the pair style and in the wall
    p = chute_params(seed=1, files=FILES, n1=10, n2=10)
    p["model"] = "walton-braun"
    with pytest.raises(jinja2.TemplateRuntimeError, match=r"model \(dem\.model\).*walton-braun"):
        render_string("chute.in.j2", p)
    wall = _ENV.from_string(
        '{% from "_contact.j2" import wall_commands with context %}{{ wall_commands("w", "all") }}'
    )
    with pytest.raises(jinja2.TemplateRuntimeError, match=r"model \(dem\.model\).*walton-braun"):
        wall.render(p)
    p["model"] = "hertz"  # the known models render the wall (no fallback branch is taken)
    assert "wall/gran hertz/history" in wall.render({**p, "gamma_n": 1.0, "gamma_t": 0.0})


@pytest.mark.parametrize("model", ["walton-braun", "Hooke", ""])
def test_unknown_model_is_refused_in_python(model, tmp_path):
    # every Python layer names the config field; none falls back to Hooke or Hertz
    with pytest.raises(ValueError, match=r"model \(dem\.model\)"):
        chute_params(seed=1, files=FILES, n1=10, n2=10, model=model, v_ref=1.0)
    with pytest.raises(ValueError, match=r"model \(dem\.model\)"):
        collision_params(log_file="l", trace_file="t", speed=1.0, model=model, gamma_n=1.0)
    with pytest.raises(ValueError, match=r"model \(dem\.model\)"):
        contact.pair_table(
            model, k_n=1e4, e=0.7, diameters=(1, 1, 1), masses=(1, 1, 1), gamma_n=1.0
        )
    with pytest.raises(ValueError, match=r"model \(dem\.model\)"):
        DEMEngine({**_reference_settings()["dem_rho0.5"], "model": model, "v_ref": 1.0}, tmp_path)


def test_config_names_reach_the_template():
    # one vocabulary: the dem block's names are chute_params' arguments and the template's
    # parameters (the derived values, e.g. diameter_2 and dt, come on top)
    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    block = set(schema["properties"]["dem"]["properties"]) - set(RUN_LENGTH_KEYS)
    case_keys = {"n1", "n2", "radius_ratio", "density_ratio", "beta_deg", "seed"}
    params = inspect.signature(chute_params).parameters
    assert block | case_keys <= set(params)
    p = chute_params(seed=1, files=FILES, n1=10, n2=10, base_diameter=0.5)
    for key in ("n1", "n2", "radius_ratio", "density_ratio", "beta_deg", "base_diameter", "model"):
        assert key in p
    assert p["base_diameter"] == 0.5


# tests/data/lammps_inputs: chute.in.j2 rendered for every dem case of the default settings
# (config/config.yaml, config/full.yaml) and
# four variants (Hertz, no limit_damping, sorted and reverse starts) before the template took
# the config's parameter names (see its README). The names of the header changed, nothing else.
_DATA = ROOT / "tests" / "data" / "lammps_inputs"
_OLD_NAMES = {
    "n_1": "n1",
    "n_2": "n2",
    "size_ratio": "radius_ratio",
    "chute_angle": "beta_deg",
    "diameter_base": "base_diameter",
    "pair_model": "model",
    "steps_per_contact_min": "steps_per_contact",
}


def _reference_settings() -> dict:
    return json.loads((_DATA / "settings.json").read_text())


def _split_header(text: str) -> tuple[list[str], dict[str, str], str]:
    """(first two header lines, {parameter: value} of the header, the rest of the input)."""
    lines = text.splitlines(keepends=True)
    assert lines[2] == "# parameters:\n"
    params, i = {}, 3
    while lines[i].startswith("#   "):
        key, value = lines[i][4:].split(" = ", 1)
        params[key.strip()] = value
        i += 1
    return lines[:2], params, "".join(lines[i:])


@pytest.mark.parametrize("case", sorted(_reference_settings()))
def test_rendered_chute_input_is_unchanged(case, tmp_path):
    """The commands LAMMPS runs are byte-identical to the stored rendering, and the header lists
    the same values under the config's names."""
    engine = DEMEngine(_reference_settings()[case], tmp_path / "run")
    new = render_string("chute.in.j2", engine.params)
    old = (_DATA / f"{case}.in").read_text()
    head_new, params_new, body_new = _split_header(new)
    head_old, params_old, body_old = _split_header(old)
    assert body_new == body_old
    assert head_new == head_old
    assert params_new == {_OLD_NAMES.get(k, k): v for k, v in params_old.items()}


def test_too_large_timestep_is_rejected():
    # density case rho = 0.5: shortest contact is the light pair (m_eff = 1/4); without
    # limit_damping t_c = sqrt(pi^2 + ln^2 e) sqrt(m_eff/k) = 0.01581 (docs/theory.md §8.1), with it
    # the force pulse ends at the phase pi - 2 atan s: 0.01459 for the coefficient 0.6792
    with pytest.raises(ValueError, match="too large"):
        chute_params(seed=1, files=FILES, n1=10, n2=10, density_ratio=0.5, dt=1.0e-3)
    for limit, steps in ((False, 158.1), (True, 145.9)):
        p = chute_params(
            seed=1, files=FILES, n1=10, n2=10, density_ratio=0.5, dt=1.0e-4, limit_damping=limit
        )
        assert p["dt"] == 1.0e-4
        assert p["contact_time_min"] / p["dt"] == pytest.approx(steps, abs=0.1)
        assert p["contact_pair_min"] == "2-2"


def test_stage_lengths_are_whole_output_blocks():
    p = chute_params(seed=1, files=FILES, n1=10, n2=10, t_kick=7.3, dump_interval=0.7)
    for key in ("steps_settle", "steps_kick", "restart_every"):
        assert p[key] % p["dump_every"] == 0
    assert p["dump_every"] % p["chunk_every"] == 0
    assert p["chunk_repeat"] * p["chunk_every"] == p["chunk_freq"]
    assert p["steps_kick"] * p["dt"] >= 7.3


def test_contacts_never_pull_and_the_top_is_open():
    # limit_damping on the pair and on the floor, with the coefficient that realises e = 0.7
    # (0.6792, docs/theory.md §8.1); the z boundary shrink-wraps its top instead of losing atoms
    text = render_string("chute.in.j2", chute_params(seed=1, files=FILES, n1=10, n2=10))
    pair = [ln for ln in text.splitlines() if ln.startswith("pair_coeff")]
    walls = [ln for ln in text.splitlines() if "wall/gran" in ln and not ln.startswith("#")]
    assert pair and walls
    for line in pair + walls:
        assert "hooke 10000.0 0.67919" in line and "damping coeff_restitution limit_damping" in line
    boundary = [ln for ln in text.splitlines() if ln.startswith("boundary")]
    assert boundary == ["boundary        p p fm"]
    p = chute_params(seed=1, files=FILES, n1=10, n2=10, limit_damping=False)
    assert "limit_damping" not in render_string("chute.in.j2", p).split("pair_coeff", 1)[1]
    assert p["e_coeff"] == 0.7


@pytest.mark.parametrize(("order", "lower"), [("sorted", 1), ("reverse", 2)])
def test_initial_order_layers(order, lower):
    # each species in its own layer, heights in proportion to the numbers (30 + 10 spheres)
    p = chute_params(seed=1, files=FILES, n1=30, n2=10, initial_order=order)
    upper = 3 - lower
    assert p[f"fill_{lower}_zlo"] == p["fill_zlo"] and p[f"fill_{upper}_zhi"] == p["fill_zhi"]
    assert p[f"fill_{lower}_zhi"] == p[f"fill_{upper}_zlo"]
    n_lower = 30 if lower == 1 else 10
    frac = (p[f"fill_{lower}_zhi"] - p["fill_zlo"]) / (p["fill_zhi"] - p["fill_zlo"])
    assert frac == pytest.approx(n_lower / 40)
    text = render_string("chute.in.j2", p)
    assert f"create_atoms    {lower} random" in text.split(f"fill_{lower} overlap")[0]
    mixed = render_string("chute.in.j2", chute_params(seed=1, files=FILES, n1=30, n2=10))
    assert "region          fill_1" not in mixed


def test_initial_order_is_validated():
    with pytest.raises(ValueError, match="initial_order"):
        chute_params(seed=1, files=FILES, n1=3, n2=3, initial_order="layered")
    with pytest.raises(ValueError, match="initial_order"):
        chute_params(seed=1, files=FILES, n1=3, n2=3, initial_order="sorted", fill_method="lattice")
