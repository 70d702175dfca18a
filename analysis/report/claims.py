r"""The paper's claims, one row each, with this run's numbers and a verdict computed from them.

Khakhar, McCarthy & Ottino (Chaos 9, 594, 1999) state findings in their figures and text; this
module reads every case's ``profiles.json`` (the convergence gate's record: the species gap
z̄1 − z̄2 and the ln(n1/n2) slope with block standard errors), ``theory.json`` and the figure
tables (:mod:`analysis.report.figures`), and turns each claim into numbers with errors and a
verdict:

- ``reproduced`` — the claim's test passes (e.g. a sign at more than 3 SE, a slope within 3 SE
  of Eq. 22, a factor whose 2-SE interval lies beyond the paper's bound);
- ``differs: ...`` — it fails, with by how much;
- ``inconclusive: ...`` — the errors straddle the claim's bound;
- ``not testable here`` — no case of the run addresses the claim (the row says which case
  would);
- ``not converged (...)`` — a case it rests on was refused by the convergence gate; the
  would-be verdict is kept in brackets.

A verdict that compares a simulated slope with a theory slope measures their difference in
units of the combined error :math:`\sqrt{\sigma_{sim}^2 + \sigma_{theory}^2}`
(:func:`analysis.comparison.agreement.deviation_in_se`; the theory's SE from the figure table's
``theory_se``, 0 when absent). The column ``short_window`` names the cases of a row whose
analysed window spans fewer than 10 integrated autocorrelation times of the gap
(``profiles.json`` ``short_window``, :func:`analysis.convergence.gate.window_check`): their errors
rest on few independent frames. The column ``regime`` names the flow regime of the row's cases (each
case's ``regime`` label of the configuration, e.g. the dense free-surface chute or the paper's
stated 25° under a lid), so a verdict is read for the regime it was measured in.

Nothing here is hand-entered: each verdict is a function of the numbers in the row.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.comparison.agreement import deviation_in_se

__all__ = [
    "CLAIM_COLUMNS",
    "VERDICTS",
    "claims_html",
    "claims_table",
    "convergence_summary",
    "front_page",
    "verdict_category",
]

#: Columns of the claims table.
CLAIM_COLUMNS = (
    "claim",
    "paper",
    "cases",
    "regime",
    "finding",
    "value",
    "se",
    "verdict",
    "short_window",
)

#: Sign test threshold [SE]; agreement threshold [SE].
SIGN_Z = 3.0
AGREE_Z = 3.0


def _load_json(path: str | Path | None) -> dict:
    if path is None or not Path(path).exists():
        return {}
    return json.loads(Path(path).read_text())


def _fmt(x: float | None, se: float | None = None, digits: int = 3) -> str:
    if x is None or not np.isfinite(x):
        return "n/a"
    if se is None or not np.isfinite(se):
        return f"{x:.{digits}g}"
    return f"{x:.{digits}g} ± {se:.2g}"


def _with_convergence(verdict: str, converged: Sequence[bool | None]) -> str:
    if any(c is False for c in converged):
        return f"not converged ({verdict})"
    return verdict


def _row(claim, paper, cases, finding, value, se, verdict, converged) -> dict:
    return {
        "claim": claim,
        "paper": paper,
        "cases": ", ".join(cases) if cases else "",
        "finding": finding,
        "value": value,
        "se": se,
        "verdict": _with_convergence(verdict, converged),
    }


def _untestable(claim: str, paper: str, needs: str) -> dict:
    return _row(
        claim,
        paper,
        [],
        f"no case of this run: needs {needs}",
        math.nan,
        math.nan,
        "not testable here",
        [],
    )


def _sign_rows(claim, paper, cases, meta, sign, needs) -> list[dict]:
    """One row per case: the gap z̄1 − z̄2 of the analysed window has the claimed sign."""
    rows = []
    for c in cases:
        m = meta.get(c["case"], {})
        gap = (m.get("convergence") or {}).get("gap") or {}
        g, se = gap.get("mean"), gap.get("se")
        if g is None or se is None:
            rows.append(
                _row(
                    claim,
                    paper,
                    [c["case"]],
                    "no gap recorded",
                    math.nan,
                    math.nan,
                    "not testable here",
                    [m.get("converged")],
                )
            )
            continue
        z = g / se if se > 0 else math.copysign(math.inf, g)
        if sign * z > SIGN_Z:
            verdict = "reproduced"
        elif -sign * z > SIGN_Z:
            verdict = f"differs: opposite sign at {abs(z):.1f} SE"
        else:
            verdict = f"differs: no significant segregation (|gap| = {abs(z):.1f} SE)"
        rows.append(
            _row(
                claim,
                paper,
                [c["case"]],
                f"gap z̄1 − z̄2 = {_fmt(g, se)} R1",
                g,
                se,
                verdict,
                [m.get("converged")],
            )
        )
    return rows or [_untestable(claim, paper, needs)]


def _figure_rows(tables: Sequence[dict], quantity: str) -> list[tuple[dict, pd.Series]]:
    out = []
    for t in tables:
        if not Path(t["csv"]).exists():
            continue
        df = pd.read_csv(t["csv"])
        if "quantity" not in df:
            continue
        for _, r in df[df["quantity"] == quantity].iterrows():
            out.append((t, r))
    return out


@dataclass(frozen=True)
class _Run:
    """What every claim reads: the cases, their records and the figures' comparison tables."""

    cases: Sequence[Mapping]
    meta: dict[str, dict]
    theo: dict[str, dict]
    figure_tables: Sequence[Mapping]
    chute_theory_tables: Sequence[Mapping]
    dynamics: Mapping[str, dict] = field(default_factory=dict)

    @property
    def by_name(self) -> dict[str, Mapping]:
        return {c["case"]: c for c in self.cases}

    def converged(self, case: str) -> bool | None:
        return self.meta.get(case, {}).get("converged")

    def case_row(
        self,
        claim: str,
        paper: str,
        case: str,
        finding: str,
        value: float,
        se: float,
        verdict: str,
    ) -> dict:
        """The claims-table row of one case, its verdict marked when the case has not converged.

        Parameters
        ----------
        claim, paper : str
            The claim and where the paper makes it.
        case : str
            The case the row tests.
        finding : str
            What was measured, as text.
        value, se : float
            The number the verdict rests on and its standard error (NaN where none).
        verdict : str
            The verdict before the case's convergence is taken into account.

        Returns
        -------
        dict
            The row, as :func:`_row` builds it with the case's gate verdict.
        """
        return _row(claim, paper, [case], finding, value, se, verdict, [self.converged(case)])

    def select(self, engines, equal_size=None, equal_density=None) -> list[Mapping]:
        """The cases of ``engines`` with R = 1 (``equal_size``) and ρ = 1 (``equal_density``)."""
        out = []
        for c in self.cases:
            if c["engine"] not in engines:
                continue
            if equal_size is not None and (c["radius_ratio"] == 1.0) != equal_size:
                continue
            if equal_density is not None and (c["density_ratio"] == 1.0) != equal_density:
                continue
            out.append(c)
        return out

    def slopes(self, engine: str | None = None) -> list[tuple[Mapping, pd.Series, Mapping]]:
        """The ``slope of ln(n1/n2)`` rows of every number-ratio figure, for known cases.

        Parameters
        ----------
        engine : str, optional
            Keep only the rows of this engine's cases (all engines when None).

        Returns
        -------
        list of (figure, row, case)
            The figure's entry, its table row and the row's case.
        """
        nr = [t for t in self.figure_tables if t["kind"] == "number_ratio"]
        by_name = self.by_name
        return [
            (t, r, by_name[r["case"]])
            for t, r in _figure_rows(nr, "slope of ln(n1/n2)")
            if r["case"] in by_name and engine in (None, by_name[r["case"]]["engine"])
        ]


