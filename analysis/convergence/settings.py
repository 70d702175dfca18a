"""The convergence gate's settings of one case, resolved once from the configuration.

The one place where the gate's arguments are assembled (:func:`gate_settings`): the
run-until-converged loop (workflow/scripts/simulate.py) and the profiles' gate on the published
frames (:func:`analysis.observables.profiles.bin_profiles`) both get the same dict.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = [
    "GATE_SETTINGS",
    "gate_settings",
]

#: Keyword arguments of the gate (``analysis.convergence.gate.assess_convergence``) that are
#: settings of the run (``t_min`` is a datum of each run, ``watched`` the gate's own choice).
GATE_SETTINGS = (
    "min_production_taus",
    "max_truncation",
    "z_max",
    "rel_tol",
    "transient_taus",
    "block_taus",
    "min_blocks",
)


def gate_settings(
    profiles: Mapping[str, Any], convergence: Mapping[str, Any] | None = None, *, chute: bool
) -> dict[str, Any]:
    """The convergence gate's settings of one case, resolved once from the config.

    The one place where the gate's arguments are assembled: the run-until-converged loop
    (workflow/scripts/simulate.py) and the profiles' gate on the published frames
    (:func:`analysis.observables.profiles.bin_profiles`) both get this dict whole, so the second run
    of the gate on the same frames is a check with the same arguments. Resolved in this order:

    1. the gate's own defaults (the keyword defaults of
       ``analysis.convergence.gate.assess_convergence``);
    2. ``min_blocks`` = ``profiles.n_blocks`` (the blocks for the standard errors), when given;
    3. ``profiles.convergence`` (the gate's criteria: ``min_production_taus``,
       ``max_truncation``, ``transient_taus``, ``block_taus``, ``min_blocks``);
    4. ``rel_tol`` = ``profiles.stationarity_rel_tol`` for a chute case, 0 for a box (the
       relative tolerance is a chute criterion, config.schema.yaml);
    5. the engine's override ``convergence.min_production_tau`` (the case's engine block with
       its ``settings:``), when not None, as ``min_production_taus``.

    Parameters
    ----------
    profiles : mapping
        The config's ``profiles:`` block.
    convergence : mapping, optional
        The case's engine ``convergence:`` block (its budget; only ``min_production_tau`` is a gate
        setting).
    chute : bool
        Whether the case's engine simulates a chute.

    Returns
    -------
    dict
        Exactly the keys of :data:`GATE_SETTINGS`.

    Raises
    ------
    ValueError
        For a key of ``profiles.convergence`` that is no gate setting.

    Examples
    --------
    >>> g = gate_settings({"n_blocks": 10, "stationarity_rel_tol": 0.02}, {"min_production_tau": 6},
    ...                   chute=True)
    >>> g["min_blocks"], g["rel_tol"], g["min_production_taus"]
    (10, 0.02, 6.0)
    >>> gate_settings({"stationarity_rel_tol": 0.02}, chute=False)["rel_tol"]
    0.0
    """
    import inspect

    from analysis.convergence.gate import assess_convergence

    params = inspect.signature(assess_convergence).parameters
    out: dict[str, Any] = {k: params[k].default for k in GATE_SETTINGS}
    if profiles.get("n_blocks") is not None:
        out["min_blocks"] = int(profiles["n_blocks"])
    criteria = dict(profiles.get("convergence") or {})
    unknown = sorted(set(criteria) - set(GATE_SETTINGS))
    if unknown:
        raise ValueError(f"profiles.convergence: unknown keys {unknown}; known: {GATE_SETTINGS}")
    out.update(criteria)
    out["rel_tol"] = float(profiles.get("stationarity_rel_tol") or 0.0) if chute else 0.0
    override = (convergence or {}).get("min_production_tau")
    if override is not None:
        out["min_production_taus"] = float(override)
    return out
