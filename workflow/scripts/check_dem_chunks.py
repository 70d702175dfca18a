"""Rule check_dem_chunks: in-run chunk profiles vs dump profiles (lammps_inputs.workflow)."""

import json
import logging

from granseg.io import route_log
from lammps_inputs.workflow import check_chunk_profiles


def main(
    chunks: list[str],
    simulation: str,
    profiles: str,
    profiles_meta: str,
    out: str,
    case: str,
    masses: tuple[float, float],
    n_blocks: int,
) -> None:
    with open(simulation) as fh:
        sim = json.load(fh)
    with open(profiles_meta) as fh:
        pmeta = json.load(fh)
    table = check_chunk_profiles(
        chunks, profiles, pmeta, sim, out, case=case, masses=masses, n_blocks=n_blocks
    )
    logging.info("chunk check of %s:\n%s", case, table.to_string(index=False))


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(
        [snakemake.input.chunks_1, snakemake.input.chunks_2],
        snakemake.input.simulation,
        snakemake.input.profiles,
        snakemake.input.profiles_meta,
        snakemake.output[0],
        snakemake.params.case,
        tuple(float(m) for m in snakemake.params.masses),
        int(snakemake.params.n_blocks),
    )
