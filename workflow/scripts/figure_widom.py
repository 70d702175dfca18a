"""Rule figure_widom: measured mu_i^E(z) against BMCSL and the Eq. 61 table (analysis.widom)."""

import logging
import sys

from analysis.widom import figure_widom


def main(csvs: list[str], metas: list[str], labels: list[str], png: str, csv: str) -> None:
    figure_widom(csvs, metas, labels, png, csv)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(
        list(snakemake.input.csv),
        list(snakemake.input.meta),
        list(snakemake.params.labels),
        snakemake.output.png,
        snakemake.output.csv,
    )
