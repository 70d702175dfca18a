# Paper-length runs: `make report CONFIG=config/paper.yaml`.
# Extends config/config.yaml (same cases and figures; `extends:` below) with ten times longer Monte Carlo runs, about
# eight times longer EDMD runs, the extra 12- and 14-degree EDMD cases, the paper's 14 x 10 d DEM
# cross-section with 1000 grains (dt = t_c/50), and writes to a separate results folder, so the
# default results are kept.
extends: config/config.yaml
results_dir: results_paper

mc:
  equilibration_sweeps: 20000
  production_sweeps: 2000000
  frame_interval: 500
  checkpoint_interval: 50000
  convergence: {chunk: 500000, min_time: 2020000, max_time: 4020000, max_wall_s: 7200}

edmd:                       # the default's frictionless chutes (both regimes), about eight times longer
  convergence: {chunk: 1000.0, min_time: 10000.0, max_time: 20000.0, max_wall_s: 7200}

dem:
  n1: 500                   # the paper's 1000 grains on 14 x 10 d (composition assumed 500 + 500)
  n2: 500
  lx: 14.0
  ly: 10.0
  steps_per_contact: 50.0
  convergence: {chunk: 250.0, min_time: 1000.0, max_time: 3000.0, max_wall_s: 7200}

cases:
  # Extra EDMD cases (not the paper's conditions): the 12-degree free-surface density family on the
  # square base of spacing 1.5 (the gap grows until t ~ 600) and the 14-degree size family under a
  # lid 16 R1 above the base after a 50-unit kick at 16 degrees (README).
  edmd12_rho0.5:  {engine: edmd, radius_ratio: 1.0, density_ratio: 0.5,  beta_deg: 12.0, seed: 311, z0: 3.5, agreement_height: 2.0,
                   settings: {lid_height: null, base_spacing: 1.5, equilibration_time: 1000.0, production_time: 2000.0}}
  edmd12_rho0.25: {engine: edmd, radius_ratio: 1.0, density_ratio: 0.25, beta_deg: 12.0, seed: 312, z0: 3.5, agreement_height: 2.0,
                   settings: {lid_height: null, base_spacing: 1.5, equilibration_time: 1000.0, production_time: 2000.0}}
  edmd12_rho0.75: {engine: edmd, radius_ratio: 1.0, density_ratio: 0.75, beta_deg: 12.0, seed: 313, z0: 3.5, agreement_height: 2.0,
                   settings: {lid_height: null, base_spacing: 1.5, equilibration_time: 1000.0, production_time: 2000.0}}
  edmd14_R0.5: {engine: edmd, radius_ratio: 0.5, density_ratio: 1.0, beta_deg: 14.0, seed: 331, z0: 4.0, agreement_height: 2.0,
                settings: {lid_height: 16.0, kick_angle: 16.0, kick_time: 50.0, equilibration_time: 500.0, production_time: 2000.0}}
  edmd14_R0.7: {engine: edmd, radius_ratio: 0.7, density_ratio: 1.0, beta_deg: 14.0, seed: 332, z0: 4.0, agreement_height: 2.0,
                settings: {lid_height: 16.0, kick_angle: 16.0, kick_time: 50.0, equilibration_time: 500.0, production_time: 2000.0}}
  edmd14_R0.9: {engine: edmd, radius_ratio: 0.9, density_ratio: 1.0, beta_deg: 14.0, seed: 333, z0: 4.0, agreement_height: 2.0,
                settings: {lid_height: 16.0, kick_angle: 16.0, kick_time: 50.0, equilibration_time: 500.0, production_time: 2000.0}}
  # the DEM cases of config/full.yaml (not in the default), here on 14 x 10 d; size cases at equal
  # solid volume
  dem_rho0.75: {engine: dem, radius_ratio: 1.0, density_ratio: 0.75, beta_deg: 24.0, seed: 403, z0: 10.0, agreement_height: 8.0, theory_temperature: effective_constant}
  dem_rho0.25: {engine: dem, radius_ratio: 1.0, density_ratio: 0.25, beta_deg: 24.0, seed: 402, z0: 10.0, agreement_height: 8.0, theory_temperature: effective_constant}
  dem_R0.9: {n1: 500, n2: 686}
  dem_R0.7: {engine: dem, radius_ratio: 0.7, density_ratio: 1.0, beta_deg: 26.0, seed: 502, n1: 500, n2: 1458, z0: 10.0, agreement_height: 8.0, theory_temperature: effective_linear}
  dem_R0.5: {engine: dem, radius_ratio: 0.5, density_ratio: 1.0, beta_deg: 24.0, seed: 503, n1: 500, n2: 4000, z0: 10.0,
             agreement_height: 8.0, theory_temperature: effective_linear}

figures:
  fig10: {kind: number_ratio, paper_figure: 10, cases: [dem_rho0.5, dem_rho0.25, dem_rho0.75]}
  fig07_12deg: {kind: number_ratio, paper_figure: 7, cases: [edmd12_rho0.5, edmd12_rho0.25, edmd12_rho0.75], title: "Fig. 7 at 12 degrees with a free surface"}
  fig20: {kind: number_ratio, paper_figure: 20, cases: [dem_R0.5, dem_R0.7, dem_R0.9]}
  fig16_14deg: {kind: number_ratio, paper_figure: 16, cases: [edmd14_R0.5, edmd14_R0.7, edmd14_R0.9], title: "Fig. 16 at 14 degrees under a lid 16 R1 high"}
  map_edmd_R: {kind: segregation_map, paper_figure: 16, cases: [edmd_R],
               title: "Segregation map: ln(n1/n2) slope against the size ratio (EDMD chute, 25 degrees, lid 10 R1)"}

sweeps:
  # the default's MC size sweep at paper length
  mc_R:
    base:
      settings: {production_sweeps: 2000000, convergence: {chunk: 500000, min_time: 2020000, max_time: 4020000}}
  # Cluster-sized chute sweep: the 25-degree lidded EDMD chute of Figs. 15-17 over seven size ratios,
  # each run until converged at the paper length of the edmd block above (10 000-20 000 time units,
  # a wall budget of 2 h each): seven independent single-core jobs, sized for the SLURM profile.
  edmd_R:
    base: {engine: edmd, density_ratio: 1.0, beta_deg: 25.0, z0: 3.0, agreement_height: 2.0}
    grid: {radius_ratio: [0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]}
    seed: 351

# The cluster-sized regime map: both mixtures, ten angles, five bases (two layouts besides the
# default's square lattices), free surface and three lids; 400 runs of 2000 time units.
regime_maps:
  frictionless:
    beta_deg: [10.0, 11.0, 12.0, 13.0, 14.0, 15.0, 17.0, 20.0, 22.5, 25.0]
    bases:
      - {base_layout: hex, base_spacing: 1.7}
      - {base_layout: hex, base_spacing: 1.5}
      - {base_layout: square, base_spacing: 1.4}
      - {base_layout: square, base_spacing: 1.25}
      - {base_layout: random, base_spacing: 1.0}
    boundaries: [null, 9.0, 10.0, 16.0]
    duration: 2000.0

dynamics:                   # the default's chute cases and the R = 0.5 DEM case
  cases: [edmd_rho0.5, edmd_rho0.25, edmd_rho0.75, edmd_R0.5, edmd_R0.7, edmd_R0.9,
          edmd25_rho0.5, edmd25_rho0.25, edmd25_rho0.75, edmd25_R0.5, edmd25_R0.7, edmd25_R0.9,
          dem_rho0.5, dem_rho0.25, dem_rho0.75, dem_R0.5, dem_R0.7, dem_R0.9]
