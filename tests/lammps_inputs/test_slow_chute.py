"""Slow validations of the DEM chute (``pytest -m slow``): steady-flow stress ratio, stiffness
sensitivity, and the measured e(v) curve of the Hertz model. Each prints its numbers."""

import json
import math

import numpy as np
import pytest

from lammps_inputs import contact
from lammps_inputs.cases import chute_params, collision_params, read_collision_trace
from lammps_inputs.chunks import chunk_profiles, stress_ratio
from lammps_inputs.render import render_input
from lammps_inputs.run import LammpsTimeout, run_lammps

pytestmark = pytest.mark.slow

FILES = {
    "log_file": "log.lammps",
    "dump_file": "prod.dump",
    "chunk_file_1": "chunks.1.txt",
    "chunk_file_2": "chunks.2.txt",
    "restart_file_a": "restart.a",
    "restart_file_b": "restart.b",
    "restart_file_end": "restart.end",
}
BETA = 24.0


def steady_chute(workdir, k_n):
    """1000 grains, rho = 0.5, beta = 24 deg after a 30-unit kick at 30 deg (docs/theory.md §11).

    Runs in LAMMPS segments of at most 9 minutes: a segment that times out is stopped by
    process group and the next call resumes from its newest restart file.
    """
    workdir.mkdir(parents=True, exist_ok=True)
    p = chute_params(
        seed=5,
        files=FILES,
        n1=500,
        n2=500,
        density_ratio=0.5,
        k_n=k_n,
        beta_deg=BETA,
        kick_angle=30.0,
        t_settle=10.0,
        t_kick=30.0,
        dump_interval=5.0,
        sample_interval=0.1,
        restart_interval=50.0,
        bin_width=0.5,
        bin_stress=True,
    )
    render_input("chute.in.j2", p, workdir / "in.chute")
    block = p["dump_every"]
    start = p["steps_settle"] + p["steps_kick"] + block * math.ceil(150.0 / (block * p["dt"]))
    production = block * math.ceil(400.0 / (block * p["dt"]))
    for _segment in range(6):
        try:
            run_lammps(
                workdir / "in.chute",
                workdir / "log.lammps",
                workdir=workdir,
                timeout=540,
                variables={"end_step": start + production},
            )
            break
        except LammpsTimeout:
            continue
    else:
        raise RuntimeError("the steady chute did not finish in 6 segments")
    table = chunk_profiles(
        workdir / "chunks.1.txt",
        workdir / "chunks.2.txt",
        masses=(1.0, 0.5),
        start_step=start,
        n_blocks=10,
    )
    half = start + production // 2
    first = chunk_profiles(
        workdir / "chunks.1.txt",
        workdir / "chunks.2.txt",
        masses=(1.0, 0.5),
        start_step=start,
        end_step=half,
        n_blocks=2,
    )
    second = chunk_profiles(
        workdir / "chunks.1.txt",
        workdir / "chunks.2.txt",
        masses=(1.0, 0.5),
        start_step=half,
        n_blocks=2,
    )
    # the last 100 time units, for the segregation, which is still developing (see
    # test_profiles_do_not_depend_on_stiffness)
    late = chunk_profiles(
        workdir / "chunks.1.txt",
        workdir / "chunks.2.txt",
        masses=(1.0, 0.5),
        start_step=start + production - block * math.ceil(100.0 / (block * p["dt"])),
        n_blocks=2,
    )
    return p, table, first, second, late


def _bed(table):
    n = table["n1"] + table["n2"]  # R1^-3
    nu = n * 4.0 * math.pi / 3.0  # equal sizes: nu = n (4 pi/3) R1^3
    occupied = table["z"][n > 0.2 * n.max()]
    return nu, float(occupied.min()), float(occupied.max())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("steady")
    return {k: steady_chute(root / f"k{int(k)}", k) for k in (1.0e4, 2.0e4)}


