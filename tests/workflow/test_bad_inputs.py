"""Bad configuration values are refused at start-up, naming the field (workflow/config_checks.py).

Each row of ``BAD_INPUTS`` is one edit of config/test.yaml and the text its message must contain;
the in-process test runs the same checks the Snakefile runs (schema with defaults, then the
cross-field checks), the dry-run tests check that the message is the first line Snakemake prints.
``python tests/workflow/test_bad_inputs.py`` prints the table of first lines (README).
"""

from __future__ import annotations

import copy
import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
SCHEMA_PATH = ROOT / "workflow" / "schemas" / "config.schema.yaml"
SCHEMA = yaml.safe_load(SCHEMA_PATH.read_text())
BASE = yaml.safe_load((ROOT / "config" / "test.yaml").read_text())
NAN, INF = math.nan, math.inf

_spec = importlib.util.spec_from_file_location(
    "granseg_config_checks", ROOT / "workflow" / "config_checks.py"
)
checks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(checks)

E = "edmd_rho0.5"
M = "rho0.5_T1"
# (id, edits as (key path, value), text the first line must contain)
BAD_INPUTS = [
    ("beta nan", [(("cases", E, "beta_deg"), NAN)], f"cases.{E}.beta_deg = nan is not a finite"),
    (
        "temperature nan",
        [(("cases", M, "temperature"), NAN)],
        f"cases.{M}.temperature = nan is not a finite",
    ),
    ("theory z0 nan", [(("theory", "z0"), NAN)], "theory.z0 = nan is not a finite"),
    (
        "production_time inf",
        [(("edmd", "production_time"), INF)],
        "edmd.production_time = inf is not a finite",
    ),
    (
        "MC packing 0.545",
        [(("mc", "box_width"), 8.0), (("mc", "lid_height"), 14.4)],
        f"cases.{M} (the `mc:` block with the case's values): with mc.n1/mc.n2/box_width/"
        "mc.lid_height: the particles would fill the box "
        "to a mean volume fraction 0.545, above the Monte Carlo limit 0.5",
    ),
    (
        "EDMD lid below the lattice",
        [(("cases", E, "settings"), {"lid_height": 3.0})],
        f"cases.{E} (the `edmd:` block with the case's values): the initial lattice reaches",
    ),
    (
        "chute_theory z_min > z_max",
        [(("chute_theory", "fig08", "z_min"), 13.0)],
        "chute_theory.fig08.z_min = 13.0 R1 is not below chute_theory.fig08.z_max",
    ),
    (
        "temperature figure of an MC case",
        [(("figures", "fig06", "cases"), [M])],
        f"figures.fig06 is a temperature figure of case '{M}', whose engine mc",
    ),
    ("n2: 0", [(("mc", "n2"), 0)], f"cases.{M}: n2 = 0 (from mc.n2)"),
    ("z0: -3", [(("cases", M, "z0"), -3.0)], f"cases.{M}.z0 = -3.0 R1 (case {M}) lies outside"),
    (
        "chute_theory beta 120",
        [(("chute_theory", "fig08", "beta_deg"), 120.0)],
        "chute_theory.fig08.beta_deg: 120.0 is greater than or equal to the maximum of 90.0",
    ),
    (
        "chute_theory beta -25",
        [(("chute_theory", "fig08", "beta_deg"), -25.0)],
        "chute_theory.fig08.beta_deg: -25.0 is less than the minimum of 0.0",
    ),
    (
        "typo",
        [(("mc", "equilibration_sweep"), 10)],
        "config: mc: Additional properties are not allowed ('equilibration_sweep'",
    ),
    (
        "radius_ratio 1.7",
        [(("cases", "R0.7_T1", "radius_ratio"), 1.7)],
        "config: cases.R0.7_T1.radius_ratio: 1.7 is greater than the maximum of 1.0",
    ),
    (
        "string for a number",
        [(("mc", "lid_height"), "tall")],
        "config: mc.lid_height: 'tall' is not of type 'number'",
    ),
    (
        "unknown case in a figure",
        [(("figures", "fig03", "cases"), ["nope"])],
        "figures.fig03.cases names 'nope', which is not under `cases:`",
    ),
    (
        "unknown settings key",
        [(("cases", E, "settings"), {"production_tim": 10.0})],
        f"cases.{E}.settings has production_tim",
    ),
    (
        "settings out of bounds",
        [(("cases", E, "settings"), {"restitution": 1.5})],
        f"cases.{E}.settings.restitution: 1.5 is greater than the maximum of 1.0",
    ),
    (
        "chute case without beta",
        [(("cases", E, "beta_deg"), None)],
        f"cases.{E} uses the chute engine edmd but sets no beta_deg",
    ),
    (
        "theory_temperature on MC",
        [(("cases", M, "theory_temperature"), "effective_constant")],
        f"cases.{M}.theory_temperature applies to chute engines only",
    ),
    ("n1 on an MC case", [(("cases", M, "n1"), 10)], f"cases.{M}.n1 is not used by the mc engine"),
    (
        "box_width on a chute case",
        [(("cases", E, "box_width"), 10.0)],
        f"cases.{E}.box_width is not used by the edmd engine; set edmd.box_width or "
        f"cases.{E}.settings.box_width",
    ),
    (
        "temperature on a chute case",
        [(("cases", E, "temperature"), 2.0)],
        f"cases.{E}.temperature is not used by the edmd engine; its case fields are radius_ratio",
    ),
    (
        "number_density of two cases",
        [(("figures", "fig03", "cases"), [M, "R0.7_T1"])],
        "figures.fig03.cases lists 2 cases; a number_density figure draws exactly one",
    ),
    (
        "MC lattice above the lid",
        [(("mc", "box_width"), 4.5), (("mc", "lid_height"), 50.0)],
        "the initial lattice reaches z = 60.000 R1, above lid_height = 50.0 R1",
    ),
    (
        "frame_interval > production",
        [(("mc", "frame_interval"), 2000)],
        "frame_interval (2000) must not exceed production_sweeps (1500)",
    ),
    (
        "kick_time > equilibration",
        [(("cases", "edmd_R0.7", "settings", "kick_time"), 400.0)],
        "kick_time must not exceed equilibration_time",
    ),
    ("z0 above z_max", [(("theory", "z0"), 45.0)], "theory.z0 = 45.0 R1 (case"),
    (
        "agreement_height above z_max",
        [(("theory", "agreement_height"), 50.0)],
        "theory.agreement_height = 50.0 R1 (case",
    ),
    (
        "T(z) not positive",
        [(("chute_theory", "fig08", "temperature_coefficients"), [0.5, -0.1])],
        "chute_theory.fig08.temperature_coefficients = [0.5, -0.1] give T =",
    ),
    (
        "nu0 beyond close packing",
        [(("chute_theory", "fig08", "nu0"), 0.7)],
        "chute_theory.fig08.nu0: 0.7 is greater than or equal to the maximum of 0.64",
    ),
    ("edmd n2 0 per case", [(("cases", E, "n2"), 0)], f"cases.{E}: n2 = 0 (from cases.{E}.n2)"),
    (
        "figure name clash",
        [(("figures", "fig08"), {"kind": "number_ratio", "paper_figure": 8, "cases": [M]})],
        "fig08 named under both `figures:` and `chute_theory:`",
    ),
    (
        "bad results_dir",
        [(("results_dir",), "out put")],
        "config: results_dir: 'out put' does not match",
    ),
    (
        "nan in a list",
        [(("chute_theory", "fig08", "temperature_coefficients"), [0.5, NAN])],
        "chute_theory.fig08.temperature_coefficients[1] = nan is not a finite",
    ),
    # resources and budgets (issue 18 item 8): the rows of FIRST_LINES give the whole first line
    ("bin_width 1e-9", [(("profiles", "bin_width"), 1e-9)], "config: profiles.bin_width = 1e-09"),
    (
        "mc max_time below min_time",
        [(("mc", "convergence", "max_time"), 1000)],
        "config: mc.convergence.max_time = 1000 is below mc.convergence.min_time = 1800",
    ),
    (
        "edmd max_time below min_time",
        [(("edmd", "convergence", "max_time"), 500.0)],
        "config: edmd.convergence.max_time = 500 is below edmd.convergence.min_time = 700",
    ),
    (
        "dem max_time below min_time",
        [
            (
                ("dem", "convergence"),
                {"chunk": 100.0, "min_time": 600.0, "max_time": 300.0, "max_wall_s": 60},
            )
        ],
        "config: dem.convergence.max_time = 300 is below dem.convergence.min_time = 600",
    ),
    (
        "case max_time below min_time",
        [(("cases", "edmd_R0.7", "settings", "convergence"), {"max_time": 500.0})],
        "config: cases.edmd_R0.7.settings.convergence.max_time = 500 is below "
        "edmd.convergence.min_time = 700",
    ),
    (
        "case min_time above max_time",
        [(("cases", "edmd_R0.7", "settings", "convergence"), {"min_time": 900.0})],
        "config: cases.edmd_R0.7.settings.convergence.min_time = 900 is above "
        "edmd.convergence.max_time = 700",
    ),
    (
        "max_time below chunk",
        [(("edmd", "convergence", "chunk"), 800.0), (("edmd", "convergence", "min_time"), 0.0)],
        "config: edmd.convergence.max_time = 700 is below edmd.convergence.chunk = 800",
    ),
    (
        "frames beyond memory",
        [(("edmd", "frame_interval"), 1e-5)],
        f"config: cases.{E}: its frames would need 2503.4 GiB in memory",
    ),
    (
        "case frames beyond memory",
        [(("cases", "edmd_R0.7", "settings", "frame_interval"), 1e-5)],
        "config: cases.edmd_R0.7: its frames would need 2503.4 GiB in memory",
    ),
    # closures are checked against theory.closures.CLOSURES (the schema lists none): GHD has
    # no kernel code, so neither the transient solver nor a theory-only chute figure takes it
    (
        "dynamics closure ghd",
        [(("dynamics", "closure"), "ghd")],
        "config: dynamics.closure: closure must be one of (",
    ),
    (
        "chute_theory closure unknown",
        [(("chute_theory", "fig08", "closure"), "jenkins")],
        "config: chute_theory.fig08.closure: closure must be one of (",
    ),
]

