# Paper-length runs: `make report CONFIG=config/paper.yaml`.
# Extends config/config.yaml (same cases and figures) with ten times longer Monte Carlo runs, the
# paper's 14 x 10 d DEM cross-section with 1000 grains (dt = t_c/50), and writes to a separate
# results folder, so the default results are kept.
results_dir: results_paper

mc:
  equilibration_sweeps: 20000
  production_sweeps: 2000000
  frame_interval: 500
  checkpoint_interval: 50000

dem:
  n1: 500                   # the paper's 1000 grains on 14 x 10 d (composition assumed 500 + 500)
  n2: 500
  lx: 14.0
  ly: 10.0
  steps_per_contact: 50.0
  convergence: {chunk: 250.0, min_time: 1000.0, max_time: 3000.0, max_wall_s: 7200}

cases:                      # the DEM size cases at equal solid volume on 14 x 10 d
  dem_R0.9: {n1: 500, n2: 686}
  dem_R0.7: {n1: 500, n2: 1458}
  dem_R0.5: {n1: 500, n2: 4000}
