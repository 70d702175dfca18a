"""Engine-neutral layer of granseg, shared by every package.

:mod:`granseg.engine` (the engine contract and registry), :mod:`granseg.frames` (the particle
frame and its LAMMPS ``dump custom`` writer), :mod:`granseg.io` (atomic file writes),
:mod:`granseg.stats` (block statistics of correlated series), :mod:`granseg.eos` (hard-sphere
equations of state). Imports nothing from the engine packages (``hardspheres``,
``lammps_inputs``) nor from ``analysis`` or ``theory``.
"""
