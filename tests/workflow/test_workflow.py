"""End-to-end tests of the Snakemake workflow on the tiny config/test.yaml.

These run the real pipeline (MC → profiles → theory → figures → report) in a temporary working
directory, so they check the glue: schema validation, cross-field checks, the DAG, reruns and the
report. The physics of each step is tested in the package tests.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def snakemake(workdir: Path, config: Path, *args: str, check: bool = True):
    cmd = [
        *SNAKEMAKE,
        "-s",
        str(ROOT / "Snakefile"),
        "-d",
        str(workdir),
        "--configfile",
        str(config),
        "--replace-workflow-config",
        *args,
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    return proc


def write_config(path: Path, cfg: dict) -> Path:
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def test_config() -> dict:
    return yaml.safe_load((ROOT / "config" / "test.yaml").read_text())


@pytest.fixture(scope="module")
def finished_run(test_pipeline_run):
    """The whole tiny pipeline, run once per session (tests/workflow/conftest.py)."""
    return test_pipeline_run


def test_schema_rejects_a_typo(tmp_path, test_config):
    cfg = dict(test_config, mc={**test_config["mc"], "equilibration_sweep": 10})
    proc = snakemake(tmp_path, write_config(tmp_path / "c.yaml", cfg), "-n", check=False)
    assert proc.returncode != 0
    assert "equilibration_sweep" in proc.stdout + proc.stderr


def test_schema_rejects_out_of_bounds_value(tmp_path, test_config):
    cases = {**test_config["cases"]}
    cases["rho0.5_T1"] = {**cases["rho0.5_T1"], "temperature": -1.0}
    cfg = dict(test_config, cases=cases)
    proc = snakemake(tmp_path, write_config(tmp_path / "c.yaml", cfg), "-n", check=False)
    assert proc.returncode != 0
    assert "temperature" in proc.stdout + proc.stderr


def test_config_rejects_impossible_packing(tmp_path, test_config):
    # 120 spheres (volume 345 R1^3) in a 5 x 5 x 10 box (250 R1^3): nu = 1.4 > 0.64, although
    # every value is inside its schema bounds
    cfg = dict(test_config, mc={**test_config["mc"], "box_width": 5.0, "lid_height": 10.0})
    proc = snakemake(tmp_path, write_config(tmp_path / "c.yaml", cfg), "-n", check=False)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "impossible packing" in out and "lid_height" in out


@pytest.mark.parametrize(
    ("settings", "expected"),
    [
        ({"production_tim": 10.0}, "cases.edmd_rho0.5.settings has production_tim"),
        ({"restitution": 1.5}, "cases.edmd_rho0.5.settings.restitution"),
        ({"base_spacing": 0.5}, "cases.edmd_rho0.5.settings.base_spacing"),
        ({"initial_order": "upside"}, "cases.edmd_rho0.5.settings.initial_order"),
        ({"convergence": {"chunk": 0.0}}, "cases.edmd_rho0.5.settings.convergence.chunk"),
        ({"convergence": {"chnk": 10.0}}, "cases.edmd_rho0.5.settings.convergence"),
    ],
)
def test_config_rejects_bad_case_settings(tmp_path, test_config, settings, expected):
    # per-case overrides of the engine block are checked against that block's schema
    cases = {**test_config["cases"]}
    cases["edmd_rho0.5"] = {**cases["edmd_rho0.5"], "settings": settings}
    cfg = dict(test_config, cases=cases)
    proc = snakemake(tmp_path, write_config(tmp_path / "c.yaml", cfg), "-n", check=False)
    assert proc.returncode != 0
    assert expected in proc.stdout + proc.stderr


def test_config_rejects_unknown_case_in_figure(tmp_path, test_config):
    figs = {
        **test_config["figures"],
        "fig03": {**test_config["figures"]["fig03"], "cases": ["nope"]},
    }
    cfg = dict(test_config, figures=figs)
    proc = snakemake(tmp_path, write_config(tmp_path / "c.yaml", cfg), "-n", check=False)
    assert proc.returncode != 0
    assert "figures.fig03.cases" in proc.stdout + proc.stderr


def test_pipeline_outputs(finished_run, test_config):
    work, _ = finished_run
    out = work / test_config["results_dir"]
    for case in test_config["cases"]:
        prof = pd.read_csv(out / case / "profiles.csv")
        for col in ("z", "n1", "n2", "n1_se", "n2_se", "nu", "nu_se"):
            assert col in prof.columns
        meta = json.loads((out / case / "profiles.json").read_text())
        # the seed of the case travels into the profile sidecar
        assert meta["seed"] == test_config["cases"][case]["seed"]
        # particle conservation: the binned densities integrate to the particle numbers
        # (bins cover every particle centre: z_max = 40 R1 is far above the bed at T = 1)
        engine = test_config["cases"][case]["engine"]
        area = test_config[engine]["box_width"] ** 2
        dz = test_config["profiles"]["bin_width"]
        for i in (1, 2):
            total = prof[f"n{i}"].sum() * area * dz
            assert total == pytest.approx(test_config[engine][f"n{i}"], rel=1e-6)
        if engine == "edmd":  # chute profiles carry the flow and the granular temperature
            assert {"ux", "T", "T1", "T2"} <= set(prof.columns)
            assert (prof.loc[prof["count1"] + prof["count2"] > 100, "ux"] > 0).all()
        theory = pd.read_csv(out / case / "theory.csv")
        assert {"z", "n1", "n2", "nu", "ln_ratio"} <= set(theory.columns)
    for fig in [*test_config["figures"], *test_config["chute_theory"]]:
        assert (out / "figures" / f"{fig}.png").stat().st_size > 10_000
        assert not pd.read_csv(out / "figures" / f"{fig}.csv").empty


def test_chute_theory_figure_table(finished_run, test_config):
    """Equal sizes: the table reports B1 - B2 = 0.276 at nu -> 0 (docs/theory.md §10 item 1) and the
    no-pressure-diffusion ratio changes far less than the full one (pressure diffusion wins)."""
    work, _ = finished_run
    table = pd.read_csv(work / test_config["results_dir"] / "figures" / "fig08.csv")
    b = table[table["quantity"] == "B1 - B2 at nu = 1e-06"]["value"].iloc[0]
    assert b == pytest.approx(0.276044, rel=1e-4)
    change = table[(table["quantity"] == "change of ln(n1/n2)") & (table["z_to"] == 9.0)]
    by = dict(zip(change["variant"], change["value"], strict=True))
    assert by["full"] < by["no temperature diffusion"] < by["no pressure diffusion"] < 0


def test_equal_size_slope_within_error(finished_run, test_config):
    """Eq. 22: ln(n1/n2) has slope -(1 - rho)/T; the tiny run must agree within 3 of its SE."""
    work, _ = finished_run
    table = pd.read_csv(work / test_config["results_dir"] / "figures" / "fig04.csv")
    row = table[table["quantity"] == "slope of ln(n1/n2)"].iloc[0]
    assert row["eq22_slope"] == pytest.approx(-0.5)
    assert abs(row["dev_from_eq22_in_se"]) < 3.0


def test_edmd_chute_figures(finished_run, test_config):
    """Chute theory with the measured T(z): the temperature fit is reported, and for equal sizes
    the ln(n1/n2) slope is set by pressure diffusion (dropping it flattens the slope)."""
    work, _ = finished_run
    out = work / test_config["results_dir"]
    temp = pd.read_csv(out / "figures" / "fig06.csv")
    c0 = temp[temp["quantity"] == "T fit c0"]["value"].iloc[0]
    assert 0.05 < c0 < 1.0  # T of this chute is ~0.2 m1 g R1 (README)
    table = pd.read_csv(out / "figures" / "fig07.csv")
    row = table[table["quantity"] == "slope of ln(n1/n2)"].iloc[0]
    assert row["sim_slope"] < 0  # heavy particles low
    full, no_p = row["slope, theory full"], row["slope, theory no pressure diffusion"]
    assert full < 0 and abs(no_p) < 0.5 * abs(full)
    meta = json.loads((out / "edmd_rho0.5" / "theory.json").read_text())
    assert (
        meta["temperature_mode"] == "measured" and len(meta["temperature_fit"]["coefficients"]) == 3
    )


def test_convergence_is_recorded_drawn_and_judged(finished_run, test_config):
    """Every case records the gate's decision and series; every chute case gets a panel; the
    claims table gives each claim a computed verdict and marks refused runs."""
    work, _ = finished_run
    out = work / test_config["results_dir"]
    decisions = {}
    for case, c in test_config["cases"].items():
        meta = json.loads((out / case / "profiles.json").read_text())
        rep = meta["convergence"]
        decisions[case] = meta["converged"]
        assert meta["converged"] == (rep["reasons"] == [])
        series = pd.read_csv(out / case / "convergence.csv")
        assert {"t", "gap", "slope", "z_com"} <= set(series.columns)
        assert series["in_window"].sum() == meta["frames_used"]
        if c["engine"] != "mc":
            assert (out / "figures" / f"convergence_{case}.png").stat().st_size > 10_000
            assert rep["t_start"] == pytest.approx(meta["t_first_used"])
    claims = pd.read_csv(out / "claims.csv")
    assert claims["verdict"].notna().all() and len(claims) >= 8
    for row in claims.itertuples():
        refused = [c for c in str(row.cases).split(", ") if decisions.get(c) is False]
        assert row.verdict.startswith("not converged") == bool(refused), row
    html = (out / "claims.html").read_text()
    for case, ok in decisions.items():
        if not ok:
            assert case in html.split("All cases")[0]


def test_case_settings_reach_the_simulation(finished_run, test_config):
    """The lidded, kicked size mixture: its per-case settings override the edmd block in the run
    (recorded parameters), no particle passes the lid, and small particles sit higher."""
    work, _ = finished_run
    out = work / test_config["results_dir"]
    sim = json.loads((out / "edmd_R0.7" / "edmd" / "simulation.json").read_text())
    p = sim["parameters"]
    assert (p["lid_height"], p["base_spacing"], p["kick_angle"]) == (16.0, 1.25, 16.0)
    assert test_config["edmd"]["base_spacing"] == 1.5  # the block itself is unchanged
    other = json.loads((out / "edmd_rho0.5" / "edmd" / "simulation.json").read_text())
    assert other["parameters"]["lid_height"] is None
    assert other["parameters"]["base_spacing"] == 1.5
    prof = pd.read_csv(out / "edmd_R0.7" / "profiles.csv")
    occupied = prof[(prof["count1"] + prof["count2"]) > 0]
    assert occupied["z_hi"].max() <= 16.0 + 0.5  # nothing above the lid (one bin of slack)
    table = pd.read_csv(out / "figures" / "fig16.csv")
    row = table[table["quantity"] == "slope of ln(n1/n2)"].iloc[0]
    assert row["sim_slope"] + 2 * row["sim_slope_se"] < 0  # ln(n_large/n_small) falls with z


def test_sweep_cases_and_segregation_map(finished_run, test_config):
    """The generated cases run like hand-written ones (seed from the sweep, recorded with the
    point); the map states per case the simulated slope +- SE against the three theories:
    equal sizes and densities give no segregation, the isothermal no-T-diffusion theory is the
    full one, and without pressure diffusion nothing segregates."""
    work, _ = finished_run
    out = work / test_config["results_dir"]
    sweep = test_config["sweeps"]["mcR"]
    names = [f"mcR_R{r:g}" for r in sweep["grid"]["radius_ratio"]]
    for name, r in zip(names, sweep["grid"]["radius_ratio"], strict=True):
        meta = json.loads((out / name / "profiles.json").read_text())
        sim = json.loads((out / name / "mc" / "simulation.json").read_text())
        assert meta["sweep"] == {"name": "mcR", "point": {"radius_ratio": r}, "sweep_seed": 21}
        assert meta["seed"] == sim["seed"] == sim["parameters"]["seed"] != sweep["seed"]
        assert sim["parameters"]["radius_ratio"] == r
    table = pd.read_csv(out / "figures" / "map_R.csv").set_index("case")
    assert list(table.index) == ["R0.7_T1", *names]
    assert table["converged"].all()
    equal = table.loc["mcR_R1"]
    assert abs(equal["theory full"]) < 1e-9  # identical species
    assert abs(equal["sim_slope"]) < 3 * equal["sim_slope_se"]
    assert np.allclose(table["theory no temperature diffusion"], table["theory full"], rtol=1e-6)
    assert (table["theory no pressure diffusion"].abs() < 1e-9).all()
    assert (table["dev full in se"].abs() < 3).all()
    unequal = table.drop(index="mcR_R1")
    assert (unequal["sim_slope"] + 3 * unequal["sim_slope_se"] < 0).all()


def test_regime_map_classifies_and_measures_each_point(finished_run, test_config):
    """The tiny regime map: one row per point with its seed; the 30-degree free-surface bed runs
    away (u_x grows ~0.2 g per unit time, docs/theory.md); the 12-degree bed on the rough square
    base does not, and a steady point carries its measures."""
    work, _ = finished_run
    out = work / test_config["results_dir"]
    table = pd.read_csv(out / "figures" / "regime.csv").set_index("beta_deg")
    assert sorted(table.index) == [12.0, 30.0]
    assert table.loc[30.0, "regime"] == "runaway"
    assert table.loc[30.0, "dux_dt"] > 0.05
    assert table.loc[12.0, "regime"] != "runaway"
    assert table["seed"].nunique() == 2
    steady = table[table["regime"] == "steady"]
    assert steady["nu_lowest"].between(0.0, 0.74).all()
    assert steady["base_role"].isin(["source", "sink", "neutral"]).all()
    # the frames of a point are temporary; its record stays
    point = table.loc[30.0, "point"]
    assert (out / "regime" / point / "regime.json").exists()
    assert not (out / "regime" / point / "frames.dump").exists()


def test_nothing_to_do_after_a_run(finished_run):
    work, cfg = finished_run
    proc = snakemake(work, cfg, "-n")
    assert "Nothing to be done" in proc.stdout + proc.stderr


def _planned_jobs(proc) -> list[tuple[str, str]]:
    """(rule, wildcards) of each job a dry run would execute ("" for a rule without wildcards)."""
    text = proc.stdout + proc.stderr
    jobs = []
    for block in re.split(r"^(?=(?:local)?rule \w+:$)", text, flags=re.M):
        head = re.match(r"(?:local)?rule (\w+):$", block, flags=re.M)
        if head is None:
            continue
        wc = re.search(r"^\s+wildcards: (\S+)", block, flags=re.M)
        jobs.append((head.group(1), wc.group(1) if wc else ""))
    return jobs


def test_changing_one_case_reruns_only_that_case(finished_run, test_config, tmp_path):
    work, _ = finished_run
    cases = {**test_config["cases"]}
    cases["R0.7_T1"] = {**cases["R0.7_T1"], "seed": 99}
    cfg = write_config(tmp_path / "changed.yaml", dict(test_config, cases=cases))
    jobs = _planned_jobs(snakemake(work, cfg, "-n"))
    rules = {r for r, _ in jobs}
    assert {"simulate_mc", "bin_profiles", "solve_theory"} <= rules
    for rule, wc in jobs:
        if rule in ("simulate_mc", "bin_profiles", "solve_theory"):
            assert wc == "case=R0.7_T1", (rule, wc)
        elif rule in ("claims_table", "dataset", "all"):  # run-wide tables read every case
            assert wc == "", (rule, wc)
        else:  # only the figures that draw R0.7_T1
            assert wc in ("figure=fig14", "figure=map_R"), (rule, wc)


def test_forcing_one_rule_reruns_it_and_its_dependants(finished_run):
    work, cfg = finished_run
    target = "results_test/rho0.5_T1/profiles.csv"
    jobs = _planned_jobs(snakemake(work, cfg, "-n", target, "--force"))
    assert jobs == [("bin_profiles", "case=rho0.5_T1")]
    jobs = _planned_jobs(snakemake(work, cfg, "-n", "--forcerun", "bin_profiles"))
    assert "simulate_mc" not in {r for r, _ in jobs}
    assert {"bin_profiles", "solve_theory"} <= {r for r, _ in jobs}


def test_dataset_gathers_every_case(finished_run, test_config):
    """results/dataset/profiles.parquet loads as one table holding each case's profile values,
    theory curves and recorded seed, with a unit for every quantity."""
    import copy
    import importlib.util

    from granseg.dataset import load

    spec = importlib.util.spec_from_file_location(
        "granseg_config_checks_dataset", ROOT / "workflow" / "config_checks.py"
    )
    checks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(checks)
    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    cfg = copy.deepcopy(test_config)
    checks.expand_sweeps(cfg, schema)  # the hand-written cases and the sweeps' points
    work, _ = finished_run
    out = work / test_config["results_dir"]
    df = load(out / "dataset" / "profiles.parquet")
    assert set(df["case"]) == set(cfg["cases"])
    assert len(cfg["cases"]) > len(test_config["cases"])  # the test config carries a sweep
    for case, c in cfg["cases"].items():
        rows = df[df["case"] == case]
        assert set(rows["seed"]) == {c["seed"]} and set(rows["engine"]) == {c["engine"]}
        prof = pd.read_csv(out / case / "profiles.csv")
        n1 = rows[(rows["source"] == "simulation") & (rows["quantity"] == "n1")].sort_values("z")
        assert n1["value"].tolist() == prof["n1"].tolist()
        theory = pd.read_csv(out / case / "theory.csv")
        main = rows[(rows["source"] == "theory") & (rows["variant"] == rows["theory_main_variant"])]
        nu = main[main["quantity"] == "nu"].sort_values("z")
        assert nu["value"].tolist() == theory.loc[theory["nu"].notna(), "nu"].tolist()
        meta = json.loads((out / case / "profiles.json").read_text())
        assert set(rows["converged"]) == {meta["converged"]}
    assert set(df["quantity"]) <= set(df.attrs["quantities"])
    assert df["unit"].notna().all()


def test_report_builds(finished_run, test_config):
    work, cfg = finished_run
    snakemake(work, cfg, "--report", "report.html")
    html = (work / "report.html").read_text(errors="replace")
    assert len(html) > 100_000
    for fig in ("fig03", "fig04", "fig14"):
        assert fig in html
    # the front page is the one generated from the run: it opens with the verdict counts
    page = (work / test_config["results_dir"] / "front_page.rst").read_text()
    assert page.index("This run's verdicts") < page.index("**Pipeline.**")
    assert "verdicts" in html and "By regime" in html


def test_mc_resume_after_kill_in_workflow(tmp_path, test_config):
    """A simulate job killed mid-run leaves its checkpoint; the rerun resumes and finishes."""
    cfg_dict = dict(
        test_config,
        cases={"rho0.5_T1": test_config["cases"]["rho0.5_T1"]},
        figures={"fig03": test_config["figures"]["fig03"]},
        dynamics={**test_config["dynamics"], "cases": []},  # its chute case is not kept
    )
    cfg_dict["mc"] = {
        **cfg_dict["mc"],
        "checkpoint_interval": 200,
        "convergence": {"chunk": 5000, "min_time": 20300, "max_time": 20300, "max_wall_s": 600},
    }
    cfg = write_config(tmp_path / "c.yaml", cfg_dict)
    target = f"{cfg_dict['results_dir']}/rho0.5_T1/mc/frames.dump"
    cmd = [
        *SNAKEMAKE,
        "-s",
        str(ROOT / "Snakefile"),
        "-d",
        str(tmp_path),
        "--configfile",
        str(cfg),
        "--replace-workflow-config",
        "--cores",
        "1",
        target,
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    ckpt = tmp_path / cfg_dict["results_dir"] / "rho0.5_T1" / "mc" / "run" / "checkpoint.npz"
    import os
    import signal
    import time

    deadline = time.time() + 300
    while not ckpt.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.5)
    assert ckpt.exists(), "no checkpoint written before the kill"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (tmp_path / target).exists()
    shutil.rmtree(tmp_path / ".snakemake" / "locks", ignore_errors=True)
    snakemake(tmp_path, cfg, "--cores", "1", "--rerun-incomplete", target)
    meta = json.loads((tmp_path / target).with_name("simulation.json").read_text())
    assert (meta["details"]["resumed_from_sweep"] or 0) > 0
    assert meta["convergence"]["time"] == 20300


# ---------------------------------------------------------------- outputs unchanged
#: Profiles and theory tables of config/test.yaml from the commit named in its manifest
#: (tests/data/outputs_unchanged/README.md); a redesign must reproduce them.
REFERENCE = ROOT / "tests" / "data" / "outputs_unchanged"
#: Absolute and relative tolerance of every number.
TOLERANCE = 1e-12


def _reference_manifest() -> dict:
    return json.loads((REFERENCE / "manifest.json").read_text())


def assert_same_table(new_path: Path, ref_path: Path, tol: float = TOLERANCE) -> None:
    """The same columns in the same order, the same rows, every number within ``tol``
    (absolute or relative), NaN where the reference has NaN, text columns equal.

    A long table of theory variants may gain variants (e.g. the GHD ones, added after the
    reference): only the reference's variants are compared, and all of them must be there."""
    new, ref = pd.read_csv(new_path), pd.read_csv(ref_path)
    if "variant" in ref.columns and "variant" in new.columns:
        missing = set(ref["variant"]) - set(new["variant"])
        assert not missing, f"{new_path}: variants {sorted(missing)} are gone"
        new = new[new["variant"].isin(set(ref["variant"]))].reset_index(drop=True)
    assert list(new.columns) == list(ref.columns), f"{new_path}: columns differ"
    assert len(new) == len(ref), f"{new_path}: {len(new)} rows, reference {len(ref)}"
    for col in ref.columns:
        a, b = new[col], ref[col]
        if pd.api.types.is_numeric_dtype(b):
            assert pd.api.types.is_numeric_dtype(a), f"{new_path}: column {col} is not numeric"
            np.testing.assert_allclose(
                a.to_numpy(float),
                b.to_numpy(float),
                rtol=tol,
                atol=tol,
                equal_nan=True,
                err_msg=f"{new_path}: column {col}",
            )
        else:
            assert a.fillna("<NA>").astype(str).tolist() == b.fillna("<NA>").astype(str).tolist(), (
                f"{new_path}: column {col}"
            )