_BUDGET = "the run would stop at its time budget before the time it must reach"
#: the whole first line of the error of some rows of BAD_INPUTS (README table)
FIRST_LINES = {
    "bin_width 1e-9": "config: profiles.bin_width = 1e-09 R1 gives 40000000000 bins up to "
    "profiles.z_max = 40 R1, more than the 100000 the binning allows; raise profiles.bin_width "
    "(to at least 0.0004 R1) or lower profiles.z_max",
    "edmd max_time below min_time": "config: edmd.convergence.max_time = 500 is below "
    f"edmd.convergence.min_time = 700: {_BUDGET}; raise edmd.convergence.max_time to at least "
    "700 or lower edmd.convergence.min_time",
    "case max_time below min_time": "config: cases.edmd_R0.7.settings.convergence.max_time = "
    f"500 is below edmd.convergence.min_time = 700: {_BUDGET}; raise "
    "cases.edmd_R0.7.settings.convergence.max_time to at least 700 or lower "
    "edmd.convergence.min_time",
    "case min_time above max_time": "config: cases.edmd_R0.7.settings.convergence.min_time = "
    f"900 is above edmd.convergence.max_time = 700: {_BUDGET}; lower "
    "cases.edmd_R0.7.settings.convergence.min_time to at most 700 or set a max_time of at "
    "least 900 beside it",
    "case frames beyond memory": "config: cases.edmd_R0.7: its frames would need 2503.4 GiB in "
    "memory (70000001 frames = edmd.convergence.max_time 700 / "
    "cases.edmd_R0.7.settings.frame_interval 1e-05, x 600 particles x 8 float64), more than "
    "the 8 GiB limit; raise cases.edmd_R0.7.settings.frame_interval, lower "
    "edmd.convergence.max_time or the number of particles",
}
_ROW = {r[0]: r for r in BAD_INPUTS}


