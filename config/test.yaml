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
  # run until converged: at least the 1800 sweeps above, at most 3000 (sweeps; wall in s)
  convergence: {chunk: 600, min_time: 1800, max_time: 3000, max_wall_s: 120}

edmd:                     # the steady 600-sphere chute of the default config, shorter
  n1: 300
  n2: 300
  box_width: 30.0
  base_bead_radius: 0.5
  base_layout: square
  base_spacing: 1.5
  base_jitter: 0.0
  restitution: 0.9
  restitution_base: 0.9
  equilibration_time: 300.0
  production_time: 400.0
  frame_interval: 2.0
  checkpoint_interval: 100.0
  tc: 1.0e-5
  # at least the 700 time units above and no more (sqrt(R1/g); wall in s): unconverged runs are recorded
  convergence: {chunk: 350, min_time: 700, max_time: 700, max_wall_s: 300}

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
  edmd_rho0.5: {engine: edmd, radius_ratio: 1.0, density_ratio: 0.5, beta_deg: 12.0, seed: 9, z0: 3.5, agreement_height: 2.0}
  # a size mixture under a lid, after a kick (per-case settings of the edmd block)
  edmd_R0.7: {engine: edmd, radius_ratio: 0.7, density_ratio: 1.0, beta_deg: 14.0, seed: 10, z0: 4.0, agreement_height: 2.0,
              settings: {lid_height: 16.0, base_spacing: 1.25, kick_angle: 16.0, kick_time: 50.0}}

figures:
  fig03: {kind: number_density,  paper_figure: 3,  cases: [rho0.5_T1]}
  fig04: {kind: number_ratio,    paper_figure: 4,  cases: [rho0.5_T1]}
  fig14: {kind: volume_fraction, paper_figure: 14, cases: [rho0.5_T1, R0.7_T1]}
  fig06: {kind: temperature,     paper_figure: 6,  cases: [edmd_rho0.5]}
  fig07: {kind: number_ratio,    paper_figure: 7,  cases: [edmd_rho0.5]}
  fig16: {kind: number_ratio,    paper_figure: 16, cases: [edmd_R0.7]}
  # segregation map over the size sweep below plus the hand-written R0.7_T1 (same density and T)
  map_R: {kind: segregation_map, paper_figure: 13, cases: [R0.7_T1, mcR], title: "ln(n1/n2) slope against R"}
  regime: {kind: regime_map, paper_figure: 5, cases: [tiny]}
  ghd: {kind: inelastic_theory, paper_figure: 16, cases: [edmd_rho0.5, edmd_R0.7]}

# a tiny regime map: the dense 12-degree free-surface flow and a 30-degree runaway
regime_maps:
  tiny:
    mixtures: [{radius_ratio: 1.0, density_ratio: 0.5}]
    beta_deg: [12.0, 30.0]
    bases: [{base_layout: square, base_spacing: 1.5}]
    boundaries: [null]
    duration: 300.0
    seed: 31
    settings: {frame_interval: 4.0}

# a tiny sweep: two generated MC cases (mcR_R0.5, mcR_R1), seeds derived from seed 21
sweeps:
  mcR:
    base: {engine: mc, density_ratio: 1.0, temperature: 1.0}
    grid: {radius_ratio: [0.5, 1.0]}
    seed: 21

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

widom: {cases: [rho0.5_T1], insertions: 20, z_max: 20.0, frame_stride: 3, n_blocks: 5}
dynamics: {cases: [edmd_R0.7], prediction_times: 30, frame_stride: 4}
