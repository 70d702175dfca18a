"""Rule solve_chute_case_theory: chute theory of one simulated case
(analysis.comparison.predict)."""

import logging
import sys

from analysis.comparison.predict import chute_prediction


def main(profiles: str, csv: str, variants: str, meta: str, settings: dict) -> None:
    chute_prediction(profiles, csv, variants, meta, **settings)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(
        snakemake.input.profiles,
        snakemake.output.csv,
        snakemake.output.variants,
        snakemake.output.meta,
        dict(snakemake.params.settings),
    )