def base_config() -> dict:
    return copy.deepcopy(BASE)


def edited(cfg: dict, edits) -> dict:
    cfg = copy.deepcopy(cfg)
    for path, value in edits:
        node = cfg
        for key in path[:-1]:
            node = node.setdefault(key, {})
        node[path[-1]] = value
    return cfg


def validate(cfg: dict) -> None:
    """What the Snakefile does at start-up: schema (field named), sweeps expanded into cases,
    defaults, cross-field checks."""
    checks.check_schema(cfg, SCHEMA)
    checks.expand_sweeps(cfg, SCHEMA)
    checks.fill_defaults(cfg, SCHEMA)
    checks.check_config(cfg, SCHEMA)


def test_defaults_are_those_snakemake_would_fill():
    from snakemake.utils import validate as snakemake_validate

    ours, theirs = copy.deepcopy(BASE), copy.deepcopy(BASE)
    checks.fill_defaults(ours, SCHEMA)
    snakemake_validate(theirs, str(SCHEMA_PATH))
    assert ours == theirs and ours["edmd"]["lid_height"] is None and ours["chute_theory"]


def test_the_test_config_passes():
    validate(base_config())


@pytest.mark.parametrize(
    ("edits", "expected"), [r[1:] for r in BAD_INPUTS], ids=[r[0] for r in BAD_INPUTS]
)
def test_bad_input_is_refused_with_its_field(edits, expected):
    with pytest.raises(checks.ConfigError) as info:
        validate(edited(base_config(), edits))
    message = str(info.value)
    assert message.startswith("config: ")
    assert expected in message


@pytest.mark.parametrize("name", sorted(FIRST_LINES))
def test_first_line_names_the_field_and_the_fix(name):
    with pytest.raises(checks.ConfigError) as info:
        validate(edited(base_config(), _ROW[name][1]))
    assert str(info.value).splitlines()[0] == FIRST_LINES[name]