def _segregation_sign_claims(run: _Run) -> list[dict]:
    """Who goes where: the sign of the gap z̄1 − z̄2 (Figs. 3, 5, 9, 12, 15, 19-20)."""
    dens = [c for c in run.select(("mc", "edmd", "dem"), equal_size=True) if c["density_ratio"] < 1]
    rows = _sign_rows(
        "denser particles sink (are concentrated at lower levels)",
        "Figs. 3, 5, 9; Sec. VI",
        dens,
        run.meta,
        -1,
        "an equal-size case with rho < 1",
    )
    small_up = [c for c in run.select(("mc", "edmd"), equal_density=True) if c["radius_ratio"] < 1]
    rows += _sign_rows(
        "elastic / slightly inelastic: small particles concentrate in the upper region",
        "Figs. 12, 15",
        small_up,
        run.meta,
        -1,
        "an MC or EDMD case with R < 1, rho = 1",
    )
    small_low = [c for c in run.select(("dem",), equal_density=True) if c["radius_ratio"] < 1]
    rows += _sign_rows(
        "inelastic frictional: small particles end up low (ln(n1/n2) rises with height)",
        "Figs. 19-20",
        small_low,
        run.meta,
        +1,
        "a DEM case with R < 1, rho = 1",
    )
    return rows


