"""Rule measure_regime_point: classify one regime-map run and measure it if steady
(analysis.observables.regime.measure_regime_point)."""

import logging

from analysis.observables.regime import measure_regime_point
from granseg.io import route_log


def main(meta: str, frames: str, out: str, point: dict, rule: dict, **kw) -> None:
    rec = measure_regime_point(meta, frames, out, point=point, rule=rule, **kw)
    logging.info("%s: %s", point["name"], rec["classification"]["reason"])


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(
        snakemake.input.meta,
        snakemake.input.frames,
        snakemake.output.json,
        dict(snakemake.params.point),
        dict(snakemake.params.rule),
        dense_nu=float(snakemake.params.dense_nu),
        bin_width=float(snakemake.params.bin_width),
        z_max=float(snakemake.params.z_max),
        n_blocks=int(snakemake.params.n_blocks),
    )
