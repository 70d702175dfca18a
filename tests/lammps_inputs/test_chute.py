"""A tiny chute end to end: render, run, inserted count, dump frames, in-run chunk profiles."""

import math
import re

import numpy as np
import pytest
from scipy.spatial import cKDTree

from analysis.observables.profiles import ProfileBinner
from analysis.reading.reader import read_frames
from lammps_inputs.cases import chute_params
from lammps_inputs.chunks import chunk_profiles, read_chunk_file
from lammps_inputs.render import render_input, render_string
from lammps_inputs.run import LammpsError, run_lammps

FILES = {
    "log_file": "log.lammps",
    "dump_file": "prod.dump",
    "chunk_file_1": "chunks.1.txt",
    "chunk_file_2": "chunks.2.txt",
    "restart_file_a": "restart.a",
    "restart_file_b": "restart.b",
    "restart_file_end": "restart.end",
}


def end_step(p, t_after_kick):
    """Step of the first whole dump block at least ``t_after_kick`` after the kick."""
    block = p["dump_every"]
    flow = block * max(1, math.ceil(t_after_kick / (block * p["dt"]) - 1e-9))
    return p["steps_settle"] + p["steps_kick"] + flow


def run_chute(tmp_path, t_after_kick=0.3, **kw):
    p = chute_params(seed=11, files=FILES, **kw)
    p["end_step"] = end_step(p, t_after_kick)
    params = {k: v for k, v in p.items() if k != "end_step"}
    render_input("chute.in.j2", params, tmp_path / "in.chute")
    result = run_lammps(
        tmp_path / "in.chute",
        tmp_path / "log.lammps",
        workdir=tmp_path,
        variables={"end_step": p["end_step"]},
    )
    return p, result, (tmp_path / "log.lammps").read_text()


def max_overlap(frame, box):
    """Largest relative overlap (R_i + R_j - r) / (R_i + R_j) of any pair (periodic x, y)."""
    pos = frame.pos.copy()
    lengths = box[:, 1] - box[:, 0]
    pos[:, :2] = (pos[:, :2] - box[:2, 0]) % lengths[:2]
    # z is not periodic: put it in a box far taller than the bed
    tree = cKDTree(pos - [0, 0, box[2, 0]], boxsize=[lengths[0], lengths[1], 1e6])
    pairs = tree.query_pairs(2.0 * frame.radius.max(), output_type="ndarray")
    i, j = pairs.T
    d = tree.data
    dr = d[i] - d[j]
    dr[:, :2] -= lengths[:2] * np.round(dr[:, :2] / lengths[:2])
    r = np.linalg.norm(dr, axis=1)
    s = frame.radius[i] + frame.radius[j]
    return float(np.max((s - r) / s))