def _eq22_claims(run: _Run) -> list[dict]:
    """Isothermal MC, equal sizes: the ln(n1/n2) slope against M = −(1 − ρ)/T (Eq. 22)."""
    eq22 = [(t, r) for t, r, c in run.slopes("mc") if c["radius_ratio"] == 1]
    rows = []
    for t, r in eq22:
        dev = float(r["dev_from_eq22_in_se"])
        rel = (r["sim_slope"] - r["eq22_slope"]) / abs(r["eq22_slope"]) if r["eq22_slope"] else 0
        verdict = "reproduced" if abs(dev) < AGREE_Z else f"differs by {rel:+.1%} ({dev:+.1f} SE)"
        rows.append(
            run.case_row(
                "isothermal equal sizes: ln(n1/n2) is a straight line of slope "
                "M = -(1 - rho)/T (Eq. 22)",
                f"Fig. {t['paper_figure']}; Eq. 22",
                r["case"],
                f"M = {_fmt(r['sim_slope'], r['sim_slope_se'])}, Eq. 22 {r['eq22_slope']:.4g}",
                r["sim_slope"],
                r["sim_slope_se"],
                verdict,
            )
        )
    return rows or [
        _untestable(
            "isothermal equal sizes: slope M = -(1 - rho)/T (Eq. 22)",
            "Fig. 4; Eq. 22",
            "an MC number-ratio figure with R = 1",
        )
    ]


def _eq11_claims(run: _Run) -> list[dict]:
    """Isothermal MC: the bulk χ²/bin of n1, n2 against Eq. 11 (Figs. 3, 12)."""
    by_name, rows = run.by_name, []
    for t in [t for t in run.figure_tables if t["kind"] == "number_density"]:
        if not Path(t["csv"]).exists():
            continue
        df = pd.read_csv(t["csv"])
        bulk = df[df["quantity"].isin(["n1", "n2"]) & df["region"].str.startswith("bulk")]
        for case, g in bulk.groupby("case"):
            c = by_name.get(case)
            if c is None or c["engine"] != "mc":
                continue
            chi = float(g["chi2_per_bin"].max())
            verdict = "reproduced" if chi <= 2.0 else f"differs: chi2/bin = {chi:.3g} (> 2)"
            rows.append(
                run.case_row(
                    "isothermal MC: Eq. 11 agrees very well with the number densities",
                    f"Figs. {t['paper_figure']}",
                    case,
                    f"largest bulk chi2/bin of n1, n2 = {chi:.3g}",
                    chi,
                    math.nan,
                    verdict,
                )
            )
    return rows or [
        _untestable(
            "isothermal MC: Eq. 11 agrees very well with the number densities",
            "Figs. 3, 12",
            "an MC number-density figure",
        )
    ]


def _frictionless_chute_claims(run: _Run) -> list[dict]:
    """Frictionless chute: the theory with the measured T, no adjustable parameter."""
    rows = []
    free = [
        (t, r)
        for t, r, _c in run.slopes("edmd")
        if not bool(r.get("theory_temperature_fitted", False))
    ]
    for t, r in free:
        th_se = r.get("theory_se", 0.0)
        th_se = float(th_se) if th_se is not None and np.isfinite(th_se) else 0.0
        dev = deviation_in_se(r["sim_slope"], r["sim_slope_se"], r["theory_slope"], th_se)
        ratio = r["theory_slope"] / r["sim_slope"] if r["sim_slope"] else math.nan
        verdict = (
            "reproduced"
            if abs(dev) < AGREE_Z
            else f"differs: theory/simulation slope = {ratio:.3g} ({dev:+.1f} SE)"
        )
        rows.append(
            run.case_row(
                "frictionless chute: the theory with the measured T agrees with "
                "ln(n1/n2) away from the base (no adjustable parameter)",
                f"Fig. {t['paper_figure']}",
                r["case"],
                f"M = {_fmt(r['sim_slope'], r['sim_slope_se'])}, theory "
                f"{_fmt(r['theory_slope'], th_se, 4)} (deviation in combined SE)",
                r["sim_slope"],
                r["sim_slope_se"],
                verdict,
            )
        )
    return rows or [
        _untestable(
            "frictionless chute: theory with the measured T agrees with ln(n1/n2)",
            "Figs. 7, 16",
            "an EDMD number-ratio figure",
        )
    ]


def _diffusion_claims_from_cases(run: _Run) -> list[dict]:
    """Equal sizes, per simulated case: the theory slope without T or p diffusion (Figs. 7-8)."""
    rows = []
    for t, r, c in run.slopes():
        full = r.get("slope, theory full", math.nan)
        no_t = r.get("slope, theory no temperature diffusion", math.nan)
        no_p = r.get("slope, theory no pressure diffusion", math.nan)
        if c["radius_ratio"] != 1 or not np.isfinite(full) or full == 0:
            continue
        paper = f"Figs. 7-8 (case of Fig. {t['paper_figure']})"
        conv = [run.converged(r["case"])]
        if np.isfinite(no_t):
            rel = abs(no_t - full) / abs(full)
            rows.append(
                _row(
                    "equal sizes: temperature diffusion does not play an important role",
                    paper,
                    [r["case"]],
                    f"theory slope full {full:.4g}, without T diffusion {no_t:.4g}",
                    rel,
                    math.nan,
                    "reproduced"
                    if rel < 0.1
                    else f"differs: T diffusion changes the slope by {rel:.0%}",
                    conv,
                )
            )
        if np.isfinite(no_p):
            rel = abs(no_p) / abs(full)
            rows.append(
                _row(
                    "equal sizes: without pressure diffusion there is no segregation",
                    paper,
                    [r["case"]],
                    f"theory slope without p diffusion {no_p:.4g} vs full {full:.4g}",
                    rel,
                    math.nan,
                    "reproduced"
                    if rel < 0.1
                    else f"differs: |slope| without p diffusion is {rel:.0%} of the full one",
                    conv,
                )
            )
    return rows


