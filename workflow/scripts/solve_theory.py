"""Rule solve_theory: isothermal kinetic-theory profiles of one case
(analysis.comparison.predict)."""

import logging
import sys

from analysis.comparison.predict import isothermal_prediction


def main(profiles: str, csv: str, meta: str, settings: dict) -> None:
    isothermal_prediction(profiles, csv, meta, **settings)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(
        snakemake.input.profiles,
        snakemake.output.csv,
        snakemake.output.meta,
        dict(snakemake.params.settings),
    )
