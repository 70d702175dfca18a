# Tiny configuration for the end-to-end workflow test (tests/workflow/test_workflow.py):
# every rule and figure kind on small, short runs. Not for physics.
results_dir: results_test

mc:
  n1: 60
  n2: 60
  box_width: 16.0
  lid_height: 60.0
  equilibration_sweeps: 300
  production_sweeps: 1500
  frame_interval: 10
  checkpoint_interval: 500
  swap_fraction: 0.1
  target_acceptance: 0.4

profiles:
  bin_width: 0.5
  z_max: 40.0
  n_blocks: 5

theory:
  z0: 4.0
  z0_window: 1.0
  max_relative_error: 0.3
  agreement_height: 6.0
  dilute_volume_fraction: 0.2

cases:
  rho0.5_T1: {engine: mc, radius_ratio: 1.0, density_ratio: 0.5, temperature: 1.0, seed: 7}
  R0.7_T1:   {engine: mc, radius_ratio: 0.7, density_ratio: 1.0, temperature: 1.0, seed: 8}

figures:
  fig03: {kind: number_density,  paper_figure: 3,  cases: [rho0.5_T1]}
  fig04: {kind: number_ratio,    paper_figure: 4,  cases: [rho0.5_T1]}
  fig14: {kind: volume_fraction, paper_figure: 14, cases: [rho0.5_T1, R0.7_T1]}

chute_theory:
  fig08:
    paper_figure: 8
    radius_ratio: 1.0
    density_ratio: 0.5
    beta_deg: 25.0
    z0: 4.0
    nu0: 0.3
    x0: 0.5
    temperature_coefficients: [0.5, 0.04]
    temperature_source: "stand-in T = 0.5 + 0.04 z"
    z_min: 1.0
    z_max: 12.0
