"""Profile binning: exact slab volumes, lattices of known packing, barometric and sheared data."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import fixed_quad

from analysis.observables.profiles import (
    PROFILE_COLUMNS,
    ProfileBinner,
    bin_profiles,
    read_profiles,
    slab_volume_profile,
    sphere_slab_volume,
)
from granseg.frames import Frame, write_frame

# -- sphere-slab intersection ---------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(zc=st.floats(-3, 3), r=st.floats(0.05, 2.0), lo=st.floats(-4, 4), w=st.floats(0, 4))
def test_sphere_slab_volume_matches_quadrature_of_cross_sections(zc, r, lo, w):
    hi = lo + w
    a, b = max(lo, zc - r), min(hi, zc + r)
    # Gauss-Legendre over the disc areas pi (R^2 - (z - zc)^2): 5 points integrate polynomials
    # up to degree 9 exactly, so the difference is round-off (1e-12 of the sphere's volume)
    area = lambda z: np.pi * (r * r - (z - zc) ** 2)  # noqa: E731
    ref = fixed_quad(area, a, b, n=5)[0] if b > a else 0.0
    assert abs(sphere_slab_volume(zc, r, lo, hi) - ref) <= 1e-12 * (4 / 3) * np.pi * r**3


def test_slab_volumes_sum_to_total_sphere_volume():
    rng = np.random.default_rng(4)
    z = rng.uniform(2, 18, 500)
    r = rng.choice([1.0, 0.7, 0.5], 500)
    for width in (0.1, 0.37, 1.0, 3.0):
        n_bins = int(np.ceil(20 / width))
        v = slab_volume_profile(z, r, 0.0, width, n_bins)
        total = np.sum(4 / 3 * np.pi * r**3)
        assert abs(v.sum() / total - 1) < 1e-12  # telescoping sum: round-off only
        assert np.all(v >= -1e-15)


# -- lattices of known packing fraction -----------------------------------------------------


def _lattice(kind: str, cells: int, layers: int, R: float = 1.0):
    """Touching spheres: simple cubic (a = 2R) or FCC with a [001] axis (a = 2 sqrt(2) R)."""
    if kind == "sc":
        a, basis = 2 * R, np.array([[0, 0, 0]])
    else:
        a = 2 * np.sqrt(2) * R
        basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    zcells = layers if kind == "sc" else layers // 2
    g = np.stack(
        np.meshgrid(np.arange(cells), np.arange(cells), np.arange(zcells), indexing="ij"), -1
    ).reshape(-1, 3)
    pos = ((g[:, None, :] + basis[None]) * a).reshape(-1, 3)
    pos[:, 2] += R  # bottom layer touches z = 0
    n = len(pos)
    box = np.array([[0, cells * a], [0, cells * a], [0, zcells * a + 2 * R]])
    frame = Frame(
        step=0,
        box=box,
        ids=np.arange(1, n + 1),
        types=1 + np.arange(n) % 2,
        radius=np.full(n, R),
        pos=pos,
    )
    period = a if kind == "sc" else a / 2  # layer spacing along z
    return frame, a, period


@pytest.mark.parametrize(
    "kind, packing, per_cell",
    [
        ("sc", np.pi / 6, 1),  # 0.5236
        ("fcc", np.pi / (3 * np.sqrt(2)), 4),  # 0.7405
    ],
)
def test_lattice_volume_fraction_and_density(kind, packing, per_cell):
    R = 1.0
    frame, a, period = _lattice(kind, cells=4, layers=12, R=R)
    q = 8  # bins per layer period (commensurate)
    dz = period / q
    z_top = frame.pos[:, 2].max() + R
    b = ProfileBinner(
        [frame, frame], bin_width=dz, z_max=z_top, n_blocks=2, masses={1: 1.0, 2: 1.0}
    ).run()
    res = b.results
    area = (4 * a) ** 2
    # all sphere volume is counted: sum over bins of nu * V_slab = N 4 pi R^3/3 (round-off)
    total = res.nu.sum() * area * dz
    assert abs(total / (len(frame.ids) * 4 / 3 * np.pi * R**3) - 1) < 1e-12
    # interior window of 4 whole periods, R + a/2 away from both ends: nu averages to the
    # lattice packing fraction, and centre counting to the lattice number density
    z0 = R + a
    lo = int(round(z0 / dz))
    window = slice(lo, lo + 4 * q)
    assert abs(res.nu[window].mean() - packing) < 1e-12
    n_tot = res.n[1][window] + res.n[2][window]
    assert abs(n_tot.mean() - per_cell / a**3) < 1e-12
    # layering: nu varies within a period and repeats exactly from one period to the next
    nu = res.nu[window].reshape(4, q)
    assert nu.max() - nu.min() > 0.05
    np.testing.assert_allclose(nu, np.broadcast_to(nu[0], nu.shape), atol=1e-12)
    assert np.all(res.nu_se[window] == 0)  # identical frames: zero block scatter


def test_base_beads_only_in_nu_when_asked():
    rng = np.random.default_rng(5)
    n, nb = 200, 100
    pos = np.column_stack(
        [
            rng.uniform(0, 10, n + nb),
            rng.uniform(0, 10, n + nb),
            np.r_[rng.uniform(2, 8, n), np.zeros(nb)],
        ]
    )
    types = np.r_[rng.integers(1, 3, n), np.full(nb, 3)]
    radius = np.where(types == 3, 0.5, 1.0)
    f = Frame(
        step=0,
        box=np.array([[0, 10.0], [0, 10], [-1, 20]]),
        ids=np.arange(n + nb),
        types=types,
        radius=radius,
        pos=pos,
    )
    kw = dict(bin_width=0.25, z_max=10.0, z_origin=-1.0, n_blocks=2, masses={1: 1, 2: 0.5})
    r12 = ProfileBinner([f, f], **kw).run().results
    r123 = ProfileBinner([f, f], nu_species=(1, 2, 3), **kw).run().results
    beads = slab_volume_profile(pos[n:, 2], radius[n:], -1.0, 0.25, r12.nu.size) / (100 * 0.25)
    np.testing.assert_allclose(r123.nu - r12.nu, beads, atol=1e-14)
    assert abs(beads.sum() * 100 * 0.25 - nb * 4 / 3 * np.pi * 0.125) < 1e-10
    assert r12.counts[1].sum() + r12.counts[2].sum() == 2 * n  # beads never counted


# -- barometric sample through the dump file ------------------------------------------------


def _check_pulls(pull):
    """Pulls (estimate - truth)/SE of independent bins: chi^2 per bin and the largest one.

    Block SEs from 20-40 blocks make pulls t-distributed (19-39 dof): for 10-20 bins
    mean(pull^2) has mean ~1.1 and sd ~0.5, so mean(pull^2) < 3 and max |pull| < 5 fail with
    probability below 1 %.
    """
    pull = np.asarray(pull, dtype=float)
    assert np.mean(pull**2) < 3.0, pull
    assert np.max(np.abs(pull)) < 5, pull


def _wls_slope(z, y, se):
    w = 1 / se**2
    zw = np.sum(w * z) / w.sum()
    slope = np.sum(w * (z - zw) * y) / np.sum(w * (z - zw) ** 2)
    slope_se = 1 / np.sqrt(np.sum(w * (z - zw) ** 2))
    icpt = np.sum(w * (y - slope * z)) / w.sum()
    chi2 = np.sum(w * (y - icpt - slope * z) ** 2) / (len(z) - 2)
    return slope, slope_se, chi2


def test_barometric_sample_slopes(tmp_path):
    # ideal gas in gravity (docs/theory.md §2, Eqs. 14-16): n_i ∝ exp(-m_i z/T); heights above the
    # floor contact R are exponential with scale T/m_i
    T, masses, n_per, n_frames = 1.0, {1: 1.0, 2: 0.5}, 1500, 40
    rng = np.random.default_rng(6)
    path = tmp_path / "baro.dump"
    with open(path, "w") as fh:
        for k in range(n_frames):
            types = np.repeat([1, 2], n_per)
            z = 1.0 + rng.exponential(T / np.where(types == 1, masses[1], masses[2]))
            pos = np.column_stack([rng.uniform(0, 20, 2 * n_per), rng.uniform(0, 20, 2 * n_per), z])
            order = rng.permutation(2 * n_per)
            write_frame(
                fh,
                Frame(
                    step=k,
                    box=np.array([[0, 20.0], [0, 20], [0, 200]]),
                    ids=order + 1,
                    types=types[order],
                    radius=np.ones(2 * n_per),
                    pos=pos[order],
                ),
            )
    df = bin_profiles(
        path,
        tmp_path / "p.csv",
        tmp_path / "p.json",
        bin_width=0.5,
        z_max=11.0,
        masses=masses,
        n_blocks=40,
        z_origin=1.0,
        meta={"case": "baro"},
    )
    # frames are independent draws, so one frame per block is legitimate; 40 blocks keep the
    # SE estimates (and the weights of the fits below) within ~11 %
    for s in (1, 2):
        ok = df[f"count{s}"] >= 200  # bins with a usable count
        y = np.log(df[f"n{s}"][ok])
        slope, se, chi2 = _wls_slope(
            df["z"][ok].to_numpy(), y.to_numpy(), (df[f"n{s}_se"] / df[f"n{s}"])[ok].to_numpy()
        )
        assert abs(slope - (-masses[s] / T)) < 3 * se, (s, slope, se)
        assert 0.2 < chi2 < 3.0  # block SEs consistent with the scatter
        # number density is absolute: n(z) = N/(A T/m) exp(-m (z-1)/T) for z >= 1
        z = df["z"][ok].to_numpy()
        lam = masses[s] / T
        bin_avg = np.sinh(lam * 0.25) / (lam * 0.25)  # mean of exp over a bin
        expect = n_per * lam / 400 * np.exp(-lam * (z - 1)) * bin_avg
        _check_pulls((df[f"n{s}"][ok] - expect) / df[f"n{s}_se"][ok])
    ok = (df["count1"] >= 200) & (df["count2"] >= 200)
    slope, se, _ = _wls_slope(
        df["z"][ok].to_numpy(), df["ln_ratio"][ok].to_numpy(), df["ln_ratio_se"][ok].to_numpy()
    )
    assert abs(slope - (-(masses[1] - masses[2]) / T)) < 3 * se  # Eq. 21-22
    # the sidecar and read_profiles
    meta = json.loads((tmp_path / "p.json").read_text())
    assert meta["case"] == "baro" and meta["frames_used"] == n_frames
    assert meta["frames_discarded"] == 0 and meta["bin_width"] == 0.5
    assert meta["versions"]["granseg"] is not None
    back = read_profiles(tmp_path / "p.csv")
    np.testing.assert_allclose(back["n1"], df["n1"], rtol=1e-9)
    assert back.attrs["meta"]["frames_total"] == n_frames
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporary files
    assert set(
        ("z", "n1", "n2", "n1_se", "n2_se", "nu", "nu_se", "ln_ratio", "ln_ratio_se")
    ) <= set(df.columns)
    assert "T" not in df.columns  # no velocities in an MC-like dump


def test_read_profiles_rejects_a_table_without_required_columns(tmp_path):
    pd.DataFrame({"z": [1.0], "n1": [0.1]}).to_csv(tmp_path / "bad.csv", index=False)
    with pytest.raises(ValueError, match="missing columns"):
        read_profiles(tmp_path / "bad.csv")


# -- sheared Maxwellian: granular temperature about the local mean --------------------------


def _sheared_frames(n_frames, n, shear, T, masses, rng, H=10.0):
    frames = []
    for k in range(n_frames):
        types = rng.integers(1, 3, n)
        m = np.where(types == 1, masses[1], masses[2])
        z = rng.uniform(0, H, n)
        pos = np.column_stack([rng.uniform(0, 10, n), rng.uniform(0, 10, n), z])
        vel = rng.normal(size=(n, 3)) * np.sqrt(T / m)[:, None]
        vel[:, 0] += shear * z + 0.3  # u_x(z) = 0.3 + shear z
        frames.append(
            Frame(
                step=k,
                box=np.array([[0, 10.0], [0, 10], [0, 50]]),
                ids=np.arange(n),
                types=types,
                radius=np.ones(n),
                pos=pos,
                vel=vel,
            )
        )
    return frames


def test_granular_temperature_removes_the_local_mean_flow():
    T, masses, shear, dz = 1.0, {1: 1.0, 2: 0.5}, 2.0, 1.0
    rng = np.random.default_rng(7)
    frames = _sheared_frames(20, 5000, shear, T, masses, rng)
    res = ProfileBinner(frames, bin_width=dz, z_max=10.0, masses=masses, n_blocks=20).run()
    r = res.results
    # within a bin u_x still varies by shear*(z - z_c): that adds m shear^2 dz^2/36 to T_i
    # (uniform heights: variance dz^2/12 in one of three components); exact for this sample
    bias = {s: masses[s] * shear**2 * dz**2 / 36 for s in (1, 2)}
    for s in (1, 2):
        _check_pulls((r.T_i[s] - (T + bias[s])) / r.T_i_se[s])
        _check_pulls((r.ux_i[s] - (0.3 + shear * r.z)) / r.ux_i_se[s])
    m_mean = (r.counts[1] * masses[1] + r.counts[2] * masses[2]) / (r.counts[1] + r.counts[2])
    _check_pulls((r.T - (T + m_mean * shear**2 * dz**2 / 36)) / r.T_se)
    _check_pulls((r.ux - (0.3 + shear * r.z)) / r.ux_se)
    # the in-bin shear term is resolved: without it the top-to-bottom mean pull is > 5
    assert np.mean((r.T - T) / r.T_se) > 5
    # the mean flow is removed: about zero velocity the "temperature" would exceed T by
    # <m> u_x^2/3, which is 0.42 at the lowest bin and 93 at the top one
    naive_excess = m_mean * (0.3 + shear * r.z) ** 2 / 3
    assert np.all(naive_excess > 20 * r.T_se)
    # block SE of T against the Maxwellian value T sqrt(2/(3 N)) per bin (independent frames);
    # the block estimate from 20 blocks scatters by ~16 %, so a factor 2 either way
    n_bin = r.counts[1] + r.counts[2]
    se_ref = np.sqrt(2 / (3 * n_bin)) * np.mean(r.T)
    assert np.all((r.T_se > 0.5 * se_ref) & (r.T_se < 2 * se_ref))


def test_run_selects_frames_and_blocks():
    rng = np.random.default_rng(8)
    frames = _sheared_frames(12, 50, 0.0, 1.0, {1: 1.0, 2: 0.5}, rng)
    b = ProfileBinner(frames, bin_width=1.0, z_max=10, masses={1: 1.0, 2: 0.5}, n_blocks=2)
    r = b.run(start=2, stop=11, step=3).results
    assert r.steps.tolist() == [2, 5, 8] and r.n_frames == 3
    assert r.observables["step"].tolist() == [2, 5, 8]
    assert np.all(np.isfinite(r.table["T"]))
    for col in r.table.columns:
        assert col in PROFILE_COLUMNS
    with pytest.raises(ValueError, match="n_blocks"):
        ProfileBinner(frames, bin_width=1.0, z_max=10, n_blocks=5).run(start=10)
    with pytest.raises(ValueError, match="masses missing"):
        ProfileBinner(frames, bin_width=1.0, z_max=10, masses={1: 1.0}, n_blocks=2).run()
