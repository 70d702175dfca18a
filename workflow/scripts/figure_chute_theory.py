"""Rule figure_chute_theory: theory-only chute figure and its table (analysis.figures)."""

import logging
import sys

from analysis.figures import figure_chute_theory


def main(theory: str, png: str, csv: str, figure: dict) -> None:
    figure_chute_theory(theory, png, csv, **figure)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(
        snakemake.input.theory,
        snakemake.output.png,
        snakemake.output.csv,
        dict(snakemake.params.figure),
    )
