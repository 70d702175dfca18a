"""Parameters for the templates, derived from physical settings (lj units: d, m1, g).

:func:`chute_params` turns a chute case (composition, size and density ratios, angle,
contact model, stage durations) into the full parameter dict of ``chute.in.j2``: material
densities, base beads, filling region, timestep checked against the shortest contact
(docs/theory.md §8: dt <= t_c/50), stage lengths in steps aligned with the output intervals.
:func:`collision_params` does the same for ``collision.in.j2``, and
:func:`read_collision_trace` measures the restitution coefficient and the contact duration
from that input's trace file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from os import PathLike
from typing import Any

import numpy as np

from lammps_inputs import contact

__all__ = [
    "CHUTE_FILE_KEYS",
    "INITIAL_ORDERS",
    "chute_params",
    "collision_params",
    "read_collision_trace",
]

#: File-name parameters of ``chute.in.j2`` (all written by LAMMPS, all passed in).
CHUTE_FILE_KEYS = (
    "log_file",
    "dump_file",
    "chunk_file_1",
    "chunk_file_2",
    "restart_file_a",
    "restart_file_b",
    "restart_file_end",
)

#: Initial arrangements of the two species in the filling (``initial_order``).
INITIAL_ORDERS = ("mixed", "sorted", "reverse")

_PACKING_RCP = 0.6  # random close packing volume fraction, for the size of the base pile


def _model_params(
    model: str,
    k_n: float,
    e: float,
    mu: float,
    kt_ratio: float,
    gamma_n: float | None,
    limit_damping: bool,
) -> dict[str, Any]:
    contact.check_model(model)
    p: dict[str, Any] = {
        "model": model,
        "k_n": float(k_n),
        "k_t": kt_ratio * float(k_n),
        "e": float(e),
        # the coeff_restitution value that realises e (below e with limit_damping;
        # docs/theory.md §8.1)
        "e_coeff": contact.hooke_coefficient(e, limit_damping) if model == "hooke" else float(e),
        "limit_damping": bool(limit_damping),
        "mu": float(mu),
        "x_gamma_t": 0.0,  # no tangential dashpot, as in Walton-Braun (docs/theory.md §8.1)
    }
    if model == "hertz":
        p["gamma_n"] = float(gamma_n)
        p["gamma_t"] = 0.0
    return p


def _base_layout(
    base_method: str,
    base_diameter: float,
    area: float,
    base_pile_layers: float,
    base_layer_cut: float,
) -> dict[str, Any]:
    """The frozen base: its top ``base_top`` [d] and the pile's or the monolayer's bead count."""
    rb = 0.5 * base_diameter
    if base_method == "pile":
        return {
            "base_top": base_layer_cut * base_diameter,
            "pile_count": int(
                round(base_pile_layers * _PACKING_RCP * 6.0 / math.pi * area / base_diameter**2)
            ),
            # insert the pile at volume fraction 0.2 so random insertion with overlap succeeds
            "pile_height": rb + base_pile_layers * base_diameter * _PACKING_RCP / 0.2,
            "layer_cut": float(base_layer_cut),
        }
    if base_method == "rsa":
        # RSA jams at area fraction 0.547; ask for that many, LAMMPS stops at maxtry
        return {"base_top": rb, "rsa_count": int(0.547 * area / (math.pi * rb**2))}
    raise ValueError(f"base_method must be 'pile' or 'rsa', got {base_method!r}")


def _filling(
    n1: int,
    n2: int,
    fill_zlo: float,
    lx: float,
    ly: float,
    fill_method: str,
    fill_number_density: float,
    lattice_spacing: float,
    initial_order: str,
) -> tuple[float, dict[str, float]]:
    """Height of the filling [d] and, for a layered start, the regions of the two layers."""
    n_tot = n1 + n2
    if fill_method == "random":
        fill_height = n_tot / (fill_number_density * lx * ly)
    elif fill_method == "lattice":
        per_layer = math.floor(lx / lattice_spacing) * math.floor(ly / lattice_spacing)
        fill_height = (math.ceil(n_tot / per_layer) + 0.5) * lattice_spacing
    else:
        raise ValueError(f"fill_method must be 'random' or 'lattice', got {fill_method!r}")
    if initial_order not in INITIAL_ORDERS:
        raise ValueError(
            f"initial_order must be one of {list(INITIAL_ORDERS)}, got {initial_order!r}"
        )
    if initial_order != "mixed" and fill_method != "random":
        raise ValueError(f"initial_order {initial_order!r} needs fill_method 'random'")
    if initial_order == "mixed":
        return fill_height, {}
    lower, upper = ("1", "2") if initial_order == "sorted" else ("2", "1")
    n_lower = n1 if lower == "1" else n2
    split = fill_zlo + fill_height * n_lower / n_tot
    return fill_height, {
        f"fill_{lower}_zlo": fill_zlo,
        f"fill_{lower}_zhi": split,
        f"fill_{upper}_zlo": split,
        f"fill_{upper}_zhi": fill_zlo + fill_height,
    }


def _contacts_and_timestep(
    model: str,
    k_n: float,
    e: float,
    limit_damping: bool,
    v_ref: float | None,
    v_check: float,
    diameters: tuple[float, float, float],
    masses: tuple[float, float, float],
    include_base_base: bool,
    dt: float | None,
    steps_per_contact: float,
) -> tuple[float | None, list[contact.PairContact], float]:
    """Hertz damping (None for Hooke), the pair table and the timestep checked against it."""
    gamma_n = None
    if model == "hertz":
        if v_ref is None:
            raise ValueError("the Hertz model needs v_ref, its calibration speed")
        gamma_n = contact.hertz_gamma_n(k_n, e, 0.5, 0.25, v_ref, limit_damping)
    pairs = contact.pair_table(
        model,
        k_n=k_n,
        e=e,
        diameters=diameters,
        masses=masses,
        gamma_n=gamma_n,
        v_ref=v_ref if v_ref is not None else 1.0,
        v_max=v_check,
        include_base_base=include_base_base,
        limit_damping=limit_damping,
    )
    t_c_min = min(p.contact_time for p in pairs)
    if dt is None:
        dt = contact.timestep_from_contact_time(t_c_min, steps_per_contact)
    contact.check_timestep(dt, t_c_min, steps_per_contact)
    return gamma_n, pairs, dt


def _output_steps(
    dt: float,
    sample_interval: float,
    dump_interval: float,
    restart_interval: float,
    thermo_interval: float,
    t_settle: float,
    t_kick: float,
) -> dict[str, int]:
    """Output intervals and stage lengths in steps; stages are whole dump (chunk) blocks."""
    sample_every = _steps(sample_interval, dt)
    dump_every = sample_every * max(1, int(round(dump_interval / (sample_every * dt))))
    block = dump_every  # one chunk block per dump interval

    def blocks(t: float) -> int:
        return block * max(1, int(math.ceil(t / (block * dt) - 1e-9)))

    return {
        "steps_settle": blocks(t_settle),
        "steps_kick": blocks(t_kick),
        "dump_every": dump_every,
        "chunk_every": sample_every,
        "chunk_repeat": dump_every // sample_every,
        "chunk_freq": dump_every,
        "restart_every": blocks(restart_interval),
        "thermo_every": _steps(thermo_interval, dt),
    }


def _steps(t: float, dt: float) -> int:
    """Whole steps of ``dt`` covering the time ``t`` (at least one)."""
    return max(1, int(math.ceil(t / dt - 1e-9)))


def chute_params(
    *,
    seed: int,
    files: Mapping[str, str | PathLike],
    n1: int,
    n2: int,
    radius_ratio: float = 1.0,
    density_ratio: float = 1.0,
    beta_deg: float = 24.0,
    kick_angle: float = 30.0,
    model: str = "hooke",
    k_n: float = 1.0e4,
    e: float = 0.7,
    mu: float = 0.5,
    kt_ratio: float = 0.8,
    limit_damping: bool = True,
    v_ref: float | None = None,
    v_max: float = 3.0,
    dt: float | None = None,
    steps_per_contact: float = 50.0,
    lx: float = 10.0,
    ly: float = 14.0,
    base_diameter: float | None = None,
    base_method: str = "pile",
    base_pile_layers: float = 3.0,
    base_layer_cut: float = 1.0,
    fill_method: str = "random",
    initial_order: str = "mixed",
    fill_number_density: float = 0.4,
    lattice_spacing: float = 1.05,
    t_settle: float = 10.0,
    t_kick: float = 30.0,
    dump_interval: float = 1.0,
    sample_interval: float = 0.1,
    restart_interval: float = 10.0,
    thermo_interval: float = 1.0,
    bin_width: float = 0.25,
    bin_stress: bool = False,
    skin: float = 0.1,
) -> dict[str, Any]:
    """Parameters of ``chute.in.j2`` for one chute case (lj units: d, m1, g).

    Species 1 has diameter 1 and mass 1 (density 6/π); species 2 has diameter
    ``radius_ratio`` = R̄ and mass m̄ = ρ̄ R̄³ (docs/theory.md §0, §8). The timestep is
    t_c,min / ``steps_per_contact`` over all pairs (:func:`lammps_inputs.contact.pair_table`),
    or ``dt`` if given, which is then checked (``ValueError`` if dt > t_c,min/50).

    Parameters
    ----------
    seed : int
        Seed of every random choice of the input (recorded in the header).
    files : Mapping
        Names for :data:`CHUTE_FILE_KEYS` (relative to the run directory or absolute).
    n1, n2 : int
        Numbers of large/heavy (type 1) and small/light (type 2) spheres.
    radius_ratio, density_ratio : float
        R̄ = d2/d1 and ρ̄ = ρ_s2/ρ_s1 [-].
    beta_deg, kick_angle : float
        Inclination of the flow and of the short kick that unjams the settled pile [deg]
        (docs/theory.md §11).
    model : {"hooke", "hertz"}
        ``pair_style granular`` Hooke + coeff_restitution, or ``gran/hertz/history``.
    k_n : float
        Normal stiffness [m1 g/d] (Hooke) or Hertz ``Kn`` [m1 g/d²]; k_t = ``kt_ratio`` k_n.
    e, mu : float
        Restitution coefficient (Hertz: at ``v_ref``, pair 1-1) and friction coefficient [-].
    limit_damping : bool
        Clip the normal force at zero (LAMMPS ``limit_damping``): the dashpot never pulls at
        the end of a contact, as in Walton-Braun. ``e`` stays the realised restitution; the
        Hooke ``coeff_restitution`` value is :func:`lammps_inputs.contact.hooke_coefficient`.
    v_ref : float, optional
        Hertz calibration speed [sqrt(g d)]; required for Hertz (choose √(3T/m) of the flow).
    v_max : float
        Largest impact speed for the Hertz contact-time check [sqrt(g d)]; raised to the
        free-fall speed of the filling if that is larger.
    dt : float, optional
        Timestep [sqrt(d/g)]; derived when None.
    lx, ly : float
        Periodic cross-section [d] (default 10 × 14, docs/theory.md §7).
    base_diameter : float, optional
        Base-bead diameter [d]; default 1 for equal sizes (density cases), 1/4 otherwise.
    base_method : {"pile", "rsa"}
        ``"pile"``: settle an untilted pile of ``base_pile_layers`` layers of beads and keep
        the beads whose centres lie below ``base_layer_cut`` bead diameters (docs/theory.md §11);
        ``"rsa"``: random sequential adsorption of a bead monolayer on the floor.
    fill_method : {"random", "lattice"}
        Random insertion at ``fill_number_density`` [1/d³], or a simple-cubic lattice of
        spacing ``lattice_spacing`` [d] with random types.
    initial_order : {"mixed", "sorted", "reverse"}
        Species in the filling: randomly mixed; ``sorted``: species 1 in the lower layer and
        species 2 above it; ``reverse``: species 2 below species 1 (bracketing starts). Each
        layer's height is proportional to its number of spheres. Random filling only.
    t_settle, t_kick : float
        Durations of the untilted settling and of the kick [sqrt(d/g)], rounded up to whole
        output blocks. The flow at ``beta_deg`` runs after them up to the step the run is
        given (``-var end_step N``, :class:`lammps_inputs.engine.DEMEngine`).
    dump_interval, sample_interval, restart_interval, thermo_interval : float
        Intervals of the dump, the in-run binning samples, restart files and thermo output
        [sqrt(d/g)]. One chunk-average block spans one dump interval.
    bin_width : float
        Width of the in-run bins in z [d].
    bin_stress : bool
        Also bin the per-atom stress zz and xz (for the stress-ratio check).
    skin : float
        Neighbour skin [d].

    Returns
    -------
    dict
        Every parameter of ``chute.in.j2``.
    """
    missing = [k for k in CHUTE_FILE_KEYS if k not in files]
    if missing:
        raise KeyError(f"files must name {missing}")
    contact.check_model(model)
    if n1 < 0 or n2 < 0 or n1 + n2 == 0:
        raise ValueError("n1, n2 must be >= 0 with n1 + n2 > 0")
    if not 0.0 < radius_ratio <= 1.0:
        raise ValueError("radius_ratio R = d2/d1 must lie in (0, 1] (species 1 is the large one)")
    d2 = float(radius_ratio)
    m2 = density_ratio * d2**3
    if base_diameter is None:
        base_diameter = 1.0 if radius_ratio == 1.0 else 0.25
    mass_base = 1.0  # free: base beads are frozen; sets only base-base contacts of the pile
    base = _base_layout(base_method, base_diameter, lx * ly, base_pile_layers, base_layer_cut)
    fill_zlo = base["base_top"] + 0.5 * base_diameter + 0.6
    fill_height, layers = _filling(
        n1, n2, fill_zlo, lx, ly, fill_method, fill_number_density, lattice_spacing, initial_order
    )
    fill_zhi = fill_zlo + fill_height
    lz = fill_zhi + 3.0
    gamma_n, pairs, dt = _contacts_and_timestep(
        model,
        k_n,
        e,
        limit_damping,
        v_ref,
        max(v_max, math.sqrt(2.0 * fill_height)),  # at least the free-fall speed of the filling
        (1.0, d2, base_diameter),
        (1.0, m2, mass_base),
        base_method == "pile",
        dt,
        steps_per_contact,
    )
    shortest = min(pairs, key=lambda p: p.contact_time)
    params: dict[str, Any] = {
        "seed": int(seed),
        **{k: str(files[k]) for k in CHUTE_FILE_KEYS},
        "lx": float(lx),
        "ly": float(ly),
        "lz": float(lz),
        "n1": int(n1),
        "n2": int(n2),
        "radius_ratio": float(radius_ratio),
        "density_ratio": float(density_ratio),
        "diameter_2": d2,
        "density_1": contact.sphere_density(1.0, 1.0),
        "density_2": contact.sphere_density(d2, m2),
        "base_diameter": float(base_diameter),
        "density_base": contact.sphere_density(base_diameter, mass_base),
        "base_method": base_method,
        "fill_method": fill_method,
        "initial_order": initial_order,
        **layers,
        "fill_zlo": fill_zlo,
        "fill_zhi": fill_zhi,
        **_model_params(model, k_n, e, mu, kt_ratio, gamma_n, limit_damping),
        "dt": float(dt),
        "contact_time_min": shortest.contact_time,
        "contact_pair_min": shortest.name,
        "steps_per_contact": float(steps_per_contact),
        "skin": float(skin),
        "beta_deg": float(beta_deg),
        "kick_angle": float(kick_angle),
        **_output_steps(
            dt, sample_interval, dump_interval, restart_interval, thermo_interval, t_settle, t_kick
        ),
        "bin_width": float(bin_width),
        "bin_zmax": float(lz),
        "bin_stress": bool(bin_stress),
    }
    return _optional_params(params, model, v_ref, pairs, fill_method, lattice_spacing, base, dt)


def _optional_params(
    params: dict[str, Any],
    model: str,
    v_ref: float | None,
    pairs: list[contact.PairContact],
    fill_method: str,
    lattice_spacing: float,
    base: dict[str, Any],
    dt: float,
) -> dict[str, Any]:
    """Add the parameters only one model, filling or base method has (in place; returned)."""
    if model == "hertz":
        params["v_ref"] = float(v_ref)
        for p in pairs:
            params[f"restitution_{p.name.replace('-', '_')}"] = round(p.restitution, 4)
    if fill_method == "lattice":
        params["lattice_spacing"] = float(lattice_spacing)
    if "pile_count" in base:
        params["base_pile_count"] = base["pile_count"]
        params["base_pile_height"] = base["pile_height"]
        params["base_layer_cut"] = base["layer_cut"]
        params["steps_base_settle"] = _steps(math.sqrt(2.0 * base["pile_height"]) + 3.0, dt)
    else:
        params["base_rsa_count"] = base["rsa_count"]
    return params


def collision_params(
    *,
    log_file: str | PathLike,
    trace_file: str | PathLike,
    speed: float,
    model: str = "hooke",
    k_n: float = 1.0e4,
    e: float = 0.7,
    mu: float = 0.5,
    kt_ratio: float = 0.8,
    gamma_n: float | None = None,
    limit_damping: bool = True,
    e_coeff: float | None = None,
    diameters: tuple[float, float] = (1.0, 1.0),
    masses: tuple[float, float] = (1.0, 1.0),
    frozen_2: bool = False,
    dt: float | None = None,
    steps_per_contact: float = 50.0,
    gap: float = 0.01,
    phase: float = 0.0,
) -> dict[str, Any]:
    """Parameters of ``collision.in.j2``: a head-on collision at relative ``speed``.

    The timestep is t_c/``steps_per_contact`` of this pair (Hertz: at ``speed``) unless
    given; the run lasts until the spheres are a gap apart again, plus margin. ``phase``
    in [0, 1) widens the initial ``gap`` by ``phase * speed * dt``, which moves the instant
    of first contact within a timestep (the realised e depends on it, by up to
    ±0.53 % × 100/``steps_per_contact``). ``limit_damping`` clips the normal force at zero;
    ``e_coeff`` overrides the Hooke ``coeff_restitution`` value (default: the one that
    realises ``e``, :func:`lammps_inputs.contact.hooke_coefficient`).
    """
    contact.check_model(model)
    m_eff = contact.effective_mass(masses[0], None if frozen_2 else masses[1])
    r_eff = contact.effective_radius(0.5 * diameters[0], 0.5 * diameters[1])
    if model == "hertz":
        if gamma_n is None:
            raise ValueError("the Hertz model needs gamma_n")
        t_c = contact.hertz_contact_time(k_n, gamma_n, m_eff, r_eff, speed, limit_damping)
        model_params = _model_params(model, k_n, e, mu, kt_ratio, gamma_n, limit_damping)
    else:
        model_params = _model_params(model, k_n, e, mu, kt_ratio, gamma_n, limit_damping)
        if e_coeff is not None:
            model_params["e_coeff"] = float(e_coeff)
        t_c = contact.hooke_force_duration(k_n, model_params["e_coeff"], m_eff, limit_damping)
    if dt is None:
        dt = contact.timestep_from_contact_time(t_c, steps_per_contact)
    contact.check_timestep(dt, t_c, steps_per_contact)
    gap = gap + phase * speed * dt
    # approach (gap / speed), contact, then separation at >= e_min * speed
    duration = gap / speed + t_c + 2.0 * gap / (0.05 * speed)
    return {
        "seed": 0,
        "log_file": str(log_file),
        "trace_file": str(trace_file),
        **model_params,
        "diameter_1": float(diameters[0]),
        "diameter_2": float(diameters[1]),
        "density_1": contact.sphere_density(diameters[0], masses[0]),
        "density_2": contact.sphere_density(diameters[1], masses[1]),
        "frozen_2": bool(frozen_2),
        "speed": float(speed),
        "gap": float(gap),
        "dt": float(dt),
        "n_steps": int(math.ceil(duration / dt)),
    }


def read_collision_trace(
    trace_path: str | PathLike, diameters: tuple[float, float], dt: float
) -> dict[str, float]:
    """Restitution coefficient and contact duration of a ``collision.in.j2`` run.

    .. math:: e = -\\frac{v_2' - v_1'}{v_2 - v_1},\\qquad
       t_c = t(\\delta \\le 0\\ \\mathrm{again}) - t(\\delta > 0\\ \\mathrm{first})

    with the overlap :math:`\\delta = (d_1+d_2)/2 - (x_2 - x_1)`; both contact ends are
    interpolated linearly between steps.

    Returns
    -------
    dict
        ``e``, ``contact_time`` [sqrt(d/g)], ``max_overlap`` [d], ``v_in`` and ``v_out``.
    """
    data = np.loadtxt(trace_path, comments="#")
    step, x1, x2, v1, v2 = data.T
    t = step * dt
    overlap = 0.5 * (diameters[0] + diameters[1]) - (x2 - x1)
    inside = np.flatnonzero(overlap > 0)
    if inside.size == 0:
        raise RuntimeError(f"no contact in {trace_path}")
    i0, i1 = inside[0], inside[-1]
    if i1 + 1 >= len(t):
        raise RuntimeError(f"the spheres are still in contact at the end of {trace_path}")

    def crossing(i: int, j: int) -> float:
        return t[i] + (t[j] - t[i]) * (0.0 - overlap[i]) / (overlap[j] - overlap[i])

    t_on = crossing(i0 - 1, i0)
    t_off = crossing(i1, i1 + 1)
    v_in = v2[0] - v1[0]
    v_out = v2[-1] - v1[-1]
    return {
        "e": float(-v_out / v_in),
        "contact_time": float(t_off - t_on),
        "max_overlap": float(overlap.max()),
        "v_in": float(v_in),
        "v_out": float(v_out),
    }
