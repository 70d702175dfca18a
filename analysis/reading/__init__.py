"""Reading frames: the dump reader and its parse cache, run records.

Imports nothing else of :mod:`analysis` (the lowest room).
"""