def test_tiny_chute_end_to_end(tmp_path):
    # ~1000 grains (rho = 0.5 density case), ~1.2e4 steps
    n1 = n2 = 500
    p, result, log = run_chute(
        tmp_path,
        n1=n1,
        n2=n2,
        density_ratio=0.5,
        t_after_kick=2.0,
        t_settle=1.5,
        t_kick=0.5,
        dump_interval=0.5,
        sample_interval=0.5,  # one binning sample per dump frame: see the cross-check below
        restart_interval=1.0,
    )
    steps = p["end_step"]
    assert 0.8e4 < steps < 1.6e4
    assert f"CHUTE_DONE step {steps}" in log
    # the stages in order, each ending where the next begins
    end_kick = p["steps_settle"] + p["steps_kick"]
    assert (
        log.index(f"stage settle: untilted gravity to step {p['steps_settle']}")
        < log.index(f"stage kick: 30.0 deg to step {end_kick}")
        < log.index(f"stage flow: 24.0 deg to step {steps}")
    )
    # inserted count checked by the input itself and again here from the log
    m = re.search(r"inserted: (\d+) type 1 \(expected (\d+)\), (\d+) type 2", log)
    assert m and (int(m[1]), int(m[3])) == (n1, n2)
    n_base = int(re.search(r"base: (\d+) beads", log)[1])
    # a bottom layer of d = 1 beads on 10 x 14: area fraction between RSA (0.55) and a
    # hexagonal monolayer (0.91)
    assert 0.55 < n_base * math.pi / 4 / (10 * 14) < 0.91
    assert re.search(r"timestep .*= 50\.0 steps", log)

    frames = list(
        read_frames(tmp_path / "prod.dump", length_scale=2.0, velocity_scale=math.sqrt(2.0))
    )
    # every sphere from step 0 (the released filling) to the end, every dump interval
    assert [f.step for f in frames] == list(range(0, steps + 1, p["dump_every"]))
    for f in frames:
        assert np.count_nonzero(f.types == 1) == n1 and np.count_nonzero(f.types == 2) == n2
        assert np.count_nonzero(f.types == 3) == n_base
        assert np.all(f.pos[f.types == 3, 2] <= 2.0 * 1.0 + 1e-9)  # base frozen in its layer
    # soft spheres with k_n = 1e4: overlaps stay small (1e-3 typical; 5 % bounds the impacts of
    # the settling fall at ~5 sqrt(g d), delta = v sqrt(m_eff/k) = 3.5 %)
    assert max_overlap(frames[-1], frames[-1].box) < 0.05

    # in-run binning: number conservation, sum_z n_i A dz = N_i in the theory's units
    table = chunk_profiles(
        tmp_path / "chunks.1.txt",
        tmp_path / "chunks.2.txt",
        masses=(1.0, p["density_ratio"]),
        n_blocks=3,
    )
    area = (2 * p["lx"]) * (2 * p["ly"])
    dz = 2 * p["bin_width"]
    assert table["n1"].sum() * area * dz == pytest.approx(n1, rel=1e-6)  # 10-digit output
    assert table["n2"].sum() * area * dz == pytest.approx(n2, rel=1e-6)
    assert np.nanmin(table[["T1", "T2"]].to_numpy()) >= 0.0
    # cross-check with the dump-based profiles of analysis.observables.profiles: each chunk block is
    # one sample taken at a dump step, with the same bin edges (0.25 d = 0.5 R1), so the two codes
    # must agree to the 10 printed digits
    block_steps = set(read_chunk_file(tmp_path / "chunks.1.txt").steps.tolist())
    assert block_steps == {f.step for f in frames}  # one sample per block: step 0 too
    binner = ProfileBinner(
        frames,
        bin_width=2 * p["bin_width"],
        z_max=2 * p["bin_zmax"],
        masses={1: 1.0, 2: p["density_ratio"]},
        n_blocks=3,
    ).run()
    both = binner.results.table.merge(table, on="z", suffixes=("_dump", "_chunk"))
    assert len(both) >= 40
    both = both[both["count1_chunk"] + both["count2_chunk"] > 0]  # empty bins: NaN vs 0
    for col in ("n1", "n2", "ux", "ux1"):
        np.testing.assert_allclose(
            both[f"{col}_chunk"], both[f"{col}_dump"], rtol=1e-6, atol=1e-9, err_msg=col
        )
    # T from the chunk moments is <v^2> - <v>^2 of 10-digit numbers: where the variance is
    # 1e-5 of <v^2> (slow top bins) the cancellation leaves ~1e-5 relative, hence 1e-4
    for col in ("T1", "T2", "T"):
        np.testing.assert_allclose(
            both[f"{col}_chunk"], both[f"{col}_dump"], rtol=1e-4, atol=1e-9, err_msg=col
        )
    # the mean flow is down the slope
    bulk = table["count1"] + table["count2"] > 5
    assert table.loc[bulk, "ux"].mean() > 0


def test_lattice_filling_and_rsa_base(tmp_path):
    p, _, log = run_chute(
        tmp_path,
        n1=120,
        n2=80,
        radius_ratio=0.5,
        fill_method="lattice",
        base_method="rsa",
        t_settle=0.3,
        t_kick=0.1,
        dump_interval=0.1,
    )
    m = re.search(r"inserted: (\d+) type 1 \(expected (\d+)\), (\d+) type 2", log)
    assert m and (int(m[1]), int(m[3])) == (120, 80)
    frame = next(iter(read_frames(tmp_path / "prod.dump")))
    assert set(np.round(frame.radius[frame.types == 2], 6)) == {0.25}  # d2 = R d1 = 0.5
    assert set(np.round(frame.radius[frame.types == 3], 6)) == {0.125}  # base d = 1/4 (size case)
    # RSA monolayer of d = 0.25 beads: area fraction near the RSA jamming limit 0.547
    n_base = np.count_nonzero(frame.types == 3)
    assert 0.45 < n_base * math.pi * 0.125**2 / (10 * 14) < 0.548