#: (variant, claim, largest relative change) of the theory-only diffusion claims.
_DIFFUSION_VARIANTS = (
    (
        "no temperature diffusion",
        "equal sizes: temperature diffusion does not play an important role",
        0.1,
    ),
    (
        "no pressure diffusion",
        "equal sizes: without pressure diffusion there is no segregation",
        0.1,
    ),
)


def _bed_changes(csv: str | Path) -> dict[str, float]:
    """Change of ln(n1/n2) over the whole bed, per theory variant of a chute-theory table."""
    df = pd.read_csv(csv)
    ch = df[(df["quantity"] == "change of ln(n1/n2)")]
    top = ch.groupby("variant")["z_to"].max()
    return {
        v: float(ch[(ch["variant"] == v) & (ch["z_to"] == top[v])]["value"].iloc[0])
        for v in top.index
    }


def _diffusion_claims_from_theory(run: _Run) -> list[dict]:
    """Equal sizes, theory-only chute figures: the change of ln(n1/n2) without T or p diffusion."""
    rows = []
    for t in run.chute_theory_tables:
        if t.get("radius_ratio") != 1.0 or not Path(t["csv"]).exists():
            continue
        val = _bed_changes(t["csv"])
        full = val.get("full")
        if not full:
            continue
        for v, claim, limit in _DIFFUSION_VARIANTS:
            if v not in val:
                continue
            rel = abs(val[v] - full) if v.startswith("no temperature") else abs(val[v])
            rel /= abs(full)
            rows.append(
                _row(
                    claim,
                    f"Fig. {t['paper_figure']} (theory only, {t['name']})",
                    [],
                    f"change of ln(n1/n2) over the bed: full {full:.4g}, {v} {val[v]:.4g}",
                    rel,
                    math.nan,
                    "reproduced" if rel < limit else f"differs by {rel:.0%}",
                    [],
                )
            )
    return rows


def _diffusion_claims(run: _Run) -> list[dict]:
    """Temperature and pressure diffusion for equal sizes (Figs. 7-8)."""
    rows = _diffusion_claims_from_cases(run) + _diffusion_claims_from_theory(run)
    return rows or [
        _untestable(
            "equal sizes: temperature diffusion does not play an important role",
            "Figs. 7-8",
            "a chute case with the measured T or a chute-theory figure",
        )
    ]


def _beyond_bound_verdict(x: float, se: float, bound: float, what: str) -> str:
    """``reproduced`` if the 2-SE interval of ``x`` lies above ``bound``, else why not."""
    if x - 2 * se > bound:
        return "reproduced"
    if x + 2 * se < bound:
        return f"differs: {what}{_fmt(x, se)} (not > {bound:g})"
    return f"inconclusive: {what}{_fmt(x, se)}"


def _frictional_factor_claims(run: _Run) -> list[dict]:
    """Frictional chute: the theory with the measured T gives slopes > 10× too large."""
    rows = []
    for t, r, _c in run.slopes("dem"):
        f = r.get("measured-T slope / simulated slope", math.nan)
        fse = r.get("measured-T slope / simulated slope se", math.nan)
        if not np.isfinite(f):
            continue
        rows.append(
            run.case_row(
                "frictional chute: the theory with the measured T gives slopes more than 10x "
                "too large",
                f"Sec. V A, Fig. {t['paper_figure']}",
                r["case"],
                f"measured-T theory slope / DEM slope = {_fmt(f, fse)}",
                f,
                fse,
                _beyond_bound_verdict(f, fse, 10, "factor "),
            )
        )
    return rows or [
        _untestable(
            "frictional chute: the theory with the measured T gives slopes more than 10x too large",
            "Sec. V A, Fig. 10",
            "a DEM number-ratio figure with theory_temperature effective_constant",
        )
    ]


#: a fitted value whose standard error exceeds it this many times carries no information
DEGENERATE_SE_RATIO = 100.0


def _degenerate(value: float, se: float) -> bool:
    """True when a fitted value is undetermined: its SE exceeds DEGENERATE_SE_RATIO × |value|."""
    return bool(np.isfinite(value) and np.isfinite(se) and se > DEGENERATE_SE_RATIO * abs(value))


def _degenerate_verdict(name: str, value: float, se: float) -> str:
    """Verdict of a claim that rests on a degenerate fit (not a test of the theory)."""
    return (
        f"not testable here: the fit that gives {name} is degenerate "
        f"({name} = {_fmt(value, se)}, SE/|value| = {se / max(abs(value), 1e-300):.2g})"
    )


