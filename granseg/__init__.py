"""Engine-neutral layer of granseg: the engine contract and registry (:mod:`granseg.engine`).

Imports nothing from the engine packages (``hardspheres``, ``lammps_inputs``) nor from
``analysis`` or ``theory`` at import time.
"""
