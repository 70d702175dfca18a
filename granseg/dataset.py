"""Every case's profiles and theory curves of a run as one tidy table (Parquet + JSON sidecar).

:func:`build` gathers, for each case, the binned simulation profile (``profiles.csv`` with its
sidecar ``profiles.json``), the kinetic-theory curves (``theory.csv``, ``theory_variants.csv``
for the chute cases, ``theory.json``) and the simulation record (``simulation.json``) into one
long table: one row per case, source (simulation or theory), theory variant, height and
quantity, with the value, its standard error, its unit and the case's metadata (parameters,
seed, engine, code versions, convergence verdict) on every row. :func:`write` stores it as
Parquet (pyarrow) with a JSON sidecar describing every column and quantity with its unit;
:func:`load` reads it back as a :class:`pandas.DataFrame` whose ``attrs`` carry the sidecar::

    from granseg.dataset import load
    df = load("results/dataset/profiles.parquet")
    df[(df.quantity == "ln_ratio") & (df.source == "simulation")]

Units are the theory's (docs/theory.md §0): lengths in R1 (the species-1 radius), masses in
m1, gravity g = 1; LAMMPS runs are converted on binning (analysis.observables.profiles). Rows whose
value is undefined (ln(n1/n2) in a bin without particles, theory below its lowest valid height) are
left out. Engine-neutral: imports neither the engines nor analysis nor theory.
"""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from granseg.engine import engine_kind
from granseg.io import atomic_write_bytes, atomic_write_json

__all__ = [
    "COLUMNS",
    "QUANTITIES",
    "DatasetError",
    "build",
    "describe",
    "write",
    "load",
    "sidecar_path",
]

FORMAT = "granseg profiles dataset"
FORMAT_VERSION = 1

#: Quantities of the ``quantity`` column: description and unit (theory units, docs/theory.md §0).
QUANTITIES: dict[str, tuple[str, str]] = {
    "n1": ("number density of species 1", "R1^-3"),
    "n2": ("number density of species 2", "R1^-3"),
    "count1": ("species-1 centres in the bin, summed over the analysed frames", "-"),
    "count2": ("species-2 centres in the bin, summed over the analysed frames", "-"),
    "nu": ("solids volume fraction", "-"),
    "nu_slab": ("theory volume fraction smeared over the spheres' extent (as binned)", "-"),
    "ln_ratio": ("ln(n1/n2)", "-"),
    "ln_ratio_eq21": ("analytic number-ratio line, Eqs. 16/21-22 (exact for equal sizes)", "-"),
    "ux": ("mass-averaged mean velocity along x (down-slope)", "sqrt(g R1)"),
    "ux1": ("mean x velocity of species 1", "sqrt(g R1)"),
    "ux2": ("mean x velocity of species 2", "sqrt(g R1)"),
    "T": ("granular temperature about the local mean velocity", "m1 g R1"),
    "T1": ("species-1 temperature", "m1 g R1"),
    "T2": ("species-2 temperature", "m1 g R1"),
}

#: Columns of the table: (description, unit, pandas dtype).
COLUMNS: dict[str, tuple[str, str, str]] = {
    "case": ("case name (config `cases:`)", "", "str"),
    "engine": ("simulation engine: mc, edmd or dem", "", "str"),
    "label": ("case label of the figures", "", "str"),
    "source": ("simulation (binned profile) or theory (kinetic-theory curve)", "", "str"),
    "variant": (
        "theory variant (full, no pressure diffusion, ..., as in theory_variants.csv; full for "
        "the isothermal box theory); missing for simulation rows",
        "",
        "str",
    ),
    "z": ("height above the floor/base plane (bin centre for simulation rows)", "R1", "float64"),
    "z_lo": ("lower bin edge; missing for theory rows", "R1", "float64"),
    "z_hi": ("upper bin edge; missing for theory rows", "R1", "float64"),
    "quantity": ("what `value` is (see `quantities`)", "", "str"),
    "value": ("value of the quantity", "see `unit`", "float64"),
    "se": (
        "block standard error of value; missing where none is computed",
        "see `unit`",
        "float64",
    ),
    "unit": ("unit of value and se", "", "str"),
    "radius_ratio": ("R2/R1", "-", "float64"),
    "density_ratio": ("rho2/rho1", "-", "float64"),
    "temperature": (
        "imposed temperature T/(m1 g R1) of a box case (e.g. mc); missing for chutes",
        "-",
        "float64",
    ),
    "beta_deg": ("chute inclination; missing for box cases", "deg", "float64"),
    "n1_particles": ("number of species-1 particles", "-", "int64"),
    "n2_particles": ("number of species-2 particles", "-", "int64"),
    "seed": ("random seed of the simulation (as recorded by the engine)", "-", "int64"),
    "converged": ("steady-state gate verdict on the analysed window (profiles.json)", "", "bool"),
    "stop_reason": ("why the engine stopped (converged, max_time, max_wall_s, ...)", "", "str"),
    "sim_time": ("simulated time", "see `time_unit`", "float64"),
    "time_unit": ("unit of sim_time, t_first_used and t_last_used", "", "str"),
    "t_first_used": ("first analysed frame's time", "see `time_unit`", "float64"),
    "t_last_used": ("last analysed frame's time", "see `time_unit`", "float64"),
    "frames_used": ("frames averaged into the profile", "-", "int64"),
    "theory_model": ("kinetic-theory model of the case (theory.json)", "", "str"),
    "theory_main_variant": ("variant the figures compare with (theory.csv)", "", "str"),
    "parameters": ("engine parameters of the run, as recorded (JSON object)", "", "str"),
    "granseg_version": ("granseg version that ran the simulation", "", "str"),
    "git_commit": ("git commit of the code that binned the profile, when known", "", "str"),
    "engine_version": ("LAMMPS version for dem; granseg's for mc and edmd", "", "str"),
    "python_version": ("Python that ran the simulation", "", "str"),
    "numpy_version": ("NumPy that ran the simulation", "", "str"),
}

