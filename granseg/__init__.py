"""Engine-neutral layer of granseg, shared by every package.

:mod:`granseg.engine` (the engine contract and registry), :mod:`granseg.io` (atomic JSON
output), :mod:`granseg.eos` (hard-sphere equations of state). Imports nothing from the engine
packages (``hardspheres``, ``lammps_inputs``) nor from ``analysis`` or ``theory`` at import time.
"""
