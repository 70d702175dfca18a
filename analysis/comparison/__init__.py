"""Simulation against theory: agreement statistics, the theory of a case, dynamics,
Widom insertion.

Imports the rooms below it (reading, convergence, observables) and :mod:`theory`.
"""