def _reference_files(case: str) -> list[str]:
    return [f for f in _reference_manifest()["files"] if f.split("/")[0] == case]


@pytest.mark.parametrize("case", sorted({f.split("/")[0] for f in _reference_manifest()["files"]}))
def test_outputs_unchanged(finished_run, test_config, case):
    """Profiles and theory CSVs of every reference case equal the stored ones within 1e-12.

    Only the cases (and the theory-only chute figures) of the reference are compared, so cases
    added to config/test.yaml later do not break it. A run whose wall-time budget ran out on a
    loaded machine stops at another simulated time; such a case is skipped, naming the times.
    """
    work, _ = finished_run
    out = work / test_config["results_dir"]
    known = {*test_config["cases"], "chute_theory"}
    if case not in known:
        pytest.skip(f"{case} is no longer in config/test.yaml")
    ref_run = _reference_manifest()["runs"].get(case)
    if ref_run is not None:  # a simulated case: the run must have stopped where the reference did
        sim = json.loads((out / case / ref_run["engine"] / "simulation.json").read_text())
        conv = sim["convergence"]
        if conv["reason"] == "max_wall_s" and conv["time"] != ref_run["time"]:
            pytest.skip(
                f"{case}: the wall-time budget ran out at t = {conv['time']}, the reference ran "
                f"to {ref_run['time']} ({ref_run['reason']}); rerun on a less loaded machine"
            )
        assert (sim["seed"], conv["time"], conv["reason"]) == (
            ref_run["seed"],
            ref_run["time"],
            ref_run["reason"],
        )
    for name in _reference_files(case):
        assert_same_table(out / name, REFERENCE / name)
