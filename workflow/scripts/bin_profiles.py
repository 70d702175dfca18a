"""Rule bin_profiles: height profiles of one case's frames (analysis.profiles.bin_profiles)."""

import json
import logging
import sys

from analysis.profiles import bin_profiles


def main(frames: str, sim_meta: str, csv: str, meta: str, binning: dict, case: dict) -> None:
    with open(sim_meta) as fh:
        simulation = json.load(fh)
    # chute engines record where their base ends (z_origin, in R1); the MC floor is z = 0
    z_origin = float(simulation.get("z_origin", 0.0))
    bin_profiles(
        frames, csv, meta, meta={**case, "simulation": simulation}, z_origin=z_origin, **binning
    )


if __name__ == "__main__":
    sys.stderr = open(snakemake.log[0], "w", buffering=1)
    logging.basicConfig(stream=sys.stderr, level=logging.INFO)
    binning = dict(snakemake.params.binning)
    binning["masses"] = {int(k): float(v) for k, v in binning["masses"].items()}
    main(
        snakemake.input.frames,
        snakemake.input.meta,
        snakemake.output.csv,
        snakemake.output.meta,
        binning,
        dict(snakemake.params.case),
    )
