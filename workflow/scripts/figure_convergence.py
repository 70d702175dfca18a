"""Rule figure_convergence: the convergence panel of one chute case (analysis.figures)."""

import logging
import sys

from analysis.figures import figure_convergence


def main(series: str, meta: str, png: str, csv: str, case: dict) -> None:
    figure_convergence(series, meta, png, csv, case=case)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(
        snakemake.input.series,
        snakemake.input.meta,
        snakemake.output.png,
        snakemake.output.csv,
        dict(snakemake.params.case),
    )
