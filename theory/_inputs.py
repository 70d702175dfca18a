"""Input refusals shared by the public entry points of the theory package.

Each check raises ``ValueError`` naming the argument, so a bad value never reaches a solver
(a NaN inclination used to stall ``scipy.integrate.solve_ivp``) or returns numbers outside the
range where the equations hold.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

__all__ = ["NU_EOS_MAX", "BETA_RANGE_DEG", "require_finite", "require_inclination"]

#: Largest volume fraction of the fluid branch of the BMCSL/Carnahan–Starling equation of state
#: that the theory evaluates: random close packing of hard spheres (Scott & Kilgour 1969) [-].
#: Beyond it there is no fluid (docs/theory.md §1); the formulas still return finite numbers up
#: to ν = 1, which is why they are refused.
NU_EOS_MAX = 0.64

#: Range [lo, hi) of chute inclinations β [deg] the chute theory accepts: β = 0 is the
#: isothermal limit (gravity normal to the base), β ≥ 90° turns gravity away from the base and
#: β < 0 only repeats |β| (docs/theory.md §3.6).
BETA_RANGE_DEG = (0.0, 90.0)


def require_finite(where: str, **values: float | Iterable[float] | None) -> None:
    """Raise ``ValueError`` if any named value (a number or an array) has a NaN or ±inf.

    Parameters
    ----------
    where : str
        The function name used as the message prefix.
    **values
        The arguments to check, by name; ``None`` is skipped.
    """
    for name, value in values.items():
        if value is None:
            continue
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{where}: {name} must be numeric; got {value!r}") from None
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{where}: {name} must be finite; got {value!r}")


def require_inclination(where: str, beta_deg: float, name: str = "beta_deg") -> float:
    """Return β as a float if it lies in [0°, 90°), else raise ``ValueError``."""
    lo, hi = BETA_RANGE_DEG
    beta = float(beta_deg)
    if not (math.isfinite(beta) and lo <= beta < hi):
        raise ValueError(
            f"{where}: {name} = {beta_deg!r} is outside [{lo:g}°, {hi:g}°); a chute inclination "
            "must be non-negative and below 90° (gravity normal to the base is g cos β)"
        )
    return beta
