r"""Glue between the Snakemake DEM rules and the LAMMPS package (issue 5; theory.md §7-8, §11).

Two functions, one per rule of ``workflow/rules/dem.smk``:

:func:`simulate_dem_case`
    One chute case from the config's ``dem:`` block plus the case's composition, ratios,
    angle and seed: :func:`lammps_inputs.cases.chute_params` → ``chute.in.j2`` rendered into
    the run directory → :func:`lammps_inputs.run.run_lammps` (which resumes from the newest
    restart file, so rerunning the rule after a kill continues the run) → the production dump,
    the two in-run chunk files and a JSON record, each written atomically.
:func:`check_chunk_profiles`
    The in-run ``fix ave/chunk`` profiles (:func:`lammps_inputs.chunks.chunk_profiles`) against
    the dump-based profiles of :func:`analysis.profiles.bin_profiles`, over the same steady
    window; raises when they disagree beyond their errors.

Units: the dump and chunk files are in LAMMPS ``lj`` units (large diameter d, m1, g); the JSON
record gives ``z_origin`` in R1 = d/2, the unit of the profiles (theory.md §0).

Base plane
----------
``z_origin`` is the plane that bounds the centres of the frozen base beads from above: for
the default ``pile`` base, the cut height ``base_layer_cut × diameter_base`` below which the
settled pile's beads are kept (theory.md §11; 1 d for density cases, 1/4 d for size cases).
It is a multiple of the in-run bin width (1/4 d = 0.5 R1), so the dump-based bins measured
from it coincide with the in-run bins and :func:`check_chunk_profiles` compares like with
like. The measured highest bead centre and bead top are recorded next to it.
"""

from __future__ import annotations

import logging
import math
import os
import re
import shutil
import subprocess
import tempfile
import time
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hardspheres.checkpoint import atomic_write_json
from lammps_inputs import contact
from lammps_inputs.cases import chute_params
from lammps_inputs.chunks import chunk_profiles
from lammps_inputs.render import render_input
from lammps_inputs.run import find_lmp, run_lammps

__all__ = [
    "CHECK_COLUMNS",
    "ChunkCheckError",
    "check_chunk_profiles",
    "lammps_version",
    "simulate_dem_case",
]

#: Columns compared by :func:`check_chunk_profiles`.
CHECK_COLUMNS = ("n1", "n2", "ux", "T")

#: File names inside the run directory (relative to it; the log is passed in).
_log = logging.getLogger(__name__)

RUN_FILES = {
    "dump_file": "prod.dump",
    "chunk_file_1": "chunks_1.txt",
    "chunk_file_2": "chunks_2.txt",
    "restart_file_a": "restart.a",
    "restart_file_b": "restart.b",
}

_LJ_LENGTH = contact.LJ_TO_THEORY["length"]


class ChunkCheckError(RuntimeError):
    """The in-run chunk profiles and the dump-based profiles disagree beyond their errors."""


