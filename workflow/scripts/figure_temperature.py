"""Rule figure_temperature: one report figure and its comparison table (analysis.figures)."""

import logging
import sys

from analysis.figures import figure_temperature


def main(profiles: list[str], theory: list[str], png: str, csv: str, figure: dict) -> None:
    figure_temperature(profiles, theory, png, csv, **figure)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(
        list(snakemake.input.profiles),
        list(snakemake.input.theory),
        snakemake.output.png,
        snakemake.output.csv,
        dict(snakemake.params.figure),
    )
