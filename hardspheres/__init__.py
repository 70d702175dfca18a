"""granseg: hardspheres package."""