def _effective_temperature_claims(run: _Run) -> list[dict]:
    """Frictional chute: T_eff (fitted to the slope) against the measured T."""
    rows = []
    for t, r, c in run.slopes("dem"):
        ratio = r.get("T_eff / T_measured", math.nan)
        rse = r.get("T_eff / T_measured se", math.nan)
        if not np.isfinite(ratio):
            continue
        if _degenerate(ratio, rse):
            verdict = _degenerate_verdict("T_eff/T", ratio, rse)
        elif c["radius_ratio"] == 1:
            # M ∝ 1/T (Eq. 22): slopes >10x too large mean T_eff/T > 10
            verdict = _beyond_bound_verdict(ratio, rse, 10, "T_eff/T = ")
        else:
            verdict = "not testable here (the paper gives no value)"
        rows.append(
            run.case_row(
                "frictional chute: the temperature that fits the slope is far above the "
                "measured one (fitted, agreement with the slope by construction)",
                f"Figs. 9-10, 19-20 (Fig. {t['paper_figure']})",
                r["case"],
                f"T̄_eff / T̄_measured = {_fmt(ratio, rse)} (T fitted to the DEM slope)",
                ratio,
                rse,
                verdict,
            )
        )
    return rows or [
        _untestable(
            "frictional chute: effective temperature against the measured one",
            "Figs. 9-10, 19-20",
            "a DEM case with an effective theory temperature",
        )
    ]


def _linear_temperature_claims(run: _Run) -> list[dict]:
    """Frictional size mixtures: the linear effective temperature rises with height."""
    lin = [
        c
        for c in run.cases
        if c["engine"] in ("edmd", "dem")
        and (run.theo[c["case"]].get("effective_temperature") or {}).get("b") is not None
    ]
    rows = []
    for c in lin:
        eff = run.theo[c["case"]]["effective_temperature"]
        b, bse = float(eff["b"]), float(eff.get("b_se", math.nan))
        verdict = (
            _degenerate_verdict("dT_eff/dz", b, bse)
            if _degenerate(b, bse)
            else "reproduced"
            if b > 2 * bse
            else f"differs: dT_eff/dz = {_fmt(b, bse)}"
            if b + 2 * bse < 0
            else f"inconclusive: dT_eff/dz = {_fmt(b, bse)}"
        )
        rows.append(
            run.case_row(
                "frictional size mixture: the linear effective temperature increases with height",
                "Figs. 19-20",
                c["case"],
                f"T_eff = {eff['a']:.3g} + ({_fmt(b, bse)}) z",
                b,
                bse,
                verdict,
            )
        )
    return rows or [
        _untestable(
            "frictional size mixture: linear effective T increases with height",
            "Figs. 19-20",
            "a DEM case with effective_linear",
        )
    ]


def _linearity_claims(run: _Run) -> list[dict]:
    """Density segregation: ln(n1/n2) is nearly linear in height (straight-line χ²/dof)."""
    rows = []
    for t, r, c in run.slopes():
        if c["radius_ratio"] != 1 or not np.isfinite(r.get("fit_chi2_per_dof", math.nan)):
            continue
        chi = float(r["fit_chi2_per_dof"])
        rows.append(
            run.case_row(
                "density segregation: ln(n1/n2) varies nearly linearly with height",
                f"Sec. VI; Fig. {t['paper_figure']}",
                r["case"],
                f"straight-line fit chi2/dof = {chi:.3g} ({int(r['n_bins'])} bins)",
                chi,
                math.nan,
                "reproduced" if chi <= 2 else f"differs: chi2/dof = {chi:.3g}",
            )
        )
    return rows or [
        _untestable(
            "density segregation: ln(n1/n2) nearly linear",
            "Sec. VI",
            "a number-ratio figure with R = 1",
        )
    ]


#: The claims, in the order of the table (each step returns its rows).
#: Where the rows of the inelastic theory come from (beyond the paper).
BEYOND = "beyond the paper: GHD 2007 (docs/theory.md §12)"


