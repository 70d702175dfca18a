"""granseg: LAMMPS DEM inputs for the frictional chute (docs/theory.md §7-8, §11).

Modules
-------
:mod:`lammps_inputs.contact`
    Contact models: Hooke + coeff_restitution damping and contact time, the Hertz
    ``gran/hertz/history`` calibration of ``gamma_n`` (e at a reference speed), the timestep
    check dt <= t_c,min/50, and the conversion table from LAMMPS lj units (d, m1, g) to the
    theory's units (R1, m1, g).
:mod:`lammps_inputs.cases`
    Template parameters from physical settings: :func:`chute_params`,
    :func:`collision_params`, and :func:`read_collision_trace` for the two-body checks.
:mod:`lammps_inputs.render`
    :func:`render_input`: jinja2 with StrictUndefined; every input starts with a header of
    its parameters and seed; atomic write.
:mod:`lammps_inputs.run`
    :func:`run_lammps`: the wheel's ``lmp`` in its own process group, LAMMPS errors raised
    with their message, resume from the newest valid restart file (documented there).
:mod:`lammps_inputs.engine`
    :class:`DEMEngine`: the chute advanced chunk by chunk from its restart files for the
    run-until-converged loop (``open``, ``time``, ``advance``, ``metadata``, ``finalize``).
:mod:`lammps_inputs.chunks`
    :func:`chunk_profiles`: the in-run ``fix ave/chunk`` files as per-species profiles in the
    theory's units, with the same columns as :mod:`analysis.observables.profiles`.

Templates (package data)
------------------------
``chute.in.j2``
    Binary chute on a rough frozen base: build (base, filling mixed or layered, count check),
    then the restartable stages settle, kick and flow, each stopping at ``-var end_step N``;
    dump and in-run binning from step 0, a restart file at the end of every run.
``collision.in.j2``
    Two-sphere head-on collision with a per-step trace.
``_contact.j2``
    The pair-style and wall macros shared by both.

Typical use::

    from lammps_inputs import chute_params, render_input, run_lammps
    p = chute_params(seed=1, files={...}, n1=500, n2=500, density_ratio=0.5)
    render_input("chute.in.j2", p, "run/in.chute")
    run_lammps("run/in.chute", "run/log.lammps", workdir="run", variables={"end_step": 20000})
"""

from lammps_inputs.cases import chute_params, collision_params, read_collision_trace
from lammps_inputs.chunks import chunk_profiles, read_chunk_file, stress_ratio
from lammps_inputs.render import render_input
from lammps_inputs.run import LammpsError, LammpsTimeout, run_lammps

__all__ = [
    "LammpsError",
    "LammpsTimeout",
    "chunk_profiles",
    "chute_params",
    "collision_params",
    "read_chunk_file",
    "read_collision_trace",
    "render_input",
    "run_lammps",
    "stress_ratio",
]