def test_stress_ratio_is_tan_beta(runs):
    p, table, first, second, _ = runs[1.0e4]
    nu, z_lo, z_hi = _bed(table)
    # bulk: 2 R1 above the lowest and 3 R1 below the highest occupied bins
    ratio = stress_ratio(table, z_lo + 2.0, z_hi - 3.0)
    bulk = (table["z"] >= z_lo + 2.0) & (table["z"] < z_hi - 3.0)
    report = {
        "stress_ratio": ratio,
        "tan_beta": math.tan(math.radians(BETA)),
        "bulk_z": [z_lo + 2.0, z_hi - 3.0],
        "z": table["z"][bulk].round(2).tolist(),
        "ux": table["ux"][bulk].round(4).tolist(),
        "nu": nu[bulk].round(3).tolist(),
        "T1": table["T1"][bulk].round(5).tolist(),
        "T2": table["T2"][bulk].round(5).tolist(),
        "ux_mean_first_half": float(first["ux"][bulk].mean()),
        "ux_mean_second_half": float(second["ux"][bulk].mean()),
    }
    print("STEADY_CHUTE", json.dumps(report))
    # steady on average: the bulk mean velocity of the two production halves agrees within
    # 15 %. The 24-degree flow has slow fluctuations of ~100 time units (measured: bulk u_x
    # 0.67-1.03 sqrt(g d) during the flow stage, halves differing by up to ~12 %), so a
    # tighter bound would flag fluctuations, a looser one would miss a jam or a runaway
    assert report["ux_mean_second_half"] == pytest.approx(report["ux_mean_first_half"], rel=0.15)
    # issue 5: sigma_xz / sigma_zz = tan(beta) in the bulk within 2 % (momentum balance)
    assert ratio == pytest.approx(math.tan(math.radians(BETA)), rel=0.02)


#: Run-to-run standard deviations of this chute at fixed parameters, from four runs (seeds 5
#: and 6, k_n = 1e4 and 2e4; test_profiles_do_not_depend_on_stiffness has the numbers): the
#: bulk u_x [sqrt(g R1)], the Bagnold-scaled bulk temperature T/(du_x/dz)^2 [-] and the
#: segregation gap z1 - z2 of the last 100 time units [R1].
REALISATION_SD = {"ux": 0.144, "bagnold_T": 0.047, "gap": 0.063}


def _bulk_flow(table, sel):
    """Bulk mean u_x, the shear rate du_x/dz (straight-line fit) and T/(du_x/dz)^2."""
    z, ux = table["z"][sel].to_numpy(), table["ux"][sel].to_numpy()
    shear_rate = float(np.polyfit(z, ux, 1)[0])
    return float(ux.mean()), shear_rate, float(table["T"][sel].mean()) / shear_rate**2


def _gap(table):
    """Segregation gap: mean height of species 1 minus that of species 2 [R1]."""
    z, n1, n2 = (table[c].to_numpy() for c in ("z", "n1", "n2"))
    return float(z @ n1 / n1.sum() - z @ n2 / n2.sum())


def test_profiles_do_not_depend_on_stiffness(runs):
    """The paper's k1 = 1e4 may be per radius or per diameter (docs/theory.md §8.1): doubling
    k_n must leave the segregation, nu and the flow unchanged within the scatter between runs.

    Two runs are not compared bin by bin against the within-run block SEs (10 blocks of 40
    time units): those measure the time fluctuations of one run, not the difference between
    two runs, each with its own base pile (settled with its own dt) and start. Measured
    2026-12-24 with seeds 5 and 6, each at k_n = 1e4 and 2e4 (bulk: the bins compared here):

    * every run's flow is steady (bulk u_x of the two 200-unit halves within 2-7 %; the bulk
      u_x decorrelates in ~15 time units), yet the bulk u_x of the four runs are 0.943, 1.083,
      0.980, 0.740 (SE 0.02-0.03 each; the two k_n = 2e4 runs differ by 11 SE). Doubling k_n
      changed u_x by +0.140 (seed 5: chi2/dof 177/11, T 80/11) and -0.240 (seed 6: 745/11,
      T 647/11): no stiffness effect is resolved (-0.05 +- 0.19).
    * T follows the shear rate: T/(du_x/dz)^2 = 1.438, 1.362, 1.445, 1.471 (Bagnold scaling of
      the hard-particle limit), while T itself moved by +11 % and -30 % with k_n doubled.
    * the segregation is still developing: the gap z1 - z2 goes from -2.6 to -3.0 R1 at the
      start of the window to -4.4 to -4.5 at its end (still -0.1 to -0.2 R1 per 50 units), so
      ln(n1/n2) averaged over it compares two transients (chi2/dof 17.6/11 for seed 5, 37/11
      for seed 6, whose gaps agree within 0.15 R1 in every 50-unit window). The gap of the
      last 100 units: -4.396, -4.296, -4.447, -4.389.
    * nu in the bulk: 0.543/0.541 and 0.542/0.548.

    So each quantity is compared within 3 sqrt(2) of its run-to-run SD (REALISATION_SD): the
    gap of the last 100 units within 0.27 R1 (6 %), T/(du_x/dz)^2 within 0.20 (14 %; a softness
    effect on the rheology changes it at a given flow), the bulk u_x within 0.61 (a jam or a
    runaway moves it more), and nu within 0.02 as before.
    """
    out = {}
    _, a, _, _, late_a = runs[1.0e4]
    _, b, _, _, late_b = runs[2.0e4]
    nu_a, lo, hi = _bed(a)
    nu_b, _, _ = _bed(b)
    sel = (a["z"] >= lo + 1.0) & (a["z"] <= hi - 2.0)
    for col in ("ln_ratio", "ux", "T"):  # reported, not asserted (see the docstring)
        diff = (a[col] - b[col])[sel]
        se = np.hypot(a[f"{col}_se"], b[f"{col}_se"])[sel]
        chi2 = float(np.nansum((diff / se) ** 2))
        dof = int(np.isfinite(diff / se).sum())
        out[col] = {"chi2": chi2, "dof": dof, "max_abs_diff": float(np.nanmax(np.abs(diff)))}
    out["nu_bulk_k1e4"] = float(nu_a[sel].mean())
    out["nu_bulk_k2e4"] = float(nu_b[sel].mean())
    for name, table, late in (("k1e4", a, late_a), ("k2e4", b, late_b)):
        ux, shear_rate, bagnold = _bulk_flow(table, sel)
        out[f"bulk_{name}"] = {
            "ux": ux,
            "shear_rate": shear_rate,
            "T_over_shear2": bagnold,
            "gap_last_100": _gap(late),
        }
    out["T_rel_change"] = float(np.nanmean(((b["T"] - a["T"]) / a["T"])[sel]))
    print("STIFFNESS", json.dumps(out))
    bulk_a, bulk_b = out["bulk_k1e4"], out["bulk_k2e4"]
    spread = 3.0 * math.sqrt(2.0)
    for key, sd in (("gap_last_100", "gap"), ("T_over_shear2", "bagnold_T"), ("ux", "ux")):
        assert abs(bulk_b[key] - bulk_a[key]) < spread * REALISATION_SD[sd], key
    assert out["nu_bulk_k2e4"] == pytest.approx(out["nu_bulk_k1e4"], abs=0.02)