def _inelastic_slope_rows(run: _Run) -> list[dict]:
    """Per chute case of an inelastic_theory figure: GHD's slope against the simulated one,
    beside the paper's theory with the measured T (both with propagated SEs)."""
    rows = []
    tables = [t for t in run.figure_tables if t["kind"] == "inelastic_theory"]
    seen = set()
    for t in tables:
        if not Path(t["csv"]).exists():
            continue
        for _, r in pd.read_csv(t["csv"]).iterrows():
            if r["case"] in seen or r["case"] not in run.by_name:
                continue
            seen.add(r["case"])
            conv = [run.converged(r["case"])]
            dev_g, dev_p = r["ghd_hcs_dev_in_se"], r["paper_dev_in_se"]
            dev_m = r.get("ghd_measured_dev_in_se", math.nan)
            closer = "closer to" if abs(dev_g) < abs(dev_p) else "farther from"
            finding = (
                f"slope simulated {_fmt(r['sim_slope'], r['sim_slope_se'])}; GHD (HCS T1/T2) "
                f"{_fmt(r['ghd_hcs_slope'], r['ghd_hcs_slope_se'])}, {dev_g:+.1f} SE; GHD "
                f"(measured T1/T2) "
                f"{_fmt(r.get('ghd_measured_slope'), r.get('ghd_measured_slope_se'))}, "
                f"{dev_m:+.1f} SE; paper's theory ({r['paper_variant']}) "
                f"{_fmt(r['paper_slope'], r['paper_slope_se'])}, {dev_p:+.1f} SE; theory/simulated"
                f" {r['ghd_hcs_over_sim']:.3g} (GHD) vs {r['paper_over_sim']:.3g} (paper)"
            )
            if isinstance(r.get("ghd_validity"), str) and r["ghd_validity"]:
                finding += f"; outside GHD's assumptions: {r['ghd_validity']}"
            if not np.isfinite(dev_g):
                verdict = "not testable here: no GHD solution on the fit range"
            elif abs(dev_g) <= AGREE_Z:
                verdict = "reproduced"
            else:
                verdict = (
                    f"differs: {dev_g:+.1f} SE ({closer} the simulation than the paper's theory, "
                    f"{dev_p:+.1f} SE)"
                )
            rows.append(
                _row(
                    "inelastic theory (GHD, measured T, HCS T1/T2) predicts the steady "
                    "ln(n1/n2) slope",
                    BEYOND,
                    [r["case"]],
                    finding,
                    dev_g,
                    math.nan,
                    verdict,
                    conv,
                )
            )
            tr_dev = r["T1_T2_dev_in_se"]
            if np.isfinite(r["T1_T2_measured"]):
                rows.append(
                    _row(
                        "inelastic theory: the homogeneous cooling state gives the species "
                        "temperature ratio T1/T2 of the flow",
                        BEYOND,
                        [r["case"]],
                        f"bulk T1/T2 measured {_fmt(r['T1_T2_measured'], r['T1_T2_measured_se'])}"
                        f", HCS {r['T1_T2_hcs']:.4g} ({tr_dev:+.1f} SE)",
                        r["T1_T2_measured"],
                        r["T1_T2_measured_se"],
                        "reproduced"
                        if abs(tr_dev) <= AGREE_Z
                        else f"differs: measured − HCS = {tr_dev:+.1f} SE",
                        conv,
                    )
                )
    return rows


def _inelastic_dynamics_rows(run: _Run) -> list[dict]:
    """Per dynamics case: tau_seg with GHD's mutual diffusion beside Enskog's."""
    rows = []
    for case, d in run.dynamics.items():
        if case not in run.by_name or "tau_predicted_ghd" not in d or d["tau_measured"] is None:
            continue  # no GHD prediction, or no measured tau_seg (relaxation not resolved)
        tm, tse = d["tau_measured"], d["tau_measured_se"]
        tg, te = d["tau_predicted_ghd"], d["tau_predicted"]
        z = (tg - tm) / tse if tse and np.isfinite(tse) else math.nan
        closer = "closer to" if abs(math.log(tg / tm)) < abs(math.log(te / tm)) else "farther from"
        rows.append(
            run.case_row(
                "inelastic theory: GHD's mutual diffusion gives the segregation time",
                BEYOND,
                case,
                f"tau_seg measured {_fmt(tm, tse)}; predicted with GHD D12 {tg:.3g} "
                f"({tg / tm:.3g}x), with Enskog D12 {te:.3g} ({te / tm:.3g}x)",
                tg / tm,
                math.nan,
                "reproduced"
                if abs(z) <= AGREE_Z
                else f"differs: factor {tg / tm:.3g} ({closer} the measured time than Enskog's)",
            )
        )
    return rows


def _inelastic_claims(run: _Run) -> list[dict]:
    """Beyond the paper: the GHD inelastic theory on the chute cases (slopes, T1/T2, tau_seg)."""
    rows = _inelastic_slope_rows(run) + _inelastic_dynamics_rows(run)
    return rows or [
        _untestable(
            "inelastic theory (GHD, measured T, HCS T1/T2) predicts the steady ln(n1/n2) slope",
            BEYOND,
            "an inelastic_theory figure of chute cases",
        )
    ]


_CLAIMS = (
    _segregation_sign_claims,
    _eq22_claims,
    _eq11_claims,
    _frictionless_chute_claims,
    _diffusion_claims,
    _frictional_factor_claims,
    _effective_temperature_claims,
    _linear_temperature_claims,
    _linearity_claims,
    _inelastic_claims,
)


