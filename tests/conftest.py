"""Import the project's packages before collection.

The test folders tests/analysis, tests/lammps_inputs, ... are packages with the same names as the
project's; pytest's importlib mode would otherwise register a test folder under the package's name
and resolve the package's modules through the installed (editable) copy instead of this tree.
"""

import importlib

for _name in ("granseg", "hardspheres", "analysis", "theory", "lammps_inputs"):
    importlib.import_module(_name)
