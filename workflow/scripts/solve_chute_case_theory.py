"""Rule solve_chute_case_theory: chute theory of one simulated case
(analysis.comparison.predict)."""

from analysis.comparison.predict import chute_prediction
from granseg.io import route_log


def main(profiles: str, csv: str, variants: str, meta: str, settings: dict) -> None:
    chute_prediction(profiles, csv, variants, meta, **settings)


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(
        snakemake.input.profiles,
        snakemake.output.csv,
        snakemake.output.variants,
        snakemake.output.meta,
        dict(snakemake.params.settings),
    )
