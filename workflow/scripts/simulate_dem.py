"""Rule simulate_dem: LAMMPS DEM chute flow of one case (lammps_inputs.workflow.simulate_dem_case).

The rule's log is the LAMMPS log (the rendered input appends to it); this script's own messages
go to Snakemake's stderr.
"""

import logging
import sys

from lammps_inputs.workflow import simulate_dem_case


def main(frames: str, meta: str, chunks: list[str], log: str, workdir: str, run: dict,
         bin_width: float) -> None:
    simulate_dem_case(
        frames, meta, chunks, workdir=workdir, log_path=log, bin_width=bin_width, **run
    )


if __name__ == "__main__":
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    main(
        snakemake.output.frames,
        snakemake.output.meta,
        [snakemake.output.chunks_1, snakemake.output.chunks_2],
        snakemake.log[0],
        snakemake.params.workdir,
        dict(snakemake.params.run),
        float(snakemake.params.bin_width),
    )