def _closure_fields(node, path=""):
    """Every ``closure`` property of the schema, by its path."""
    if isinstance(node, dict):
        for key, value in node.items():
            where = f"{path}.{key}" if path else key
            if key == "closure" and isinstance(value, dict) and "type" in value:
                yield where, value
            else:
                yield from _closure_fields(value, where)


def test_closures_come_from_their_table():
    # the schema lists no closure names (a new closure would have to be added there too): the
    # start-up check accepts exactly the kernel closures of theory.closures.CLOSURES
    from theory import closures

    fields = dict(_closure_fields(SCHEMA))
    assert len(fields) == 2, sorted(fields)
    for where, field in fields.items():
        assert "enum" not in field and field["default"] in closures.kernel_closures(), where
    for closure in closures.kernel_closures():
        validate(
            edited(
                base_config(),
                [
                    (("dynamics", "closure"), closure),
                    (("chute_theory", "fig08", "closure"), closure),
                ],
            )
        )


def test_resource_limits_leave_the_shipped_configs():
    # the defaults and the test configuration stay far below the limits they enforce
    cfg = base_config()
    checks.fill_defaults(cfg, SCHEMA)
    profiles = cfg["profiles"]
    assert profiles["z_max"] / profiles["bin_width"] < checks.MAX_PROFILE_BINS / 100
    for name, case in cfg["cases"].items():
        run = checks.run_settings(cfg, name)
        key = checks.engine_spec(case["engine"]).frame_interval_key
        frames = run["convergence"]["max_time"] / run[key] + 1
        need = frames * (run["n1"] + run["n2"]) * checks.FLOATS_PER_PARTICLE * 8
        assert need < checks.MAX_FRAMES_BYTES / 100, name


def snakemake_first_line(workdir: Path, cfg: dict, *args: str) -> tuple[int, str, str]:
    path = workdir / "config.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            "-s",
            str(ROOT / "Snakefile"),
            "-d",
            str(workdir),
            "--configfile",
            str(path),
            "-n",
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    out = (proc.stderr + proc.stdout).strip()
    return proc.returncode, out.splitlines()[0] if out else "", out


@pytest.mark.parametrize(
    "row",
    [BAD_INPUTS[0], BAD_INPUTS[5], BAD_INPUTS[13], _ROW["bin_width 1e-9"]],
    ids=lambda r: r[0],
)
def test_first_line_of_the_dry_run_is_the_message(tmp_path, row):
    _, edits, expected = row
    rc, first, _ = snakemake_first_line(tmp_path, edited(base_config(), edits))
    assert rc != 0
    assert first.startswith("config: ") and expected in first


def test_configfile_stands_alone(tmp_path):
    # --configfile config/test.yaml without --replace-workflow-config: the test's own jobs (the
    # same plan as with --replace-workflow-config), not an overlay of config/config.yaml (which
    # would plan its six DEM runs too)
    rc, _, out = snakemake_first_line(tmp_path, base_config())
    assert rc == 0, out
    counts = [line.split() for line in out.splitlines() if line.startswith("total")]
    rc, _, alone = snakemake_first_line(tmp_path, base_config(), "--replace-workflow-config")
    assert rc == 0, alone
    expected = [line.split() for line in alone.splitlines() if line.startswith("total")]
    assert counts and expected and int(counts[0][1]) == int(expected[0][1])
    assert "simulate_dem" not in out


def test_extends_overlays_its_base(tmp_path):
    # a config that names a base under `extends:` gets the base's cases and its own values
    cfg = {
        "extends": "config/test.yaml",
        "results_dir": "results_x",
        "mc": {"production_sweeps": 3000},
    }
    rc, _, out = snakemake_first_line(tmp_path, cfg, "--printshellcmds")
    assert rc == 0, out
    counts = [line.split() for line in out.splitlines() if line.startswith("total")]
    rc, _, base = snakemake_first_line(tmp_path, base_config(), "--replace-workflow-config")
    expected = [line.split() for line in base.splitlines() if line.startswith("total")]
    assert int(counts[0][1]) == int(expected[0][1])
    assert "results_x/rho0.5_T1/mc/frames.dump" in out


if __name__ == "__main__":  # the README table: each bad input and the first line a user sees
    import tempfile

    print("| input | first line of `snakemake -n` |\n|---|---|")
    for name, edits, _ in BAD_INPUTS:
        with tempfile.TemporaryDirectory() as tmp:
            _, first, _ = snakemake_first_line(Path(tmp), edited(base_config(), edits))
        print(f"| {name} | `{first}` |")
