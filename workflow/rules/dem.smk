# LAMMPS DEM of inelastic frictional spheres down a rough chute (paper Sec. IV.B.2).
# (rules to come: render the chute input, run lmp with resume, convert the dump)
