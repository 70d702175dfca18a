"""What is measured from frames: per-frame observables, profiles, regime measures.

Imports :mod:`analysis.reading` and :mod:`analysis.convergence` (a profile's window is the gate's).
"""
