"""Rule dynamics: measured against predicted gap relaxation of a chute case
(analysis.comparison.dynamics)."""

import logging
import sys

from analysis.comparison.dynamics import dynamics_case


def main(frames: str, meta: str, profiles: str, out: str, settings: dict) -> None:
    dynamics_case(frames, meta, profiles, out, **settings)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(
        snakemake.input.frames,
        snakemake.input.meta,
        snakemake.input.profiles,
        snakemake.output[0],
        dict(snakemake.params.settings),
    )