def claims_table(
    cases: Sequence[Mapping],
    profiles_meta: Mapping[str, str],
    theory_meta: Mapping[str, str],
    figure_tables: Sequence[Mapping],
    chute_theory_tables: Sequence[Mapping] = (),
    dynamics_meta: Mapping[str, str] | None = None,
) -> pd.DataFrame:
    """Build the claims table from a run's outputs.

    Parameters
    ----------
    cases : sequence of mapping
        Case summaries (``case``, ``engine``, ``radius_ratio``, ``density_ratio``,
        ``theory_temperature``, ``label``).
    profiles_meta, theory_meta : mapping case -> path
        Each case's ``profiles.json`` and ``theory.json``.
    figure_tables : sequence of mapping
        Per figure: ``name``, ``kind``, ``paper_figure``, ``csv`` (its comparison table).
    chute_theory_tables : sequence of mapping
        Theory-only chute figures: ``name``, ``paper_figure``, ``radius_ratio``,
        ``density_ratio``, ``csv``.
    dynamics_meta : mapping case -> path, optional
        Each dynamics case's ``dynamics.json`` (:func:`analysis.comparison.dynamics.dynamics_case`).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`CLAIM_COLUMNS`, one row per claim and case (or per claim).
    """
    run = _Run(
        cases=cases,
        meta={c["case"]: _load_json(profiles_meta.get(c["case"])) for c in cases},
        theo={c["case"]: _load_json(theory_meta.get(c["case"])) for c in cases},
        figure_tables=figure_tables,
        chute_theory_tables=chute_theory_tables,
        dynamics={c: _load_json(p) for c, p in (dynamics_meta or {}).items()},
    )
    rows = [row for claims in _CLAIMS for row in claims(run)]
    for row in rows:
        row["short_window"] = _short_window_cases(run, row["cases"])
        row["regime"] = _regimes(run, row["cases"])
    return pd.DataFrame(rows, columns=list(CLAIM_COLUMNS))


def _regimes(run: _Run, cases: str) -> str:
    """The flow regimes of a row's cases (the cases' ``regime`` labels, each once, in order).

    A case without a label is named by its kind: ``isothermal box`` for an MC case,
    ``frictional chute (DEM)`` for a DEM chute.
    """
    by_name, out = run.by_name, []
    for n in (c.strip() for c in cases.split(",") if c.strip()):
        c = by_name.get(n, {})
        unlabelled = {"box": "isothermal box"}.get(c.get("kind"), "")
        if not unlabelled and c.get("engine") == "dem":
            unlabelled = "frictional chute (DEM)"
        label = c.get("regime") or unlabelled
        if label and label not in out:
            out.append(label)
    return "; ".join(out)


def _short_window_cases(run: _Run, cases: str) -> str:
    """The cases of a row (comma-separated) whose window the profiles.json flags short."""
    names = [c.strip() for c in cases.split(",") if c.strip()]
    return ", ".join(n for n in names if run.meta.get(n, {}).get("short_window"))


def claims_html(table: pd.DataFrame, convergence: pd.DataFrame) -> str:
    """A self-contained HTML page: the claims table and the cases the gate refused.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`claims_table`.
    convergence : pandas.DataFrame
        One row per case: ``case``, ``engine``, ``converged``, ``tau_seg``, ``t_start``,
        ``t_end``, ``needed_time``, ``reasons``.

    Returns
    -------
    str
    """
    bad = convergence[convergence["converged"] == False]  # noqa: E712
    style = (
        "<style>body{font-family:sans-serif;font-size:13px} table{border-collapse:collapse}"
        " td,th{border:1px solid #bbb;padding:3px 6px;vertical-align:top}"
        " .bad{color:#a00;font-weight:bold}</style>"
    )
    parts = [f"<html><head><meta charset='utf-8'>{style}</head><body>"]
    parts.append("<h2>Cases that did not converge</h2>")
    if bad.empty:
        parts.append("<p>None: every case passed the convergence gate.</p>")
    else:
        parts.append("<p class='bad'>NOT CONVERGED: " + ", ".join(bad["case"]) + "</p>")
        parts.append(bad.to_html(index=False, escape=True, na_rep=""))
    if "short_window" in convergence:
        short = convergence[convergence["short_window"] == True]  # noqa: E712
        if not short.empty:
            parts.append(
                "<p class='bad'>Short window (fewer than 10 integrated autocorrelation times of "
                "the gap): " + ", ".join(short["case"]) + "</p>"
            )
    parts.append("<h2>All cases</h2>")
    parts.append(convergence.to_html(index=False, escape=True, na_rep="", float_format="%.4g"))
    parts.append("<h2>The paper's claims</h2>")
    parts.append(table.to_html(index=False, escape=True, na_rep="", float_format="%.4g"))
    parts.append("</body></html>")
    return "\n".join(parts)


#: The verdict categories of a claims row, in the order the front page counts them (a verdict
#: string starts with its category; ``not converged (...)`` wraps the would-be verdict).
VERDICTS = ("reproduced", "differs", "inconclusive", "not testable here", "not converged")


