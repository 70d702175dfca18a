"""Rule solve_theory: isothermal kinetic-theory profiles of one case
(analysis.comparison.predict)."""

from analysis.comparison.predict import isothermal_prediction
from granseg.io import route_log


def main(profiles: str, csv: str, meta: str, settings: dict) -> None:
    isothermal_prediction(profiles, csv, meta, **settings)


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(
        snakemake.input.profiles,
        snakemake.output.csv,
        snakemake.output.meta,
        dict(snakemake.params.settings),
    )
