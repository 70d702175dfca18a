"""Rule claims_table: the paper's claims with this run's numbers and verdicts
(analysis.report.claims)."""

from pathlib import Path

from analysis.report.claims import claims_html, claims_table, convergence_summary, front_page
from granseg.io import atomic_write_text, route_log


def main(
    profiles: list[str],
    theory: list[str],
    figure_csvs: list[str],
    chute_theory_csvs: list[str],
    out_csv: str,
    out_html: str,
    out_convergence: str,
    cases: list[dict],
    figures: list[dict],
    chute_theory: list[dict],
    dynamics: list[str] = (),
    front_page_template: str | None = None,
    out_front_page: str | None = None,
) -> None:
    by_case = {Path(p).parent.name: p for p in profiles}
    theory_by_case = {Path(p).parent.name: p for p in theory}
    figure_tables = [{**f, "csv": c} for f, c in zip(figures, figure_csvs, strict=True)]
    chute_tables = [{**f, "csv": c} for f, c in zip(chute_theory, chute_theory_csvs, strict=True)]
    dynamics_by_case = {Path(p).parent.name: p for p in dynamics}
    table = claims_table(
        cases, by_case, theory_by_case, figure_tables, chute_tables, dynamics_by_case
    )
    summary = convergence_summary(cases, by_case)
    atomic_write_text(out_csv, table.to_csv(index=False, float_format="%.6g"))
    atomic_write_text(out_convergence, summary.to_csv(index=False, float_format="%.6g"))
    atomic_write_text(out_html, claims_html(table, summary))
    if out_front_page is not None:
        template = Path(front_page_template).read_text()
        atomic_write_text(out_front_page, front_page(table, summary, template))


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(
        list(snakemake.input.profiles),
        list(snakemake.input.theory),
        list(snakemake.input.figures),
        list(snakemake.input.chute_theory),
        snakemake.output.csv,
        snakemake.output.html,
        snakemake.output.convergence,
        list(snakemake.params.cases),
        list(snakemake.params.figures),
        list(snakemake.params.chute_theory),
        list(snakemake.input.dynamics),
        snakemake.input.front_page_template,
        snakemake.output.front_page,
    )
