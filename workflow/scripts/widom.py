"""Rule widom: Widom insertion profile and the Eq. 61 test of one MC case
(analysis.comparison.widom)."""

from analysis.comparison.widom import widom_case
from granseg.io import route_log


def main(frames: str, csv: str, meta: str, settings: dict) -> None:
    widom_case(frames, csv, meta, **settings)


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(
        snakemake.input.frames,
        snakemake.output.csv,
        snakemake.output.meta,
        dict(snakemake.params.settings),
    )
