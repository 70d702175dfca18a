"""Rule figure_dynamics: gap series and the tau_seg table of one engine (analysis.dynamics)."""

import logging
import sys

from analysis.dynamics import figure_dynamics


def main(jsons: list[str], labels: list[str], png: str, csv: str, title: str) -> None:
    figure_dynamics(jsons, labels, png, csv, title)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(
        list(snakemake.input),
        list(snakemake.params.labels),
        snakemake.output.png,
        snakemake.output.csv,
        snakemake.params.title,
    )
