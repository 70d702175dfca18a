"""Rule simulate_edmd: inelastic hard-sphere chute flow of one case (hardspheres.edmd.run_edmd)."""

import logging
import sys

from hardspheres.edmd import run_edmd


def main(frames: str, meta: str, run: dict) -> None:
    run_edmd(frames, meta, progress=True, **run)


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(snakemake.output.frames, snakemake.output.meta, dict(snakemake.params.run))
