"""Invariant and detailed-balance tests of the hard-sphere Monte Carlo (hardspheres.mc).

Sources: docs/theory.md §6 (acceptance rules, Eqs. 56a-b, and the non-interacting-gas check);
house style §13-14 (invariants at start and end; kernels against a slow NumPy reference).
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from granseg import cells as C
from hardspheres import _mc_kernels as K
from hardspheres.mc import _cell_grid, count_overlaps, initial_lattice, run_mc


# --------------------------------------------------------------------------- helpers
def read_frames(path):
    """Minimal reader of the dump text written by granseg.frames.write_frame (test-local)."""
    frames = []
    with open(path) as fh:
        lines = fh.read().splitlines()
    i = 0
    while i < len(lines):
        assert lines[i] == "ITEM: TIMESTEP"
        step = int(lines[i + 1])
        n = int(lines[i + 3])
        box = np.array([[float(v) for v in lines[i + 5 + k].split()] for k in range(3)])
        cols = lines[i + 8].split()[2:]
        data = np.array([[float(v) for v in ln.split()] for ln in lines[i + 9 : i + 9 + n]])
        frames.append({"step": step, "box": box, **{c: data[:, k] for k, c in enumerate(cols)}})
        i += 9 + n
    return frames


def numpy_overlap_pairs(pos, radius, box_l, rel_tol=0.0):
    """Slow obvious reference: all pairs, minimum image in x and y."""
    d = pos[:, None, :] - pos[None, :, :]
    d[..., :2] -= box_l * np.round(d[..., :2] / box_l)
    r2 = (d**2).sum(-1)
    sig = radius[:, None] + radius[None, :]
    iu = np.triu_indices(len(pos), 1)
    return int(np.count_nonzero(r2[iu] < (sig[iu] * (1.0 - rel_tol)) ** 2))


def random_packing(n, radii_choices, box_l, lid, rng):
    """Random sequential addition of non-overlapping spheres (slow, for small n)."""
    pos = np.empty((0, 3))
    rad = np.empty(0)
    while len(pos) < n:
        r = rng.choice(radii_choices)
        p = np.array([rng.uniform(0, box_l), rng.uniform(0, box_l), rng.uniform(r, lid - r)])
        if len(pos):
            d = pos - p
            d[:, :2] -= box_l * np.round(d[:, :2] / box_l)
            if np.any((d**2).sum(1) < (rad + r) ** 2):
                continue
        pos = np.vstack([pos, p])
        rad = np.append(rad, r)
    return pos, rad


BASE = dict(
    n1=30,
    n2=30,
    radius_ratio=0.6,
    density_ratio=2.0,
    temperature=1.0,
    box_width=10.0,
    lid_height=30.0,
    equilibration_sweeps=100,
    production_sweeps=200,
    frame_interval=20,
    checkpoint_interval=50,
    swap_fraction=0.2,
    target_acceptance=0.4,
    seed=11,
    progress=False,
)


def _run(tmp_path, name, **over):
    kw = {**BASE, **over}
    d = tmp_path / name
    meta = run_mc(d / "frames.dump", d / "meta.json", **kw)
    return d, meta


# --------------------------------------------------------------------------- kernels
@pytest.mark.parametrize("box_l", [9.0, 4.5])  # 4.5: 2 cells per periodic axis (< 3)
def test_overlap_query_matches_numpy_reference(box_l):
    rng = np.random.default_rng(3)
    lid = 7.0
    pos, rad = random_packing(40 if box_l > 5 else 8, [1.0, 0.45], box_l, lid, rng)
    grid = _cell_grid(box_l, lid, 1.0, len(pos))
    n = len(pos)
    cells = C.empty_cells(grid, n)
    C.build(grid, cells, pos)
    disagreements = 0
    hits = 0
    for _ in range(3000):
        q = np.array([rng.uniform(0, box_l), rng.uniform(0, box_l), rng.uniform(0, lid)])
        rq = float(rng.choice([1.0, 0.45]))
        skip = int(rng.integers(n))
        d = pos - q
        d[:, :2] -= box_l * np.round(d[:, :2] / box_l)
        ref = (d**2).sum(1) < (rad + rq) ** 2
        ref[skip] = False
        got = C.sphere_overlaps(q[0], q[1], q[2], rq, skip, skip, pos, rad, grid, cells, box_l)
        disagreements += got != bool(ref.any())
        hits += got
    # exact agreement: both are the same inequality on the same doubles
    assert disagreements == 0
    assert 100 < hits < 2900  # the sample contains both outcomes, so the test can fail
    # the all-pairs kernel counts exactly what NumPy counts, also with overlaps present
    assert K.count_overlaps_bruteforce(pos, rad, box_l) == 0
    bad = pos.copy()
    bad[1] = bad[0] + np.array([0.3, 0.0, 0.0])
    bad[2] = [box_l - 0.3, 1.5, 3.5]  # overlaps particle 3 across the periodic boundary
    bad[3] = [0.2, 1.5, 3.5]
    assert count_overlaps(bad, rad, box_l) == numpy_overlap_pairs(bad, rad, box_l) >= 1


def test_swap_is_rejected_when_the_large_sphere_would_overlap_or_cross_the_floor():
    # Two large (species 1: i, b) and two small (species 2, R = 0.3: k, k2) spheres.
    # k rests on the floor (z = 0.3): a large sphere put there would cut the floor.
    # k2 hovers 1.5 below b: a large sphere put at k2's spot would overlap b (1.5 < 2), so
    # the pair (i, k2) is refused by the overlap check; (b, k2) exchanges two touching-free
    # neighbours whose distance is unchanged, so it is the only legal swap, 1 pair of 4.
    box_l, lid = 12.0, 12.0
    pos = np.array(
        [
            [6.0, 6.0, 6.0],  # i, species 1
            [2.0, 2.0, 6.5],  # b, species 1
            [9.0, 9.0, 0.3],  # k, species 2, on the floor
            [2.0, 2.0, 5.0],
        ]
    )  # k2, species 2, below b
    species = np.array([0, 0, 1, 1], dtype=np.int64)
    radius = np.array([1.0, 1.0, 0.3, 0.3])
    assert count_overlaps(pos, radius, box_l) == 0
    grid = _cell_grid(box_l, lid, 1.0, 4)
    cells = C.empty_cells(grid, 4)
    C.build(grid, cells, pos)
    stats = np.zeros(K.N_STATS, dtype=np.int64)
    before = pos.copy()
    # delta = 0: displacements change nothing; T = 1e6: Boltzmann factors are ~1
    system = K.MCSystem(
        pos,
        radius,
        species,
        np.array([1.0, 0.027]),
        np.zeros(2),
        np.array([0, 1], dtype=np.int64),
        np.array([2, 3], dtype=np.int64),
    )
    K.mc_sweeps(
        system,
        K.MCBox(box_l, lid, 1e6, 0.99),
        grid,
        cells,
        2000,
        np.random.default_rng(0),
        stats,
        np.zeros(1),
        np.empty((2000, 2)),
    )
    assert np.array_equal(pos[0], before[0]) and np.array_equal(pos[2], before[2])
    assert {tuple(pos[1]), tuple(pos[3])} == {tuple(before[1]), tuple(before[3])}
    assert count_overlaps(pos, radius, box_l) == 0
    trials = stats[K.ST_SWAP_TRIAL]
    rate = stats[K.ST_SWAP_ACC] / trials
    assert trials > 7500  # ~0.99 * 4 * 2000
    # only (b, k2) is legal: rate 1/4; binomial sd = sqrt(3/16/7900) = 0.005, 5 sd allowed
    assert abs(rate - 0.25) < 0.025


# --------------------------------------------------------------------------- invariants
def test_initial_lattice_is_valid_and_seeded():
    rng = np.random.default_rng(0)
    pos, species = initial_lattice(300, 300, 0.7, 50.0, 100.0, rng)
    radius = np.where(species == 0, 1.0, 0.7)
    assert count_overlaps(pos, radius, 50.0) == 0
    assert np.all(pos[:, 2] >= radius) and np.all(pos[:, 2] <= 100.0 - radius)
    assert np.count_nonzero(species == 0) == 300
    pos2, species2 = initial_lattice(300, 300, 0.7, 50.0, 100.0, np.random.default_rng(0))
    assert np.array_equal(species, species2) and np.array_equal(pos, pos2)
    with pytest.raises(ValueError, match="lid_height"):
        initial_lattice(300, 300, 1.0, 10.0, 14.0, rng)  # 600 spheres need 24 layers of 25


def test_dense_run_never_overlaps(tmp_path):
    # dense bed: T = 0.3 packs 80 large + 80 small spheres (R = 0.5) into the bottom of an
    # 8.5 x 8.5 box; swaps on (unequal sizes). Every frame is checked, not just the end state.
    d, meta = _run(
        tmp_path,
        "dense",
        n1=80,
        n2=80,
        radius_ratio=0.5,
        density_ratio=1.0,
        temperature=0.3,
        box_width=8.5,
        lid_height=45.0,
        equilibration_sweeps=300,
        production_sweeps=300,
        frame_interval=10,
        swap_fraction=0.3,
    )
    frames = read_frames(d / "frames.dump")
    assert len(frames) == 30 == meta["n_frames"]
    nu_max = 0.0
    for fr in frames:
        pos = np.column_stack([fr["x"], fr["y"], fr["z"]])
        # written with 10 significant digits: allow 1e-8 relative round-off at contact
        assert numpy_overlap_pairs(pos, fr["radius"], 8.5, rel_tol=1e-8) == 0
        assert np.all(fr["z"] >= fr["radius"] * (1 - 1e-9))
        assert np.all((fr["x"] >= 0) & (fr["x"] < 8.5) & (fr["y"] >= 0) & (fr["y"] < 8.5))
        low = fr["z"] < 4.0
        nu_max = max(nu_max, 4 / 3 * math.pi * np.sum(fr["radius"][low] ** 3) / (8.5 * 8.5 * 4.0))
    assert nu_max > 0.35  # the bed really is dense (else the test checks little)
    assert meta["overlap_checks_passed"] == ["start", "end"]
    assert meta["acceptance_production"]["swap"] > 0.0
    assert not meta["lid_reached"]
    # displacement acceptance near the target (tuned during equilibration; 0.1 = tuning noise
    # over 300 sweeps of a dense bed)
    for s in ("displacement_1", "displacement_2"):
        assert abs(meta["acceptance_production"][s] - 0.4) < 0.1


def _barometric_mean(lam, h):
    # truncated exponential on [0, h]: <u> = lam - h / (exp(h/lam) - 1)
    return lam - h / math.expm1(h / lam)


def test_detailed_balance_barometric_profile(tmp_path):
    # docs/theory.md §6: non-interacting particles give <z> - R_i = T/m_i per species.
    # Near-ideal: 50 + 50 spheres in a 400 x 400 box, near-floor packing fraction ~7e-4, so
    # excluded-volume corrections to <z> are ~1e-3 relative, below the statistical error.
    # m2 = rho R^3 = 4 * 0.5^3 = 0.5, T = 2: scale heights 2 and 4. swap_fraction = 0.5 makes
    # half the trials swaps, so a wrong swap acceptance (Eq. 56b) would shift both means.
    T, H = 2.0, 40.0
    # the lid is included exactly in the expected value, so it may be reached (warning)
    with pytest.warns(RuntimeWarning, match="lid"):
        _, meta = _run(
            tmp_path,
            "gas",
            n1=50,
            n2=50,
            radius_ratio=0.5,
            density_ratio=4.0,
            temperature=T,
            box_width=400.0,
            lid_height=H,
            equilibration_sweeps=500,
            production_sweeps=40000,
            frame_interval=40000,
            checkpoint_interval=100000,
            swap_fraction=0.5,
        )
    m = meta["masses"]
    R = meta["radii"]
    assert m == [1.0, 0.5]
    mean = meta["mean_height_production"]
    se = meta["mean_height_production_se"]
    for s in range(2):
        lam = T / m[s]
        expected = R[s] + _barometric_mean(lam, H - 2 * R[s])
        rel_se = se[s] / expected
        assert rel_se < 0.004  # enough statistics for the check to mean something
        # 4 block standard errors (20 blocks), plus 1e-3 relative for excluded volume
        assert abs(mean[s] - expected) < 4 * se[s] + 1e-3 * expected, (s, mean[s], expected)
    assert meta["trials_production"]["swap"] > 1e6
    assert 0.05 < meta["acceptance_production"]["swap"] < 0.95


def test_lid_reached_is_reported(tmp_path):
    with pytest.warns(RuntimeWarning, match="lid"):
        _, meta = _run(
            tmp_path, "lid", n1=20, n2=0, temperature=10.0, lid_height=8.0, box_width=12.0
        )
    assert meta["lid_reached"] and meta["highest_top"] > 8.0 - 2.0
    assert meta["warning"]


# --------------------------------------------------------------------------- reproducibility
def test_same_seed_gives_identical_frames(tmp_path):
    # progress on vs off changes how sweeps are chunked between kernel calls, not the chain
    da, ma = _run(tmp_path, "a", progress=True)
    db, mb = _run(tmp_path, "b")
    dc, _ = _run(tmp_path, "c", seed=12)
    a = (da / "frames.dump").read_bytes()
    assert a == (db / "frames.dump").read_bytes()
    assert a != (dc / "frames.dump").read_bytes()
    assert ma["delta_final"] == mb["delta_final"]
    assert ma["seed"] == 11 and json.loads((da / "meta.json").read_text())["seed"] == 11
    assert not (da / "frames.dump.partial").exists() and not (da / "frames.dump.ckpt").exists()


@pytest.mark.parametrize("stop", [70, 260])  # mid-tuning in equilibration; in production
def test_resume_after_interruption_is_identical(tmp_path, stop):
    ref, _ = _run(tmp_path, "ref", production_sweeps=300)
    d = tmp_path / "cut"
    kw = {**BASE, "production_sweeps": 300}
    out = run_mc(d / "frames.dump", d / "meta.json", _stop_after_sweeps=stop, **kw)
    assert out == {"stopped_at_sweep": stop}
    assert (d / "frames.dump.ckpt").exists() and not (d / "frames.dump").exists()
    meta = run_mc(d / "frames.dump", d / "meta.json", **kw)
    last_ckpt = (stop // BASE["checkpoint_interval"]) * BASE["checkpoint_interval"]
    assert meta["resumed_from_sweep"] == last_ckpt
    assert (d / "frames.dump").read_bytes() == (ref / "frames.dump").read_bytes()
    assert not (d / "frames.dump.ckpt").exists()


def test_checkpoint_with_other_parameters_is_ignored(tmp_path):
    ref, _ = _run(tmp_path, "ref")
    d = tmp_path / "cut"
    run_mc(
        d / "frames.dump", d / "meta.json", _stop_after_sweeps=160, **{**BASE, "temperature": 2.0}
    )
    with pytest.warns(RuntimeWarning, match="temperature"):
        meta = run_mc(d / "frames.dump", d / "meta.json", **BASE)
    assert meta["resumed_from_sweep"] is None
    assert (d / "frames.dump").read_bytes() == (ref / "frames.dump").read_bytes()


def test_resume_after_sigkill(tmp_path):
    kw = {
        **BASE,
        "n1": 60,
        "n2": 60,
        "box_width": 14.0,
        "lid_height": 50.0,
        "equilibration_sweeps": 200,
        "production_sweeps": 30000,
        "frame_interval": 1000,
        "checkpoint_interval": 500,
    }
    d = tmp_path / "killed"
    script = textwrap.dedent(f"""
        from hardspheres.mc import run_mc
        run_mc({str(d / "frames.dump")!r}, {str(d / "meta.json")!r}, **{kw!r})
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], env=os.environ.copy())
    ckpt = d / "frames.dump.ckpt"
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if ckpt.exists() and (d / "frames.dump.partial").stat().st_size > 0:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the child finished before it could be killed"
        time.sleep(0.1)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert ckpt.exists() and not (d / "frames.dump").exists()
    meta = run_mc(d / "frames.dump", d / "meta.json", **kw)
    assert meta["resumed_from_sweep"] is not None and meta["resumed_from_sweep"] > 0
    ref = tmp_path / "ref"
    run_mc(ref / "frames.dump", ref / "meta.json", **kw)
    assert (d / "frames.dump").read_bytes() == (ref / "frames.dump").read_bytes()