#: Files of one case that :func:`build` reads (keys of its ``cases`` mapping).
CASE_FILES = ("profiles", "profiles_meta", "theory", "theory_meta", "simulation")


class DatasetError(ValueError):
    """An input or dataset file is missing, unreadable or inconsistent; the message names it."""


def sidecar_path(path: str | os.PathLike) -> Path:
    """The JSON sidecar of a dataset file: same name, ``.json`` suffix."""
    return Path(path).with_suffix(".json")


def _read_csv(path: str | os.PathLike, required: tuple[str, ...]) -> pd.DataFrame:
    try:
        table = pd.read_csv(path)
    except FileNotFoundError:
        raise DatasetError(f"dataset: input {path} does not exist; run its rule first") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise DatasetError(f"dataset: input {path} is not a readable CSV table ({err})") from None
    missing = [c for c in required if c not in table.columns]
    if missing:
        raise DatasetError(
            f"dataset: input {path} lacks column(s) {', '.join(missing)}; rerun its rule"
        )
    for col in table.columns:
        if col not in ("variant",) and not pd.api.types.is_numeric_dtype(table[col]):
            raise DatasetError(f"dataset: input {path} has non-numeric values in column {col!r}")
    return table


def _read_json(path: str | os.PathLike, required: tuple[str, ...]) -> dict[str, Any]:
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise DatasetError(f"dataset: input {path} does not exist; run its rule first") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise DatasetError(f"dataset: input {path} is not valid JSON ({err})") from None
    if not isinstance(data, dict):
        raise DatasetError(f"dataset: input {path} is not a JSON object")
    missing = [k for k in required if k not in data]
    if missing:
        raise DatasetError(
            f"dataset: input {path} lacks key(s) {', '.join(missing)}; rerun its rule"
        )
    return data


def _long(table: pd.DataFrame, path: str | os.PathLike, has_edges: bool) -> pd.DataFrame:
    """Melt a profile or theory table into (z, z_lo, z_hi, quantity, value, se) rows."""
    skip = {"z", "z_lo", "z_hi", "variant"}
    quantities = [c for c in table.columns if c not in skip and not c.endswith("_se")]
    unknown = [q for q in quantities if q not in QUANTITIES]
    if unknown:
        raise DatasetError(
            f"dataset: input {path} has column(s) {', '.join(unknown)} of no known unit; add them "
            "to granseg.dataset.QUANTITIES"
        )
    parts = []
    for q in quantities:
        part = pd.DataFrame(
            {
                "z": table["z"].to_numpy(float),
                "z_lo": table["z_lo"].to_numpy(float) if has_edges else np.nan,
                "z_hi": table["z_hi"].to_numpy(float) if has_edges else np.nan,
                "quantity": q,
                "value": table[q].to_numpy(float),
                "se": table[f"{q}_se"].to_numpy(float) if f"{q}_se" in table else np.nan,
                "unit": QUANTITIES[q][1],
            }
        )
        if "variant" in table:
            part.insert(0, "variant", table["variant"].astype(str).to_numpy())
        parts.append(part)
    out = pd.concat(parts, ignore_index=True)
    return out[np.isfinite(out["value"])]


