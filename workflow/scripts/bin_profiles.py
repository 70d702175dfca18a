"""Rule bin_profiles: height profiles of one case's frames
(analysis.observables.profiles.bin_profiles)."""

import json

from analysis.observables.profiles import bin_profiles
from analysis.reading.reader import scan_dump
from analysis.reading.records import run_record_frames
from granseg.io import route_log


def main(
    frames: str,
    sim_meta: str,
    csv: str,
    meta: str,
    convergence_csv: str,
    binning: dict,
    case: dict,
    blocks: str | None = None,
    gate: dict | None = None,
) -> None:
    with open(sim_meta) as fh:
        simulation = json.load(fh)
    # the base plane (z_origin), the frame times in sqrt(R1/g) and the earliest analysable time
    run = run_record_frames(
        simulation, scan_dump(frames).steps, binning["length_scale"], binning["velocity_scale"]
    )
    bin_profiles(
        frames,
        csv,
        meta,
        meta={**case, "simulation": simulation},
        z_origin=run["z_origin"],
        times=run["times"],
        t_min=run["t_min"],
        convergence_csv=convergence_csv,
        loop_convergence=simulation.get("convergence"),
        blocks_path=blocks,
        gate=gate,
        **binning,
    )


if __name__ == "__main__":
    route_log(snakemake.log[0])
    binning = dict(snakemake.params.binning)
    binning["masses"] = {int(k): float(v) for k, v in binning["masses"].items()}
    main(
        snakemake.input.frames,
        snakemake.input.meta,
        snakemake.output.csv,
        snakemake.output.meta,
        snakemake.output.convergence,
        binning,
        dict(snakemake.params.case),
        snakemake.output.blocks,
        dict(snakemake.params.gate),
    )