def test_failed_insertion_stops_the_run(tmp_path):
    p = chute_params(seed=2, files=FILES, n1=400, n2=400, base_method="rsa")
    p["fill_zhi"] = p["fill_zlo"] + 2.0  # room for far fewer than 800 spheres
    render_input("chute.in.j2", p, tmp_path / "in.chute")
    with pytest.raises(LammpsError, match=r"ERROR: inserted \d+ \+ \d+ particles, expected 400"):
        run_lammps(tmp_path / "in.chute", tmp_path / "log.lammps", workdir=tmp_path)


def test_tiny_hertz_chute_runs(tmp_path):
    # gran/hertz/history, Kn matched to the Hooke k = 1e4 at overlap 1e-3 d (docs/theory.md §8.2),
    # gamma_n calibrated to e = 0.7 at v* = 0.3
    from lammps_inputs import contact

    k_hertz = contact.hertz_stiffness_matching_hooke(1.0e4, 0.25, 1.0e-3)
    p, _, log = run_chute(
        tmp_path,
        n1=100,
        n2=100,
        density_ratio=0.5,
        model="hertz",
        k_n=k_hertz,
        v_ref=0.3,
        t_settle=0.3,
        t_kick=0.1,
        dump_interval=0.1,
    )
    assert "pair_style      gran/hertz/history" in log
    assert p["restitution_1_1"] == pytest.approx(0.7, abs=1e-4)
    # the lighter pair is more elastic at the same speed (docs/theory.md §11)
    assert p["restitution_2_2"] > p["restitution_1_1"] > p["restitution_1_base"]
    assert re.search(r"inserted: 100 type 1 \(expected 100\), 100 type 2", log)


@pytest.mark.parametrize("boundary", ["p p fm", "p p f"])
def test_a_grain_thrown_over_the_top_is_kept(tmp_path, boundary):
    # one grain launched at 30 sqrt(g d) rises ~30 d in the first time unit, far above the box
    # top (lz ~ 10 d): with the shrink-wrapped top (fm) the run finishes with every grain; the
    # fixed top of the previous inputs (f) loses it and LAMMPS stops ("Lost atoms")
    p = chute_params(
        seed=4,
        files=FILES,
        n1=40,
        n2=40,
        lx=5.0,
        ly=5.0,
        t_settle=0.5,
        t_kick=0.5,
        dump_interval=0.5,
    )
    end = end_step(p, 0.5)
    text = render_string("chute.in.j2", p)
    assert "boundary        p p fm\n" in text
    text = text.replace("boundary        p p fm\n", f"boundary        {boundary}\n")
    text = text.replace(
        "# ---------------------------------------------------------------- settle",
        'if "${resume} == 0" then "set atom 50 vz 30.0"\n# ---- settle',
    )
    (tmp_path / "in.chute").write_text(text)
    run = lambda: run_lammps(  # noqa: E731
        tmp_path / "in.chute",
        tmp_path / "log.lammps",
        workdir=tmp_path,
        variables={"end_step": end},
    )
    if boundary == "p p f":
        with pytest.raises(LammpsError, match="Lost atoms"):
            run()
        return
    run()
    frames = list(read_frames(tmp_path / "prod.dump"))
    last = frames[-1]
    assert np.count_nonzero(last.types == 1) + np.count_nonzero(last.types == 2) == 80
    assert last.pos[:, 2].max() > 2 * p["lz"]  # the grain is far above the initial box top
    # and the box grew with it (shrink-wrapping follows at each neighbour-list rebuild)
    assert last.box[2, 1] > 2 * p["lz"]