def _num(value: Any) -> float:
    return math.nan if value is None else float(value)


def _case_rows(name: str, files: Mapping[str, str | os.PathLike]) -> pd.DataFrame:
    missing = [k for k in CASE_FILES if k not in files]
    if missing:
        raise DatasetError(f"dataset: case {name} has no {', '.join(missing)} file given")
    pmeta = _read_json(
        files["profiles_meta"], ("case", "engine", "seed", "converged", "frames_used")
    )
    sim = _read_json(files["simulation"], ("engine", "seed", "parameters", "time"))
    tmeta = _read_json(files["theory_meta"], ("model",))
    if pmeta["seed"] != sim["seed"] or pmeta["engine"] != sim["engine"]:
        raise DatasetError(
            f"dataset: {files['profiles_meta']} (seed {pmeta['seed']}, {pmeta['engine']}) was not "
            f"binned from {files['simulation']} (seed {sim['seed']}, {sim['engine']}); rerun "
            "bin_profiles"
        )
    prof = _read_csv(files["profiles"], ("z", "z_lo", "z_hi", "n1", "n2", "nu"))
    theory = _read_csv(files["theory"], ("z", "n1", "n2"))
    if files.get("theory_variants"):
        variants = _read_csv(files["theory_variants"], ("z", "n1", "n2"))
        if "variant" not in variants:
            raise DatasetError(f"dataset: input {files['theory_variants']} lacks column variant")
        main = str(variants["variant"].iloc[0])
        # theory.csv is the main variant plus the Eq. 21 line
        shared = [c for c in theory.columns if c in variants.columns]
        first = variants[variants["variant"] == main].reset_index(drop=True)
        if len(first) != len(theory) or not np.allclose(
            first[shared].to_numpy(float), theory[shared].to_numpy(float), equal_nan=True
        ):
            raise DatasetError(
                f"dataset: {files['theory']} is not the {main!r} curve of "
                f"{files['theory_variants']}; rerun the case's theory rule"
            )
        extra = [c for c in theory.columns if c not in variants.columns]
        curves = pd.concat(
            [
                _long(variants, files["theory_variants"], has_edges=False),
                _long(theory[["z", *extra]].assign(variant=main), files["theory"], has_edges=False),
            ],
            ignore_index=True,
        )
    else:
        main = "full"
        curves = _long(theory.assign(variant=main), files["theory"], has_edges=False)
    rows = pd.concat(
        [
            _long(prof, files["profiles"], has_edges=True).assign(
                source="simulation", variant=None
            ),
            curves.assign(source="theory"),
        ],
        ignore_index=True,
    )
    engine = pmeta["engine"]
    box = engine_kind(pmeta) == "box"
    params = sim["parameters"]
    versions = sim.get("versions", {})
    # profiles.json's provenance (granseg.io.provenance); files written before it was named
    # "versions" like the engines' record call it "code_version"
    code = pmeta.get("versions", pmeta.get("code_version", {}))
    conv = sim.get("convergence") or {}
    meta = {
        "case": str(pmeta["case"]),
        "engine": engine,
        "label": str(pmeta.get("label", name)),
        "radius_ratio": _num(pmeta.get("radius_ratio")),
        "density_ratio": _num(pmeta.get("density_ratio")),
        # a box is isothermal at its temperature, a chute inclined at beta_deg
        "temperature": _num(pmeta.get("temperature")) if box else math.nan,
        "beta_deg": math.nan if box else _num(pmeta.get("beta_deg")),
        "n1_particles": int(params["n1"]),
        "n2_particles": int(params["n2"]),
        "seed": int(sim["seed"]),
        "converged": bool(pmeta["converged"]),
        "stop_reason": str(conv.get("reason", "")),
        "sim_time": _num(sim["time"]),
        "time_unit": str(sim.get("time_unit", "")),
        "t_first_used": _num(pmeta.get("t_first_used")),
        "t_last_used": _num(pmeta.get("t_last_used")),
        "frames_used": int(pmeta["frames_used"]),
        "theory_model": str(tmeta["model"]),
        "theory_main_variant": main,
        "parameters": json.dumps(params, sort_keys=True),
        "granseg_version": str(versions.get("granseg", code.get("granseg", ""))),
        "git_commit": str(code.get("git") or ""),
        "engine_version": str(versions.get("lammps", versions.get("granseg", ""))),
        "python_version": str(versions.get("python", "")),
        "numpy_version": str(versions.get("numpy", "")),
    }
    if meta["case"] != name:
        raise DatasetError(
            f"dataset: {files['profiles_meta']} belongs to case {meta['case']}, not {name}"
        )
    return rows.assign(**meta)