@pytest.mark.parametrize("limit_damping", [True, False], ids=["limit_damping", "no_limit"])
def test_hertz_restitution_curve_report(tmp_path, limit_damping):
    """gran/hertz/history with gamma_n calibrated on the 1-1 pair at v* = 1: measured e(v) for
    the pairs of a density case, against the Hertz ODE (docs/theory.md §8.2, §11).

    The calibration, the ODE and the rendered input must agree on ``limit_damping``: with it the
    contact ends where the normal force would turn attractive, which raises e. Up to cd27cde
    the input took ``collision_params``' default (``limit_damping`` on since aba2cc5) while
    gamma_n and the ODE were the unclipped ones: 1-1 at v = 1 realised e = 0.7084 against the
    unclipped ODE's 0.700 (1.2 % allowed); the clipped ODE gives 0.7091 (0.1 % off). Both
    settings are checked here, each against its own ODE (measured: within 0.4 % everywhere).
    """
    k = 1.0e5
    g = contact.hertz_gamma_n(k, 0.7, 0.5, 0.25, 1.0, limit_damping)
    pairs = {
        "1-1": ((1.0, 1.0), (1.0, 1.0), False),
        "2-2 (m=0.5)": ((1.0, 1.0), (0.5, 0.5), False),
        "1-base (frozen)": ((1.0, 1.0), (1.0, 1.0), True),
    }
    table = {}
    for name, (d, m, frozen) in pairs.items():
        m_eff = contact.effective_mass(m[0], None if frozen else m[1])
        for v in (0.1, 0.3, 1.0, 3.0):
            p = collision_params(
                log_file="log.lammps",
                trace_file="trace.txt",
                speed=v,
                model="hertz",
                k_n=k,
                gamma_n=g,
                diameters=d,
                masses=m,
                frozen_2=frozen,
                limit_damping=limit_damping,
            )
            render_input("collision.in.j2", p, tmp_path / "in.c")
            run_lammps(tmp_path / "in.c", tmp_path / "log.lammps", workdir=tmp_path)
            e = read_collision_trace(tmp_path / "trace.txt", d, p["dt"])["e"]
            e_ode = contact.hertz_restitution(k, g, m_eff, 0.25, v, limit_damping)
            table[f"{name} v={v}"] = (e, float(e_ode))
    print(
        "HERTZ_E_OF_V",
        "limit_damping" if limit_damping else "no_limit",
        json.dumps({key: (round(e, 4), round(o, 4)) for key, (e, o) in table.items()}),
    )
    for key, (e, e_ode) in table.items():
        assert e == pytest.approx(e_ode, rel=0.012), key  # dt = t_c/50 phase effect (1.1 %)