def verdict_category(verdict: str) -> str:
    """The category (:data:`VERDICTS`) a verdict string belongs to.

    Examples
    --------
    >>> verdict_category("differs: chi2/bin = 2.25 (> 2)")
    'differs'
    >>> verdict_category("not converged (reproduced)")
    'not converged'
    """
    for category in VERDICTS:
        if verdict.startswith(category):
            return category
    raise ValueError(f"verdict {verdict!r} starts with none of {VERDICTS}")


def _rst_cell(text: str) -> str:
    """One cell of an RST ``csv-table`` (quotes doubled, line breaks flattened)."""
    return '"' + " ".join(str(text).split()).replace('"', '""') + '"'


def front_page(table: pd.DataFrame, convergence: pd.DataFrame, template: str) -> str:
    """The report's front page: verdict counts and regimes, the claims table, then the template.

    The page opens with this run's results (they belong to the run, not to a hand-written
    text): how many claims rows are reproduced, differ, are inconclusive, not testable or rest
    on a case that did not converge (:data:`VERDICTS`); the same counts per flow regime; the
    cases the gate refused or whose window is short; then the claims table, one row per claim
    and regime with its verdict counts (the per-case numbers are in ``claims.html``). The
    static description follows (``workflow/report/workflow.rst``: its title is kept on top).
    The generated part is wrapped in ``{% raw %}`` so that Snakemake's Jinja rendering of the
    page leaves the claims' text alone.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`claims_table`.
    convergence : pandas.DataFrame
        :func:`convergence_summary` (``case``, ``converged``, ``short_window``).
    template : str
        The static front page (RST with Jinja expressions), whose first two lines are the
        title and its underline.

    Returns
    -------
    str
        RST.
    """
    category = table["verdict"].map(verdict_category)
    regime = table["regime"].fillna("").replace("", "no case (theory only, or not testable)")
    counts = category.value_counts()

    def _counts(c: pd.Series) -> str:
        return ", ".join(f"{int((c == v).sum())} {v}" for v in VERDICTS if (c == v).any())

    lines = ["{% raw %}", ""]
    lines.append(
        f"**This run's verdicts** ({len(table)} claims rows): "
        + ", ".join(f"**{int(counts.get(v, 0))}** {v}" for v in VERDICTS)
        + ". Each verdict is computed from the row's numbers (claims.html_, claims.csv_)."
    )
    lines += ["", "**By regime** (rows per flow regime of their cases):", ""]
    for name in dict.fromkeys(regime):
        lines.append(f"- {name}: {_counts(category[regime == name])}")
    bad = convergence.loc[convergence["converged"] == False, "case"]  # noqa: E712
    lines += ["", "**Not converged**: " + (", ".join(bad) if len(bad) else "none") + "."]
    if "short_window" in convergence:
        short = convergence.loc[convergence["short_window"] == True, "case"]  # noqa: E712
        lines[-1] += " **Short window**: " + (", ".join(short) if len(short) else "none") + "."
    lines += [
        "",
        ".. csv-table:: The claims: verdict counts per claim and regime",
        '   :header: "claim", "paper", "regime", "rows", "verdicts"',
        "   :widths: 45, 12, 25, 5, 25",
        "",
    ]
    grouped = table.assign(_category=category, _regime=regime).groupby(
        ["claim", "_regime"], sort=False
    )
    for (claim, reg), rows in grouped:
        cells = (claim, rows["paper"].iloc[0], reg, len(rows), _counts(rows["_category"]))
        lines.append("   " + ", ".join(_rst_cell(c) for c in cells))
    lines += ["", "{% endraw %}", ""]
    title, _, rest = template.partition("\n")
    underline, _, body = rest.partition("\n")
    return "\n".join([title, underline, "", *lines, body.lstrip("\n")])


def convergence_summary(cases: Sequence[Mapping], profiles_meta: Mapping[str, str]) -> pd.DataFrame:
    """One row per case from its ``profiles.json``: the gate's decision and its numbers."""
    rows = []
    for c in cases:
        m = _load_json(profiles_meta.get(c["case"]))
        rep = m.get("convergence") or {}
        gap = rep.get("gap") or {}
        sl = rep.get("slope") or {}
        rows.append(
            {
                "case": c["case"],
                "engine": c["engine"],
                "converged": m.get("converged"),
                "tau_seg": rep.get("tau_seg"),
                "t_start": rep.get("t_start"),
                "t_end": rep.get("t_end"),
                "needed_time": rep.get("needed_time"),
                "gap": gap.get("mean"),
                "gap_se": gap.get("se"),
                "slope": sl.get("mean"),
                "slope_se": sl.get("se"),
                "n_blocks": rep.get("n_blocks"),
                "window_over_tau_int": m.get("window_over_tau_int"),
                "short_window": m.get("short_window"),
                "engine_record": m.get("convergence_agreement"),
                "reasons": "; ".join(rep.get("reasons", [])),
            }
        )
    return pd.DataFrame(rows)
