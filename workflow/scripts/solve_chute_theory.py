"""Rule solve_chute_theory: theory-only chute profiles (theory.ablations.solve_chute_theory)."""

from granseg.io import route_log
from theory.ablations import solve_chute_theory


def main(csv: str, meta: str, settings: dict) -> None:
    solve_chute_theory(csv, meta, **settings)


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(snakemake.output.csv, snakemake.output.meta, dict(snakemake.params.settings))
