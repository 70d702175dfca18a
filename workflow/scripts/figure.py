"""Rule figure: one report figure and its table, drawn by the plotting function of its kind
(analysis.report.figure_kinds.FIGURE_KINDS) from the inputs the kind names."""

from analysis.report.figure_kinds import plotting_function
from granseg.io import route_log


def main(
    kind: str, profiles: list[str], theory: list[str], png: str, csv: str, figure: dict
) -> None:
    plotting_function(kind)(profiles, theory, png, csv, **figure)


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(
        snakemake.params.kind,
        list(snakemake.input.profiles),
        list(snakemake.input.theory),
        snakemake.output.png,
        snakemake.output.csv,
        dict(snakemake.params.figure),
    )
