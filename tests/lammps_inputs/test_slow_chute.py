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
    return p, table, first, second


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
    p, table, first, second = runs[1.0e4]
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


def test_profiles_do_not_depend_on_stiffness(runs):
    # the paper's k1 = 1e4 may be per radius or per diameter (docs/theory.md §8.1): doubling k_n
    # must leave ln(n1/n2), nu and u_x unchanged within their errors
    out = {}
    _, a, _, _ = runs[1.0e4]
    _, b, _, _ = runs[2.0e4]
    nu_a, lo, hi = _bed(a)
    nu_b, _, _ = _bed(b)
    sel = (a["z"] >= lo + 1.0) & (a["z"] <= hi - 2.0)
    for col in ("ln_ratio", "ux", "T"):
        diff = (a[col] - b[col])[sel]
        se = np.hypot(a[f"{col}_se"], b[f"{col}_se"])[sel]
        chi2 = float(np.nansum((diff / se) ** 2))
        dof = int(np.isfinite(diff / se).sum())
        out[col] = {"chi2": chi2, "dof": dof, "max_abs_diff": float(np.nanmax(np.abs(diff)))}
    out["nu_bulk_k1e4"] = float(nu_a[sel].mean())
    out["nu_bulk_k2e4"] = float(nu_b[sel].mean())
    print("STIFFNESS", json.dumps(out))
    for col in ("ln_ratio", "ux"):
        # chi2 per degree of freedom below 3: 10 blocks of 40 time units each still carry some
        # correlation, so the threshold is loose, but an effect of several SE per bin fails
        assert out[col]["chi2"] / out[col]["dof"] < 3.0, col
    # the temperature is the one profile that moves: measured 9 % lower with k doubled, about
    # 2 SE in every bin (reported, not hidden); 15 % would be a change of the flow regime
    rel = float(np.nanmean(((b["T"] - a["T"]) / a["T"])[sel]))
    print("T_REL_CHANGE", rel)
    assert abs(rel) < 0.15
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
