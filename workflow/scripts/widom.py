"""Rule widom: Widom insertion profile and the Eq. 61 test of one MC case
(analysis.comparison.widom)."""

import logging
import sys

from analysis.comparison.widom import widom_case


def main(frames: str, csv: str, meta: str, settings: dict) -> None:
    widom_case(frames, csv, meta, **settings)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(
        snakemake.input.frames,
        snakemake.output.csv,
        snakemake.output.meta,
        dict(snakemake.params.settings),
    )