def lammps_version(lmp: str = "lmp") -> str | None:
    """Version line of the ``lmp`` executable (e.g. ``"LAMMPS (22 Jul 2025 - Update 1)"``)."""
    try:
        proc = subprocess.run(
            [find_lmp(lmp), "-h"],
            capture_output=True,
            text=True,
            timeout=60,
            start_new_session=True,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    m = re.search(
        r"^Large-scale Atomic/Molecular Massively Parallel Simulator - (.*)$",
        proc.stdout,
        re.MULTILINE,
    )
    if m:
        return m.group(1).strip()
    m = re.search(r"^LAMMPS \(.*\)$", proc.stdout, re.MULTILINE)
    return m.group(0) if m else None


def _atomic_copy(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dst.name}.", dir=dst.parent)
    os.close(fd)
    try:
        shutil.copyfile(src, tmp)
        os.replace(tmp, dst)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _dump_summary(path: Path) -> dict[str, Any]:
    """Steps, per-type counts of the first frame and the base beads' top, from a dump (lj)."""
    steps: list[int] = []
    first: np.ndarray | None = None
    with open(path) as fh:
        for line in fh:
            if line.startswith("ITEM: TIMESTEP"):
                steps.append(int(fh.readline()))
            elif first is None and line.startswith("ITEM: NUMBER OF ATOMS"):
                n = int(fh.readline())
            elif first is None and line.startswith("ITEM: ATOMS"):
                cols = line.split()[2:]
                rows = [fh.readline().split() for _ in range(n)]
                table = np.array(rows, dtype=float)
                first = table
                col = {c: i for i, c in enumerate(cols)}
    if first is None:
        raise RuntimeError(f"{path}: no dump frames")
    types = first[:, col["type"]].astype(int)
    base = types == 3
    z = first[:, col["z"]]
    r = first[:, col["radius"]]
    return {
        "steps": steps,
        "counts": {t: int(np.count_nonzero(types == t)) for t in (1, 2, 3)},
        "base_top_centre": float(z[base].max()) if base.any() else None,
        "base_top_surface": float((z + r)[base].max()) if base.any() else None,
    }


def simulate_dem_case(
    frames_path: str | PathLike,
    meta_path: str | PathLike,
    chunk_paths: tuple[str | PathLike, str | PathLike] | list[str | PathLike],
    *,
    workdir: str | PathLike,
    seed: int,
    n1: int,
    n2: int,
    radius_ratio: float,
    density_ratio: float,
    beta_deg: float,
    model: str,
    k_n: float,
    e: float,
    mu: float,
    kt_ratio: float,
    v_ref: float | None,
    lx: float,
    ly: float,
    kick_angle: float,
    t_settle: float,
    t_kick: float,
    t_flow: float,
    t_production: float,
    dump_interval: float,
    sample_interval: float,
    restart_interval: float,
    steps_per_contact: float,
    mpi_ranks: int,
    omp_threads: int,
    base_diameter: float | None = None,
    log_path: str | PathLike | None = None,
    bin_width: float = 0.5,
    timeout: float | None = None,
) -> dict[str, Any]:
    r"""Run one DEM chute case with LAMMPS and write its frames, chunk files and record.

    The keyword names are those of the config's ``dem:`` block plus the case's ``n1``, ``n2``,
    ``radius_ratio``, ``density_ratio``, ``beta_deg`` and ``seed`` (``dem_run(name)`` of
    ``common.smk``); lengths and times are in LAMMPS lj units (d, sqrt(d/g)). Species 2 has
    diameter R̄ d and mass m̄ = ρ̄R̄³ m1 (theory.md §0, §8); the timestep is the shortest
    contact time over ``steps_per_contact``, with the Hooke contact time

    .. math:: t_c = \sqrt{\pi^2 + \ln^2 e}\,\sqrt{m_\mathrm{eff}/k_n}

    (theory.md §8.1; Hertz: §8.2, :func:`lammps_inputs.contact.pair_table`).

    Parameters
    ----------
    frames_path, meta_path : str or os.PathLike
        Outputs: the production ``dump custom`` (id type radius x y z vx vy vz, lj units; types
        1, 2 and the frozen base beads 3) and the JSON record.
    chunk_paths : pair of str or os.PathLike
        Outputs: the in-run ``fix ave/chunk`` files of species 1 and 2.
    workdir : str or os.PathLike
        LAMMPS run directory (input, restart files, raw dump); kept between attempts so that a
        rerun resumes from the newest restart file.
    base_diameter : float, optional
        Diameter of the frozen base beads [d]; None: 1 for equal sizes, 1/4 for size cases
        (the paper's bases, :func:`lammps_inputs.cases.chute_params`).
    log_path : str or os.PathLike, optional
        The LAMMPS log (default ``workdir/log.lammps``); the input names it relative to
        ``workdir`` and appends to it.
    bin_width : float
        Width of the in-run bins [R1] (the profiles' bin width; 0.5 R1 = 1/4 d).
    timeout : float, optional
        Wall-clock limit of the LAMMPS run [s] (:class:`lammps_inputs.run.LammpsTimeout`).
    Other parameters
        As in the ``dem:`` block of ``workflow/schemas/config.schema.yaml``; ``mpi_ranks`` and
        ``omp_threads`` choose ``mpirun -np`` and OpenMP threads (:mod:`lammps_inputs.run`).

    Returns
    -------
    dict
        The record written to ``meta_path``.

    Raises
    ------
    lammps_inputs.run.LammpsError
        LAMMPS failed; the message holds its ERROR lines and the log path.
    RuntimeError
        The dump holds other counts than ``n1``, ``n2``.
    """
    workdir = Path(workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    log = Path(log_path).resolve() if log_path is not None else workdir / "log.lammps"
    log.parent.mkdir(parents=True, exist_ok=True)
    files = {**RUN_FILES, "log_file": os.path.relpath(log, workdir)}
    settings = {
        "seed": int(seed),
        "n1": int(n1),
        "n2": int(n2),
        "radius_ratio": float(radius_ratio),
        "density_ratio": float(density_ratio),
        "beta_deg": float(beta_deg),
        "model": model,
        "k_n": float(k_n),
        "e": float(e),
        "mu": float(mu),
        "kt_ratio": float(kt_ratio),
        "v_ref": v_ref,
        "lx": float(lx),
        "ly": float(ly),
        "kick_angle": float(kick_angle),
        "t_settle": float(t_settle),
        "t_kick": float(t_kick),
        "t_flow": float(t_flow),
        "t_production": float(t_production),
        "dump_interval": float(dump_interval),
        "sample_interval": float(sample_interval),
        "restart_interval": float(restart_interval),
        "steps_per_contact": float(steps_per_contact),
        "mpi_ranks": int(mpi_ranks),
        "omp_threads": int(omp_threads),
        "base_diameter": None if base_diameter is None else float(base_diameter),
        "bin_width": float(bin_width),
    }
    # the same values under the template's names (lengths of the bins in d, not R1)
    renamed = {"n1": "n_1", "n2": "n_2", "radius_ratio": "size_ratio",
               "beta_deg": "chute_angle", "base_diameter": "diameter_base"}
    launch_only = ("mpi_ranks", "omp_threads", "bin_width")
    params = chute_params(
        files=files,
        bin_width=settings["bin_width"] / _LJ_LENGTH,
        **{renamed.get(k, k): v for k, v in settings.items() if k not in launch_only},
    )
    input_path = workdir / "in.chute"
    previous = input_path.read_text() if input_path.exists() else None
    text = render_input("chute.in.j2", params, input_path)
    if previous is not None and previous != text:
        # The settings changed since the restart files were written: resuming would continue a
        # different run. Start afresh (run_lammps deletes the declared outputs of a fresh start).
        for name in ("restart_file_a", "restart_file_b"):
            (workdir / RUN_FILES[name]).unlink(missing_ok=True)
        _log.warning("%s: settings changed since the last run; restart files removed", input_path)

    t0 = time.monotonic()
    result = run_lammps(
        input_path,
        log,
        workdir=workdir,
        omp_threads=int(omp_threads),
        mpi_ranks=int(mpi_ranks),
        timeout=timeout,
    )
    wall = time.monotonic() - t0

    dump = workdir / RUN_FILES["dump_file"]
    summary = _dump_summary(dump)
    end_flow = params["steps_settle"] + params["steps_kick"] + params["steps_flow"]
    end_production = end_flow + params["steps_production"]
    steps = summary["steps"]
    expected = list(range(end_flow, end_production + 1, params["dump_every"]))
    if steps != expected:
        raise RuntimeError(
            f"{dump}: production frames at steps {steps[:3]}...{steps[-3:]} ({len(steps)}), "
            f"expected {len(expected)} frames every {params['dump_every']} steps from {end_flow}"
        )
    counts = summary["counts"]
    if (counts[1], counts[2]) != (int(n1), int(n2)):
        raise RuntimeError(
            f"{dump}: {counts[1]} type-1 and {counts[2]} type-2 spheres, expected {n1} + {n2}"
        )

    if params["base_method"] == "pile":
        base_plane = params["base_layer_cut"] * params["diameter_base"]
    else:
        base_plane = 0.5 * params["diameter_base"]
    m2 = float(density_ratio) * float(radius_ratio) ** 3
    gamma_n = params.get("gamma_n")
    fill_height = params["fill_zhi"] - params["fill_zlo"]
    pairs = contact.pair_table(
        model,
        k_n=float(k_n),
        e=float(e),
        diameters=(1.0, params["diameter_2"], params["diameter_base"]),
        masses=(1.0, m2, 1.0),
        gamma_n=gamma_n,
        v_ref=v_ref if v_ref is not None else 1.0,
        v_max=max(3.0, math.sqrt(2.0 * fill_height)),
        include_base_base=params["base_method"] == "pile",
    )
    record: dict[str, Any] = {
        "engine": "dem",
        "settings": settings,
        "seed": int(seed),
        "dt": params["dt"],
        "units": "lj: large diameter d, large mass m1, g (dump, chunk files); z_origin in R1",
        "contact_table": [
            {
                "pair": p.name,
                "m_eff": p.m_eff,
                "r_eff": p.r_eff,
                "contact_time": p.contact_time,
                "steps_per_contact": p.contact_time / params["dt"],
                "restitution": p.restitution,
            }
            for p in pairs
        ],
        "inserted": {"n1": counts[1], "n2": counts[2], "base": counts[3]},
        "expected": {"n1": int(n1), "n2": int(n2)},
        "z_origin": base_plane * _LJ_LENGTH,
        "z_origin_definition": (
            "plane bounding the base-bead centres from above "
            + (
                "(pile cut height base_layer_cut x diameter_base)"
                if params["base_method"] == "pile"
                else "(RSA monolayer centre plane)"
            )
        ),
        "base_top_centre": summary["base_top_centre"] * _LJ_LENGTH,
        "base_top_surface": summary["base_top_surface"] * _LJ_LENGTH,
        "steps": {
            "end_settle": params["steps_settle"],
            "end_kick": params["steps_settle"] + params["steps_kick"],
            "end_flow": end_flow,
            "end_production": end_production,
            "dump_every": params["dump_every"],
            "chunk_every": params["chunk_every"],
            "chunk_repeat": params["chunk_repeat"],
            "chunk_freq": params["chunk_freq"],
            "restart_every": params["restart_every"],
        },
        "frames": len(steps),
        "chunk_bin_width": float(bin_width),
        "box": {"lx": float(lx), "ly": float(ly), "lz": params["lz"]},
        "template_params": params,
        "lammps_version": lammps_version(),
        "lammps_command": result["command"],
        "wall_time": wall,
        "resumed": result["resumed_from"] is not None,
        "resumed_from": result["resumed_from"],
        "restart_step": result["restart_step"],
        "performance": result["performance"],
        "warnings": result["warnings"],
        "log_path": str(log),
        "workdir": str(workdir),
    }
    for src, dst in zip(
        (RUN_FILES["chunk_file_1"], RUN_FILES["chunk_file_2"]), chunk_paths, strict=True
    ):
        _atomic_copy(workdir / src, Path(dst))
    _atomic_copy(dump, Path(frames_path))
    atomic_write_json(meta_path, record)
    return record


def check_chunk_profiles(
    chunk_paths: tuple[str | PathLike, str | PathLike] | list[str | PathLike],
    profiles_csv: str | PathLike,
    profiles_meta: dict[str, Any],
    simulation: dict[str, Any],
    out_csv: str | PathLike | None = None,
    *,
    case: str = "",
    masses: tuple[float, float],
    n_blocks: int = 10,
    z_limit: float = 5.0,
    min_count: float = 100.0,
) -> pd.DataFrame:
    r"""Compare the in-run chunk profiles with the dump-based profiles of the same window.

    Both tables bin the same run in the same bins (the in-run bins start at z = 0 of the box,
    the dump bins at ``z_origin``, a multiple of the bin width); the chunk averages use every
    ``sample_interval`` sample, the dump one frame per ``dump_interval``. Over the blocks whose
    samples all lie at or after the first dump frame used (``first_step_used`` of the
    profiles' sidecar, the MSER window) the two estimate the same mean, so per bin and column

    .. math:: z_k = \frac{a_k - b_k}{\sqrt{\sigma_{a,k}^2 + \sigma_{b,k}^2}},\qquad
       \chi^2/\mathrm{bin} = \frac{1}{K}\sum_k z_k^2

    with the block standard errors σ (:mod:`analysis.blocking`). The chunk samples contain the
    dump frames, so the two are positively correlated and these z are conservative (smaller
    than with the error of the difference).

    Parameters
    ----------
    chunk_paths : pair of path
        The ``fix ave/chunk`` files of species 1 and 2.
    profiles_csv : path
        ``profiles.csv`` of :func:`analysis.profiles.bin_profiles`.
    profiles_meta : dict
        Its JSON sidecar (``first_step_used``, ``z_origin``, ``bin_width``).
    simulation : dict
        The record of :func:`simulate_dem_case` (chunk block layout).
    out_csv : path, optional
        Where to write the table (atomically).
    case : str
        Case name for the error message.
    masses : tuple of float
        (m1, m2) [m1].
    n_blocks : int
        Groups of chunk blocks for the errors.
    z_limit : float
        Largest accepted |z| in a well-populated bin.
    min_count : float
        A bin is well populated when both tables saw at least this many sphere centres of the
        column's species (both species for ux and T) per frame times frames used, i.e. the
        dump's summed count.

    Returns
    -------
    pandas.DataFrame
        One row per column: ``column``, ``bins`` (well-populated bins compared),
        ``max_abs_z``, ``z_at`` [R1] (bin of the largest |z|), ``chi2_per_bin``,
        ``first_step`` (first dump frame used), ``chunk_first_block`` (step of the first chunk
        block used), ``frames_used``, ``chunk_blocks_used``, ``passed``.

    Raises
    ------
    ChunkCheckError
        If the bins do not coincide, or |z| > ``z_limit`` in a well-populated bin (naming the
        case and the column).
    """
    where = f"case {case}: " if case else ""
    steps = simulation["steps"]
    first_step = int(profiles_meta["first_step_used"])
    # block at step s averages samples s - (repeat - 1) every, ..., s
    lag = (int(steps["chunk_repeat"]) - 1) * int(steps["chunk_every"])
    start = first_step + lag
    z_origin = float(profiles_meta["z_origin"])
    dump = pd.read_csv(profiles_csv)
    # the profile table's first bin starts at z_origin (heights in the box frame) or at 0
    # (heights above z_origin): put the chunk bins in the same frame
    shift = 0.0 if math.isclose(float(dump["z_lo"].iloc[0]), z_origin, abs_tol=1e-9) else z_origin
    chunk = chunk_profiles(
        chunk_paths[0],
        chunk_paths[1],
        masses=masses,
        start_step=start,
        n_blocks=n_blocks,
        z_origin=shift,
    )
    width_c = float(np.median(chunk["z_hi"] - chunk["z_lo"]))
    width_d = float(profiles_meta["bin_width"])
    offset = (z_origin / width_c) % 1.0
    if not math.isclose(width_c, width_d, rel_tol=1e-9) or min(offset, 1.0 - offset) > 1e-6:
        raise ChunkCheckError(
            f"{where}in-run bins (width {width_c} R1 from z = 0 of the box) do not coincide with "
            f"the profile bins (width {width_d} R1 from z_origin = {z_origin} R1)"
        )
    key = lambda z: np.round(np.asarray(z) / width_c, 6)  # noqa: E731
    both = dump.assign(_k=key(dump["z"])).merge(
        chunk.assign(_k=key(chunk["z"])), on="_k", suffixes=("_dump", "_chunk")
    )
    frames_used = int(profiles_meta["frames_used"])
    rows = []
    failures = []
    for col in CHECK_COLUMNS:
        if col in ("n1", "n2"):
            counts = both[f"count{col[1]}_dump"]
        else:
            counts = both["count1_dump"] + both["count2_dump"]
        a, b = both[f"{col}_chunk"].to_numpy(), both[f"{col}_dump"].to_numpy()
        sa, sb = both[f"{col}_se_chunk"].to_numpy(), both[f"{col}_se_dump"].to_numpy()
        sigma = np.hypot(sa, sb)
        ok = (counts.to_numpy() >= min_count) & np.isfinite(a) & np.isfinite(b) & (sigma > 0)
        z = (a[ok] - b[ok]) / sigma[ok]
        zk = both["z_dump"].to_numpy()[ok]
        i = int(np.argmax(np.abs(z))) if z.size else None
        max_z = float(abs(z[i])) if z.size else math.nan
        passed = bool(z.size) and max_z <= z_limit
        rows.append(
            {
                "column": col,
                "bins": int(ok.sum()),
                "max_abs_z": max_z,
                "z_at": float(zk[i]) if z.size else math.nan,
                "chi2_per_bin": float(np.mean(z**2)) if z.size else math.nan,
                "first_step": first_step,
                "chunk_first_block": int(chunk.attrs["steps_used"][0]),
                "frames_used": frames_used,
                "chunk_blocks_used": int(chunk.attrs["steps_used"][2]),
                "passed": passed,
            }
        )
        if not passed:
            failures.append(
                f"{col}: no well-populated bins"
                if not z.size
                else f"{col}: |z| = {max_z:.3g} > {z_limit} at z = {zk[i]:.3g} R1 "
                f"(chunk {a[ok][i]:.6g} ± {sa[ok][i]:.2g}, dump {b[ok][i]:.6g} ± {sb[ok][i]:.2g})"
            )
    table = pd.DataFrame(rows)
    if out_csv is not None:
        out = Path(out_csv)
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", dir=out.parent)
        with os.fdopen(fd, "w", newline="") as fh:
            table.to_csv(fh, index=False, float_format="%.6g")
        os.replace(tmp, out)
    if failures:
        raise ChunkCheckError(
            f"{where}in-run chunk profiles disagree with the dump-based profiles beyond their "
            "errors: " + "; ".join(failures)
        )
    return table
