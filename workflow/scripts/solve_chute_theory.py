"""Rule solve_chute_theory: theory-only chute profiles (theory.ablations.solve_chute_theory)."""

import logging
import sys

from theory.ablations import solve_chute_theory


def main(csv: str, meta: str, settings: dict) -> None:
    solve_chute_theory(csv, meta, **settings)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(snakemake.output.csv, snakemake.output.meta, dict(snakemake.params.settings))
