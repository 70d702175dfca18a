r"""The thermal-diffusion closures: one table that every layer dispatches on.

A closure fixes the thermal-diffusion ratio :math:`k_T` of the chute equilibrium (Eq. 27,
:math:`B_i = (n/n_i)(A_i + s_ik_T)`, docs/theory.md §3.5-3.6) and of the diffusion fluxes (§4).
:data:`CLOSURES` maps each name to a :class:`Closure`: its kernel code (the ``closure``
argument of the compiled kernels of :mod:`theory._kernels`, whose
``closure_thermal_diffusion_ratio`` holds the one branch per code), a label, the section of
docs/theory.md with its equations, and what the chute solver needs. A closure with a kernel
code is accepted by :func:`theory.transport.transport_coefficients` (hence by
:mod:`theory.fluxes` and the transient solvers of :mod:`theory.transient`) and by
:func:`theory.equilibrium.chute_profile`, whose compiled right-hand side takes the code; the
configuration's ``dynamics.closure`` and ``chute_theory.<name>.closure`` take those names
(``workflow/config_checks.py`` checks them against this table). A closure without a code
(GHD) is solved by its own chute equations and needs the pair restitution coefficients.

Adding a closure: docs/architecture.md, "Add a thermal-diffusion closure".

Examples
--------
>>> get("enskog").code == K.CLOSURE_ENSKOG
True
>>> "none" in kernel_closures() and "ghd" not in kernel_closures()
True
>>> get("ghd", kernel=True)  # doctest: +ELLIPSIS
Traceback (most recent call last):
    ...
ValueError: closure must be one of ('enskog', ...) (... with a kernel code); got 'ghd'
"""

from __future__ import annotations

from dataclasses import dataclass

from theory import _kernels as K

__all__ = ["Closure", "CLOSURES", "get", "kernel_closures"]


@dataclass(frozen=True)
class Closure:
    """One thermal-diffusion closure.

    Attributes
    ----------
    name : str
        The name callers pass as ``closure=`` and configurations write.
    code : int or None
        Kernel code (a ``CLOSURE_*`` constant of :mod:`theory._kernels`) of the closures whose
        :math:`k_T` the first-Sonine kernels compute; None for a closure with its own chute
        equations (not accepted by :mod:`theory.transport`).
    label : str
        Plain-words description (error messages, docs).
    reference : str
        Where its equations are (docs/theory.md section).
    restitution : bool
        The chute solver needs the pair restitution coefficients (``restitution=`` of
        :func:`theory.equilibrium.chute_profile`), which only such a closure accepts.
    """

    name: str
    code: int | None
    label: str
    reference: str
    restitution: bool = False


#: The closures by name (the one table; the first is the default of every ``closure=``).
CLOSURES: dict[str, Closure] = {
    c.name: c
    for c in (
        Closure(
            "enskog",
            K.CLOSURE_ENSKOG,
            "revised-Enskog first-approximation k_T (Chapman-Cowling [k_T]_1)",
            "docs/theory.md §3.5",
        ),
        Closure(
            "none",
            K.CLOSURE_NONE,
            "k_T = 0, the lowest-order Jenkins-Mancini truncation (B_i = n A_i/n_i)",
            "docs/theory.md §3.6",
        ),
        Closure(
            "ghd",
            None,
            "inelastic Garzó-Hrenya-Dufty theory, its own chute equations",
            "docs/theory.md §12.5",
            restitution=True,
        ),
    )
}


def kernel_closures() -> tuple[str, ...]:
    """Names of the closures with a kernel code (those of :mod:`theory.transport`)."""
    return tuple(name for name, c in CLOSURES.items() if c.code is not None)


def get(name: str, where: str | None = None, *, kernel: bool = False) -> Closure:
    """The registry entry of ``name``.

    Parameters
    ----------
    name : str
        Closure name.
    where : str, optional
        Prefix of the error message (the caller's name).
    kernel : bool
        Accept only closures with a kernel code (:func:`kernel_closures`).

    Raises
    ------
    ValueError
        For a name that is not in :data:`CLOSURES` (or has no kernel code with ``kernel``).
    """
    accepted = kernel_closures() if kernel else tuple(CLOSURES)
    if name not in accepted:  # an unhashable name is refused here as well
        which = "theory.closures.CLOSURES" + (" with a kernel code" if kernel else "")
        prefix = f"{where}: " if where else ""
        raise ValueError(f"{prefix}closure must be one of {accepted} ({which}); got {name!r}")
    return CLOSURES[name]
