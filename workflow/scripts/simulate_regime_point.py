"""Rule simulate_regime_point: one regime-map point, run for a fixed time
(hardspheres.edmd.run_regime_point); a bed that comes to rest is recorded, not an error."""

import logging

from granseg.io import route_log
from hardspheres.edmd import run_regime_point


def main(frames: str, meta: str, settings: dict, duration: float) -> None:
    rec = run_regime_point(frames, meta, duration=duration, settings=settings)
    logging.info("ran to t = %g (stopped: %s)", rec["time"], rec["stopped"])


if __name__ == "__main__":
    route_log(snakemake.log[0])
    main(
        snakemake.output.frames,
        snakemake.output.meta,
        dict(snakemake.params.settings),
        float(snakemake.params.duration),
    )