# --------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "arg, value, exc",
    [
        ("n1", -1, ValueError),
        ("n2", 1.5, TypeError),
        ("n1", True, TypeError),
        ("radius_ratio", 0.0, ValueError),
        ("radius_ratio", float("nan"), ValueError),
        ("density_ratio", -1.0, ValueError),
        ("temperature", 0.0, ValueError),
        ("temperature", float("inf"), ValueError),
        ("box_width", 3.0, ValueError),
        ("lid_height", 1.5, ValueError),
        ("equilibration_sweeps", -1, ValueError),
        ("production_sweeps", 0, ValueError),
        ("frame_interval", 0, ValueError),
        ("frame_interval", 500, ValueError),
        ("checkpoint_interval", 0, ValueError),
        ("swap_fraction", 1.0, ValueError),
        ("swap_fraction", -0.1, ValueError),
        ("target_acceptance", 0.0, ValueError),
        ("target_acceptance", 1.0, ValueError),
        ("seed", -3, ValueError),
        ("seed", "7", TypeError),
        ("progress", 1, TypeError),
    ],
)
def test_bad_arguments_are_named(tmp_path, arg, value, exc):
    with pytest.raises(exc, match=arg):
        run_mc(tmp_path / "f.dump", tmp_path / "m.json", **{**BASE, arg: value})
    assert not (tmp_path / "f.dump").exists()


