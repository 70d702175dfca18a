# Paper-length runs: `make report CONFIG=config/paper.yaml`.
# Extends config/config.yaml (same cases and figures; `extends:` below) with ten times longer Monte Carlo runs and
# writes to a separate results folder, so the default results are kept.
extends: config/config.yaml
results_dir: results_paper

mc:
  equilibration_sweeps: 20000
  production_sweeps: 2000000
  frame_interval: 500
  checkpoint_interval: 50000
