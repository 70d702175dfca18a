"""Convergence statistics of time series and the steady-state gate.

Imports only :mod:`analysis.reading` of the analysis.
"""