def test_impossible_packing_is_refused(tmp_path):
    with pytest.raises(ValueError, match="lid_height"):  # nu = 0.84 of the box
        run_mc(
            tmp_path / "f.dump",
            tmp_path / "m.json",
            **{**BASE, "n1": 200, "n2": 0, "box_width": 10.0, "lid_height": 10.0},
        )
    with pytest.raises(ValueError, match="lid_height"):  # nu < 0.5 but the lattice is too tall
        run_mc(
            tmp_path / "f.dump",
            tmp_path / "m.json",
            **{**BASE, "n1": 100, "n2": 0, "box_width": 10.0, "lid_height": 10.5},
        )
    with pytest.raises(ValueError, match="meta_path"):
        run_mc(tmp_path / "f.dump", tmp_path / "f.dump", **BASE)


def test_metadata_records_everything(tmp_path):
    d, meta = _run(tmp_path, "meta")
    on_disk = json.loads((d / "meta.json").read_text())
    assert on_disk == json.loads(json.dumps(meta))
    for key in (
        "n1",
        "n2",
        "radius_ratio",
        "density_ratio",
        "temperature",
        "box_width",
        "lid_height",
        "equilibration_sweeps",
        "production_sweeps",
        "frame_interval",
        "checkpoint_interval",
        "swap_fraction",
        "target_acceptance",
        "seed",
    ):
        assert key in meta["parameters"]
    assert set(meta["versions"]) >= {"numpy", "numba", "granseg"}
    assert meta["moves_per_s"] > 0 and meta["highest_top"] < BASE["lid_height"]
    assert len(meta["delta_final"]) == 2
    frames = read_frames(d / "frames.dump")
    assert [f["step"] for f in frames] == meta["frame_steps"] == list(range(120, 301, 20))
    assert np.array_equal(frames[0]["id"], np.arange(1, 61))
    assert set(frames[0]["type"].tolist()) == {1.0, 2.0}
    assert np.allclose(frames[0]["box"], [[0, 10], [0, 10], [0, 30]])
    # types never change (swaps exchange positions) and radii follow the types
    r = np.where(frames[0]["type"] == 1, 1.0, 0.6)
    assert all(np.array_equal(f["radius"], r) for f in frames)
