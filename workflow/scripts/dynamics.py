"""Rule dynamics: measured against predicted gap relaxation of a chute case
(analysis.comparison.dynamics)."""

from analysis.comparison.dynamics import dynamics_case
from granseg.io import route_log


def main(frames: str, meta: str, profiles: str, out: str, settings: dict) -> None:
    dynamics_case(frames, meta, profiles, out, **settings)


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(
        snakemake.input.frames,
        snakemake.input.meta,
        snakemake.input.profiles,
        snakemake.output[0],
        dict(snakemake.params.settings),
    )
