"""granseg: lammps_inputs package."""