def _typed(table: pd.DataFrame) -> pd.DataFrame:
    """Columns in the documented order and dtypes (str columns with missing values as NaN)."""
    out = pd.DataFrame(index=table.index)
    for col, (_, _, dtype) in COLUMNS.items():
        out[col] = table[col].astype(dtype)
    return out.reset_index(drop=True)


def build(cases: Mapping[str, Mapping[str, str | os.PathLike]]) -> pd.DataFrame:
    """Gather the cases' outputs into the long table.

    Parameters
    ----------
    cases : mapping
        Case name to its files: ``profiles`` (profiles.csv), ``profiles_meta`` (profiles.json),
        ``theory`` (theory.csv), ``theory_meta`` (theory.json), ``simulation`` (the engine's
        simulation.json) and, for the chute cases, ``theory_variants`` (theory_variants.csv).

    Returns
    -------
    pandas.DataFrame
        One row per case, source, variant, height and quantity; columns and dtypes as in
        :data:`COLUMNS`.

    Raises
    ------
    DatasetError
        When a file is missing, unreadable, lacks a column or key, or disagrees with another
        file of its case; the message names the file.
    """
    if not cases:
        raise DatasetError("dataset: no cases given")
    return _typed(pd.concat([_case_rows(n, f) for n, f in cases.items()], ignore_index=True))


def describe(table: pd.DataFrame) -> dict[str, Any]:
    """The sidecar: every column and quantity with its description and unit, and a summary."""
    present = sorted(set(table["quantity"]))
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "units": "theory units (docs/theory.md §0): R1 = m1 = g = 1",
        "rows": len(table),
        "cases": sorted(set(table["case"])),
        "columns": {
            c: {"description": d, "unit": u, "dtype": t} for c, (d, u, t) in COLUMNS.items()
        },
        "quantities": {
            q: {"description": QUANTITIES[q][0], "unit": QUANTITIES[q][1]} for q in present
        },
    }


def write(table: pd.DataFrame, path: str | os.PathLike) -> Path:
    """Write the table as Parquet and its sidecar (:func:`sidecar_path`), both atomically.

    Returns the sidecar's path.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = _typed(table)
    sidecar = describe(table)
    arrow = pa.Table.from_pandas(table, preserve_index=False)
    arrow = arrow.replace_schema_metadata(
        {**(arrow.schema.metadata or {}), b"granseg": json.dumps(sidecar).encode()}
    )
    buf = io.BytesIO()
    pq.write_table(arrow, buf, compression="zstd")
    atomic_write_bytes(path, buf.getvalue())
    side = sidecar_path(path)
    atomic_write_json(side, sidecar)
    return side


def load(path: str | os.PathLike) -> pd.DataFrame:
    """Read a dataset written by :func:`write` as a DataFrame.

    ``df.attrs["columns"]`` and ``df.attrs["quantities"]`` hold the sidecar's descriptions and
    units.

    Raises
    ------
    DatasetError
        When the Parquet file or its sidecar is missing or unreadable, or they disagree.
    """
    import pyarrow.parquet as pq

    path = Path(path)
    side = sidecar_path(path)
    if not path.exists():
        raise DatasetError(f"dataset: {path} does not exist; build it with the `dataset` rule")
    try:
        sidecar = json.loads(side.read_text())
    except FileNotFoundError:
        raise DatasetError(f"dataset: sidecar {side} of {path} does not exist") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise DatasetError(f"dataset: sidecar {side} is not valid JSON ({err})") from None
    if not isinstance(sidecar, dict) or sidecar.get("format") != FORMAT:
        raise DatasetError(f"dataset: {side} is not a {FORMAT} sidecar")
    try:
        table = pq.read_table(path).to_pandas()
    except Exception as err:  # pyarrow raises several types for a damaged file
        raise DatasetError(f"dataset: {path} is not a readable Parquet file ({err})") from None
    if list(table.columns) != list(sidecar["columns"]) or len(table) != sidecar["rows"]:
        raise DatasetError(
            f"dataset: {path} ({len(table)} rows) does not match its sidecar {side} "
            f"({sidecar['rows']} rows); rebuild both"
        )
    table = table.astype({c: d["dtype"] for c, d in sidecar["columns"].items()})
    table.attrs["columns"] = sidecar["columns"]
    table.attrs["quantities"] = sidecar["quantities"]
    return table
