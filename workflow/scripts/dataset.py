"""Rule dataset: every case's profiles, theory curves and metadata as one table."""

import logging

from granseg.dataset import build, write
from granseg.io import route_log


def main(cases: dict, parquet: str, sidecar: str) -> None:
    table = build(cases)
    written = write(table, parquet)
    if str(written) != sidecar:
        raise ValueError(f"dataset: sidecar written to {written}, but the rule declares {sidecar}")
    logging.info("dataset: %d rows of %d cases in %s", len(table), len(cases), parquet)


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(
        {name: dict(files) for name, files in snakemake.params.cases.items()},
        snakemake.output.parquet,
        snakemake.output.sidecar,
    )
