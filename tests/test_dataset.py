"""granseg.dataset: the run's profiles as one table, built from synthetic case outputs."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

from analysis.observables.profiles import PROFILE_COLUMNS
from granseg.dataset import COLUMNS, QUANTITIES, DatasetError, build, load, sidecar_path, write

RNG = np.random.default_rng(5)


def _profile(chute: bool) -> pd.DataFrame:
    z_lo = np.arange(0.0, 5.0, 0.5)
    t = pd.DataFrame({"z": z_lo + 0.25, "z_lo": z_lo, "z_hi": z_lo + 0.5})
    for q in ["n1", "n2", "nu"] + (["ux", "T"] if chute else []):
        t[q] = RNG.uniform(0.01, 0.1, len(t))
        t[f"{q}_se"] = RNG.uniform(0.001, 0.002, len(t))
    t["count1"] = RNG.integers(0, 50, len(t))
    t["count2"] = RNG.integers(0, 50, len(t))
    t["ln_ratio"] = np.log(t["n1"] / t["n2"])
    t.loc[0, "ln_ratio"] = np.nan  # an empty bin: no row for it
    t["ln_ratio_se"] = 0.1
    return t


def _theory(z: np.ndarray) -> pd.DataFrame:
    t = pd.DataFrame({"z": z, "n1": np.exp(-z), "n2": np.exp(-0.5 * z), "nu": 0.3 * np.exp(-z)})
    t["ln_ratio"] = np.log(t["n1"] / t["n2"])
    return t


def _case(root, name: str, engine: str, seed: int) -> dict[str, str]:
    d = root / name
    (d / engine).mkdir(parents=True)
    chute = engine != "mc"
    _profile(chute).to_csv(d / "profiles.csv", index=False)
    files = {
        "profiles": d / "profiles.csv",
        "profiles_meta": d / "profiles.json",
        "theory": d / "theory.csv",
        "theory_meta": d / "theory.json",
        "simulation": d / engine / "simulation.json",
    }
    z = np.linspace(1.0, 5.0, 9)
    main = _theory(z)
    if chute:
        variants = pd.concat(
            [main.assign(variant="full"), _theory(z).assign(variant="no pressure diffusion")]
        )
        variants[["variant", *main.columns]].to_csv(d / "theory_variants.csv", index=False)
        files["theory_variants"] = d / "theory_variants.csv"
    main.assign(ln_ratio_eq21=-0.5 * z).to_csv(d / "theory.csv", index=False)
    summary = {"case": name, "engine": engine, "label": name, "radius_ratio": 0.7}
    summary |= {"density_ratio": 1.0, "temperature": 1.0, "beta_deg": None if not chute else 24.0}
    pmeta = summary | {"seed": seed, "converged": not chute, "frames_used": 40}
    pmeta |= {"t_first_used": 10.0, "t_last_used": 50.0, "versions": {"git": "abc1234"}}
    (d / "profiles.json").write_text(json.dumps(pmeta))
    (d / "theory.json").write_text(json.dumps({"model": f"{engine} model"}))
    sim = {"engine": engine, "seed": seed, "parameters": {"n1": 60, "n2": 40, "e": 0.9}}
    sim |= {"time": 50.0, "time_unit": "t", "convergence": {"reason": "max_time"}}
    sim |= {"versions": {"granseg": "0.1.0", "python": "3.11", "numpy": "2.4"}}
    (files["simulation"]).write_text(json.dumps(sim))
    return {k: str(v) for k, v in files.items()}


@pytest.fixture
def cases(tmp_path):
    return {
        "box": _case(tmp_path, "box", "mc", 7),
        "chute": _case(tmp_path, "chute", "edmd", 9),
    }


def test_round_trip_values_dtypes_and_units(cases, tmp_path):
    table = build(cases)
    path = tmp_path / "dataset" / "profiles.parquet"
    path.parent.mkdir()
    side = write(table, path)
    assert side == sidecar_path(path) == path.with_suffix(".json")
    back = load(path)
    pd.testing.assert_frame_equal(back, table, check_exact=True)
    assert {c: str(back[c].dtype) for c in back} == {
        c: str(pd.Series(dtype=d).dtype) for c, (_, _, d) in COLUMNS.items()
    }
    # every finite profile value comes back once, with its standard error, at its bin
    prof = pd.read_csv(cases["chute"]["profiles"])
    sim = back[(back["case"] == "chute") & (back["source"] == "simulation")]
    for q in ("n1", "T", "count1", "ln_ratio"):
        rows = sim[sim["quantity"] == q].sort_values("z")
        finite = prof[np.isfinite(prof[q])]
        np.testing.assert_array_equal(rows["value"], finite[q])
        np.testing.assert_array_equal(rows["z_lo"], finite["z_lo"])
        if f"{q}_se" in prof:
            np.testing.assert_array_equal(rows["se"], finite[f"{q}_se"])
        else:
            assert rows["se"].isna().all()
    assert len(sim) == int(np.isfinite(prof.drop(columns=["z", "z_lo", "z_hi"])).sum().sum()) - int(
        np.isfinite(prof.filter(like="_se")).sum().sum()
    )
    # theory: both variants, the Eq. 21 line only on the main one, no bin edges
    th = back[(back["case"] == "chute") & (back["source"] == "theory")]
    assert set(th["variant"]) == {"full", "no pressure diffusion"}
    assert set(th.loc[th["quantity"] == "ln_ratio_eq21", "variant"]) == {"full"}
    assert th["z_lo"].isna().all() and sim["variant"].isna().all()
    box = back[back["case"] == "box"]
    assert set(box.loc[box["source"] == "theory", "variant"]) == {"full"}
    # metadata of the case on every row, from the files that recorded it
    assert (box["seed"] == 7).all() and box["beta_deg"].isna().all()
    assert (back.loc[back["case"] == "chute", "temperature"].isna()).all()
    assert set(zip(back["case"], back["converged"], strict=True)) == {
        ("box", True),
        ("chute", False),
    }
    assert json.loads(box["parameters"].iloc[0]) == {"n1": 60, "n2": 40, "e": 0.9}
    assert (back["git_commit"] == "abc1234").all()  # profiles.json's "versions" record
    # units: in every row and in the sidecar, the same as the binning's column documentation
    sidecar = json.loads(side.read_text())
    assert sidecar["rows"] == len(table) and list(sidecar["columns"]) == list(COLUMNS)
    for q, info in sidecar["quantities"].items():
        assert set(back.loc[back["quantity"] == q, "unit"]) == {info["unit"]}
    assert sidecar["quantities"]["T"]["unit"] == "m1 g R1"
    assert back.attrs["quantities"] == sidecar["quantities"]


def test_units_agree_with_the_binning_documentation():
    """QUANTITIES repeats the units that analysis.observables.profiles documents for each profile
    column."""
    for col, text in PROFILE_COLUMNS.items():
        if col in ("z", "z_lo", "z_hi") or col.endswith("_se"):
            continue
        unit = re.search(r"\[([^\]]+)\]\s*$", text).group(1)
        assert QUANTITIES[col][1] == unit, col


def test_missing_input_is_named(cases):
    missing = cases["box"]["theory"]
    __import__("os").remove(missing)
    with pytest.raises(DatasetError, match=re.escape(missing) + ".*does not exist"):
        build(cases)


@pytest.mark.parametrize("key", ["profiles", "theory_variants", "simulation", "profiles_meta"])
def test_corrupt_input_is_named(cases, key):
    path = cases["chute"][key]
    with open(path, "wb") as fh:
        fh.write(b"\x00\xff\x13garbage,\n1,2,3\n" if key != "simulation" else b"{not json")
    with pytest.raises(DatasetError, match=re.escape(path)):
        build(cases)


def test_inconsistent_case_files_are_refused(cases):
    meta = json.loads(open(cases["box"]["profiles_meta"]).read())
    meta["seed"] = 8
    open(cases["box"]["profiles_meta"], "w").write(json.dumps(meta))
    with pytest.raises(DatasetError, match="seed 8.*seed 7.*rerun bin_profiles"):
        build(cases)


def test_load_refuses_corrupt_or_mismatched_files(cases, tmp_path):
    path = tmp_path / "profiles.parquet"
    write(build(cases), path)
    side = sidecar_path(path)
    good = side.read_text()
    side.write_text(good.replace(f'"rows": {json.loads(good)["rows"]}', '"rows": 3'))
    with pytest.raises(DatasetError, match="does not match its sidecar"):
        load(path)
    side.unlink()
    with pytest.raises(DatasetError, match=re.escape(str(side)) + " of .* does not exist"):
        load(path)
    side.write_text(good)
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(DatasetError, match=re.escape(str(path)) + " is not a readable Parquet"):
        load(path)
    with pytest.raises(DatasetError, match="does not exist"):
        load(tmp_path / "nope.parquet")
