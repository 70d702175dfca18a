"""Rule simulate_mc: Metropolis MC sedimentation of one case (hardspheres.mc.run_mc)."""

import logging
import sys

from hardspheres.mc import run_mc


def main(frames: str, meta: str, run: dict) -> None:
    run_mc(frames, meta, progress=True, **run)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(snakemake.output.frames, snakemake.output.meta, dict(snakemake.params.run))
