# granseg default configuration.
#
# Every case of the paper's isothermal elastic Monte Carlo figures (Khakhar, McCarthy & Ottino 1999,
# Figs. 3, 4, 12, 13, 14) with run lengths short enough that the whole default pipeline stays under
# 30 minutes on 2 cores. `config/paper.yaml` extends this file with paper-length runs.
# Keys, units, defaults and bounds: workflow/schemas/config.schema.yaml (validated at start-up).
# Units: large radius R1, large mass m1 and gravity g are 1; T = T/(m1 g R1).

results_dir: results

mc:                         # Metropolis MC settings shared by all `engine: mc` cases (docs/theory.md §6)
  n1: 300                   # heavy/large particles (paper: 600 in all; composition assumed 300 + 300)
  n2: 300                   # light/small particles
  box_width: 50.0           # R1 = 25 large diameters, periodic in x and y
  lid_height: 150.0         # R1; hard lid far above the bed (the run records the highest particle)
  equilibration_sweeps: 4000
  production_sweeps: 200000
  frame_interval: 100
  checkpoint_interval: 10000
  swap_fraction: 0.1        # share of trial moves that are identity swaps of unlike particles
  target_acceptance: 0.4    # displacement acceptance aimed at during equilibration

edmd:                       # event-driven MD chute settings shared by all `engine: edmd` cases
  n1: 300                   # paper: 600 particles (composition assumed 300 + 300)
  n2: 300
  box_width: 30.0           # R1 = 15 large diameters, periodic in x and y
  lid_height: 10.0          # R1; the paper's "upper surface ... not far from the particles": the lowest
                            #     lid the lattice start fits under (its top is at 8.85 R1); the bed fills it
  restitution_lid: 1.0      # elastic lid; e_lid = 0.9 leaves T within 1 % and raises the species gap (README)
  base_bead_radius: 0.5     # R1, fixed base beads (paper)
  base_layout: square       # bead lattice; roughness set by the spacing
  base_spacing: 1.25        # bead diameters; 1.5 lets spheres of radius < 0.56 R1 drop into the base
  base_jitter: 0.0
  restitution: 0.9          # particle-particle e (paper)
  restitution_base: 0.9
  equilibration_time: 300.0 # sqrt(R1/g): the flow and the species gap settle within ~100 (README)
  production_time: 2000.0   # > 40 correlation times of the gap at 25 degrees under the lid
  frame_interval: 2.0
  checkpoint_interval: 100.0
  tc: 1.0e-5                # TC model against inelastic collapse

dem:                        # LAMMPS DEM chute settings shared by all `engine: dem` cases (lj units: d, m1, g)
  n1: 175                   # 7 x 7 d holds the paper's bed depth (1000 grains on 14 x 10 d) with 175 + 175
  n2: 175
  model: hooke              # pair granular hooke + coeff_restitution: velocity-independent e (docs/theory.md §8.1)
  limit_damping: true       # the normal force never pulls (coeff_restitution 0.6792 realises e = 0.7)
  k_n: 10000.0              # m1 g/d (paper k1 = 1e4; its unit is uncertain, docs/theory.md §8.1)
  e: 0.7
  mu: 0.5
  kt_ratio: 0.8
  lx: 7.0                   # d, flow direction (paper 14 x 10: config/paper.yaml); the segregation time is
  ly: 7.0                   #   set by the bed depth, the cost by the grains (README: sensitivity table)
  kick_angle: 30.0          # a short kick unjams the settled pile (docs/theory.md §11)
  t_settle: 5.0             # sqrt(d/g)
  t_kick: 10.0
  t_flow: 750.0             # fixed-length runs: about 3 tau_seg of relaxation from the mixed start ...
  t_production: 750.0       # ... and 3 tau_seg of production (tau_seg = 220-270 measured, README)
  dump_interval: 1.0
  sample_interval: 0.1
  restart_interval: 50.0
  steps_per_contact: 25.0   # dt = t_c/25: e within 0.2 %, the flow as at t_c/50 from the same state (README)
  mpi_ranks: 1
  omp_threads: 1
  initial_order: mixed
  # sqrt(d/g); the simulated time decides where a run stops, the wall time (s) is a safety net set
  # well above the quiet cost (a wall-time stop makes the result depend on the load of the machine)
  convergence: {chunk: 200.0, min_time: 600.0, max_time: 2500.0, max_wall_s: 2400}

profiles:
  bin_width: 0.5            # R1
  z_max: 60.0               # R1
  n_blocks: 10              # blocks for the standard errors
  stationarity_rel_tol: 0.02  # chute runs: a drift below 2 % of the mean passes the steady-state test

theory:
  z0: 7.0                   # R1: boundary height where n_i(z0) is taken from the simulation (Eq. 12),
                            #     three diameters above the floor contact, outside the wall layering
  z0_window: 1.5            # R1: half-width of the window of bins fitted to estimate n_i(z0)
  max_relative_error: 0.3   # bins with a larger relative error of n_i stay out of fits and comparisons
  agreement_height: 6.0     # R1 (3 diameters): compare n_i(z) with theory above this height
  dilute_volume_fraction: 0.2  # split of the comparison into dilute (nu < 0.2) and dense regions

cases:
  # Equal size, different density (Figs. 3, 4)
  rho0.5_T1:  {engine: mc, radius_ratio: 1.0, density_ratio: 0.5,  temperature: 1.0, seed: 101}
  rho0.25_T1: {engine: mc, radius_ratio: 1.0, density_ratio: 0.25, temperature: 1.0, seed: 102}
  rho0.5_T2:  {engine: mc, radius_ratio: 1.0, density_ratio: 0.5,  temperature: 2.0, seed: 103}
  rho0.75_T2: {engine: mc, radius_ratio: 1.0, density_ratio: 0.75, temperature: 2.0, seed: 104}
  # The paper's box (25 diameters, 600 spheres) holds less than a close-packed monolayer, so the
  # bed above is dilute (nu < 0.26). The same case in a box half as wide is four times deeper.
  rho0.5_T1_dense: {engine: mc, radius_ratio: 1.0, density_ratio: 0.5, temperature: 1.0, seed: 105, box_width: 25.0}
  # Equal density, different size (Figs. 12, 13, 14); m = R^3
  R0.5_T1:    {engine: mc, radius_ratio: 0.5, density_ratio: 1.0,  temperature: 1.0, seed: 201}
  R0.7_T1:    {engine: mc, radius_ratio: 0.7, density_ratio: 1.0,  temperature: 1.0, seed: 202}
  R0.9_T1:    {engine: mc, radius_ratio: 0.9, density_ratio: 1.0,  temperature: 1.0, seed: 203}
  # Dense bed for the Widom flux-reversal test (Eq. 61): 300 + 300 spheres in a box 14 R1 wide,
  # a bed about 14 R1 deep with nu ~ 0.5 at the bottom; a shorter run (it is used by `widom:` only).
  R0.7_T1_box14: {engine: mc, radius_ratio: 0.7, density_ratio: 1.0, temperature: 1.0, seed: 204, box_width: 14.0,
                  settings: {lid_height: 60.0, production_sweeps: 40000}}
  # Inelastic frictionless chute (e = 0.9 for particles and base), two regimes (README "Regimes of
  # the frictionless chute"; config/regime.yaml, config/regime_scan.yaml). The paper's regime: a
  # steady bed, dense at the base (nu of the lowest layer >= 0.5) with the heavy/large species
  # lower, chosen by these measured signatures alone (analysis.observables.regime.paper_signatures), never by
  # the theory. It exists with a free surface on the square base of spacing 1.25 (which R = 0.5
  # spheres cannot pass) at 10 deg for every family but R = 0.5; at 10.5 deg the beds are hot and
  # dilute at the base, from 11 deg on they run away. R = 0.5 comes to rest at 10 deg (t = 667)
  # and is steady but dilute at 10.5 deg: it is run there, and says so. A kick at 16 deg for 30
  # time units starts the beds, which jam from rest.
  edmd_rho0.5:  {engine: edmd, radius_ratio: 1.0, density_ratio: 0.5,  beta_deg: 10.0, seed: 301, z0: 3.0, agreement_height: 2.0,
                 settings: &dense {lid_height: null, base_spacing: 1.25, kick_angle: 16.0, kick_time: 30.0},
                 regime: &dense_regime "dense free surface, 10 deg, square 1.25 base"}
  edmd_rho0.25: {engine: edmd, radius_ratio: 1.0, density_ratio: 0.25, beta_deg: 10.0, seed: 302, z0: 3.0, agreement_height: 2.0, settings: *dense, regime: *dense_regime}
  edmd_rho0.75: {engine: edmd, radius_ratio: 1.0, density_ratio: 0.75, beta_deg: 10.0, seed: 303, z0: 3.0, agreement_height: 2.0, settings: *dense, regime: *dense_regime}
  edmd_R0.5: {engine: edmd, radius_ratio: 0.5, density_ratio: 1.0, beta_deg: 10.5, seed: 321, z0: 3.0, agreement_height: 2.0, settings: *dense,
              regime: "free surface, 10.5 deg, square 1.25 base: steady but dilute at the base (at rest at 10 deg)"}
  # the dense R = 0.7 bed creeps (T ~ 0.05): its gap relaxes with tau_seg ~ 1100, so a longer budget
  edmd_R0.7: {engine: edmd, radius_ratio: 0.7, density_ratio: 1.0, beta_deg: 10.0, seed: 322, z0: 3.0, agreement_height: 2.0,
              settings: {lid_height: null, base_spacing: 1.25, kick_angle: 16.0, kick_time: 30.0, convergence: {max_time: 10000.0}},
              regime: *dense_regime}
  edmd_R0.9: {engine: edmd, radius_ratio: 0.9, density_ratio: 1.0, beta_deg: 10.0, seed: 323, z0: 3.0, agreement_height: 2.0, settings: *dense, regime: *dense_regime}
  # The paper's stated angle, 25 deg, under the lid of the edmd block (10 R1, square base 1.25;
  # without a lid every 25-degree flow runs away): a sheared gas heated by the slipping base, T
  # falling with height. Same families, figures fig05_25deg ... fig17_25deg.
  edmd25_rho0.5:  {engine: edmd, radius_ratio: 1.0, density_ratio: 0.5,  beta_deg: 25.0, seed: 301, z0: 3.0, agreement_height: 2.0, regime: &gas_regime "stated angle 25 deg, square 1.25 base, lid 10 R1: sheared gas"}
  edmd25_rho0.25: {engine: edmd, radius_ratio: 1.0, density_ratio: 0.25, beta_deg: 25.0, seed: 302, z0: 3.0, agreement_height: 2.0, regime: *gas_regime}
  edmd25_rho0.75: {engine: edmd, radius_ratio: 1.0, density_ratio: 0.75, beta_deg: 25.0, seed: 303, z0: 3.0, agreement_height: 2.0, regime: *gas_regime}
  edmd25_R0.5: {engine: edmd, radius_ratio: 0.5, density_ratio: 1.0, beta_deg: 25.0, seed: 321, z0: 3.0, agreement_height: 2.0, regime: *gas_regime}
  edmd25_R0.7: {engine: edmd, radius_ratio: 0.7, density_ratio: 1.0, beta_deg: 25.0, seed: 322, z0: 3.0, agreement_height: 2.0, regime: *gas_regime}
  edmd25_R0.9: {engine: edmd, radius_ratio: 0.9, density_ratio: 1.0, beta_deg: 25.0, seed: 323, z0: 3.0, agreement_height: 2.0, regime: *gas_regime}
  # Frictional chute, LAMMPS DEM, equal sizes (Figs. 9-11). Heights in R1 in the box frame (the
  # base-bead cut plane is at 2 R1); the bed is about 7 diameters (14 R1) deep.
  dem_rho0.5:  {engine: dem, radius_ratio: 1.0, density_ratio: 0.5,  beta_deg: 24.0, seed: 401, z0: 10.0, agreement_height: 8.0, theory_temperature: effective_constant,
                # a second, slow stage of the gap lasts past t = 2500 (README): a longer budget
                settings: {convergence: {max_time: 4000.0}}}
  # Frictional chute, equal density, different sizes (Figs. 19-21): base beads d/4 (the paper's),
  # equal solid volume of the two species (N2 = N1/R^3), beta = 24 deg, the same 7 x 7 d
  # cross-section and bed depth as the density case.
  dem_R0.9: {engine: dem, radius_ratio: 0.9, density_ratio: 1.0, beta_deg: 24.0, seed: 501, n1: 175, n2: 240, z0: 10.0, agreement_height: 8.0, theory_temperature: effective_linear}
  # A LAMMPS run until converged costs 6-12 CPU-min (1000-3200 sqrt(d/g)), so the 30-minute
  # default holds one case per DEM family; config/full.yaml adds rho = 0.25, 0.75 and R = 0.7 at
  # the same settings (Figs. 10 and 20 complete), config/paper.yaml the paper's cross-section.

figures:
  fig03: {kind: number_density,  paper_figure: 3,  cases: [rho0.5_T1]}
  fig03_dense: {kind: number_density, paper_figure: 3, cases: [rho0.5_T1_dense], title: "Fig. 3 in a box 25 R1 wide (deeper, denser bed)"}
  fig04: {kind: number_ratio,    paper_figure: 4,  cases: [rho0.5_T1, rho0.25_T1, rho0.5_T2, rho0.75_T2, rho0.5_T1_dense]}
  fig12: {kind: number_density,  paper_figure: 12, cases: [R0.7_T1]}
  fig13: {kind: number_ratio,    paper_figure: 13, cases: [R0.5_T1, R0.7_T1, R0.9_T1]}
  fig14: {kind: volume_fraction, paper_figure: 14, cases: [R0.5_T1, R0.7_T1, R0.9_T1]}
  # frictionless chute in the paper's regime (dense, free surface, 10 deg) ...
  fig05: {kind: number_density,  paper_figure: 5,  cases: [edmd_rho0.5], title: "Fig. 5, dense free-surface regime (10°, square 1.25 base)"}
  fig06: {kind: temperature,     paper_figure: 6,  cases: [edmd_rho0.5], title: "Fig. 6, dense free-surface regime (10°, square 1.25 base)"}
  fig07: {kind: number_ratio,    paper_figure: 7,  cases: [edmd_rho0.5, edmd_rho0.25, edmd_rho0.75], title: "Fig. 7, dense free-surface regime (10°, square 1.25 base)"}
  fig15: {kind: number_density,  paper_figure: 15, cases: [edmd_R0.7], title: "Fig. 15, dense free-surface regime (10°, square 1.25 base)"}
  fig16: {kind: number_ratio,    paper_figure: 16, cases: [edmd_R0.5, edmd_R0.7, edmd_R0.9], title: "Fig. 16, free surface, square 1.25 base: R̄ 0.7, 0.9 dense at 10°, R̄ 0.5 at 10.5°"}
  fig17: {kind: temperature,     paper_figure: 17, cases: [edmd_R0.7], title: "Fig. 17, dense free-surface regime (10°, square 1.25 base)"}
  # ... and at the paper's stated angle (25 deg, lid 10 R1, square base 1.25: a sheared gas)
  fig05_25deg: {kind: number_density, paper_figure: 5,  cases: [edmd25_rho0.5], title: "Fig. 5 at the stated 25° (lid 10 R1, square 1.25 base): sheared gas"}
  fig06_25deg: {kind: temperature,    paper_figure: 6,  cases: [edmd25_rho0.5], title: "Fig. 6 at the stated 25° (lid 10 R1, square 1.25 base): sheared gas"}
  fig07_25deg: {kind: number_ratio,   paper_figure: 7,  cases: [edmd25_rho0.5, edmd25_rho0.25, edmd25_rho0.75], title: "Fig. 7 at the stated 25° (lid 10 R1, square 1.25 base): sheared gas"}
  fig15_25deg: {kind: number_density, paper_figure: 15, cases: [edmd25_R0.7], title: "Fig. 15 at the stated 25° (lid 10 R1, square 1.25 base): sheared gas"}
  fig16_25deg: {kind: number_ratio,   paper_figure: 16, cases: [edmd25_R0.5, edmd25_R0.7, edmd25_R0.9], title: "Fig. 16 at the stated 25° (lid 10 R1, square 1.25 base): sheared gas"}
  fig17_25deg: {kind: temperature,    paper_figure: 17, cases: [edmd25_R0.7], title: "Fig. 17 at the stated 25° (lid 10 R1, square 1.25 base): sheared gas"}
  # where each regime lies: rest / steady / runaway against angle, base and upper boundary
  regime: {kind: regime_map, paper_figure: 5, cases: [frictionless],
           title: "Regime map of the frictionless chute (EDMD, e = 0.9, 600 spheres, 15 d wide)"}
  # beyond the paper: the inelastic (Garzó-Hrenya-Dufty) theory beside the elastic one, every chute case
  ghd: {kind: inelastic_theory, paper_figure: 16,
        cases: [edmd_rho0.5, edmd_rho0.25, edmd_rho0.75, edmd_R0.5, edmd_R0.7, edmd_R0.9,
                edmd25_rho0.5, edmd25_rho0.25, edmd25_rho0.75, edmd25_R0.5, edmd25_R0.7, edmd25_R0.9,
                dem_rho0.5, dem_R0.9],
        title: "Elastic (paper) and inelastic (GHD) theory with the measured T, on every chute case"}
  fig09: {kind: number_density,  paper_figure: 9,  cases: [dem_rho0.5]}
  fig10: {kind: number_ratio,    paper_figure: 10, cases: [dem_rho0.5]}  # + rho 0.25, 0.75: config/full.yaml
  fig11: {kind: temperature,     paper_figure: 11, cases: [dem_rho0.5]}
  fig19: {kind: number_density,  paper_figure: 19, cases: [dem_R0.9]}
  fig20: {kind: number_ratio,    paper_figure: 20, cases: [dem_R0.9]}  # + R 0.7: config/full.yaml, + 0.5: paper.yaml
  fig21: {kind: volume_fraction, paper_figure: 21, cases: [dem_R0.9]}
  # Segregation map of the size sweep `mc_R` below with the hand-written R0.5_T1, R0.7_T1, R0.9_T1
  # (same box, T = 1, equal density): slope of ln(n1/n2) against R with the three theories
  map_R: {kind: segregation_map, paper_figure: 13, cases: [mc_R, R0.5_T1, R0.7_T1, R0.9_T1],
          title: "Segregation map: ln(n1/n2) slope against the size ratio (MC, T = 1, equal density)"}

# Regime map of the frictionless chute (analysis.observables.regime; beyond the paper): one fixed-length EDMD
# run per mixture x base x boundary x angle, classified by the written rule (rest / steady /
# runaway) and, when steady, measured (nu of the lowest layer, slip ratio, dT/dz in the dense
# region, the base's fluctuation-energy flux, gap and slope). Every point is kicked at 16 deg for
# 30 time units like the dense cases. config/paper.yaml holds the larger map.
regime_maps:
  frictionless:
    mixtures: [{radius_ratio: 1.0, density_ratio: 0.5}, {radius_ratio: 0.7, density_ratio: 1.0}]
    beta_deg: [10.0, 12.0, 15.0, 20.0, 25.0]
    bases:
      - {base_layout: square, base_spacing: 1.25}  # the smoothest square lattice tried; R = 0.5 cannot pass
      - {base_layout: hex, base_spacing: 1.7}      # deep pockets; R = 0.5 spheres cannot pass
    boundaries: [null, 9.0]                        # free surface; lid 9 R1
    # 800, not less: near the critical angles the start-up transient lasts ~300 time units (a 500-
    # unit run classified ρ = 0.5 at 10 deg on square 1.25 undecided, an 800-unit one steady)
    duration: 800.0
    seed: 701
    settings: {kick_angle: 16.0, kick_time: 30.0, frame_interval: 5.0, max_collision_rate: 3000.0}
  # config/regime.yaml: the 84-run map of the README (seven angles and a third base; the same
  # seeds, so its runs at these points are these)

# Parameter sweeps (workflow/config_checks.py expand_sweeps): one generated case per grid point,
# named <sweep>_<field><value> (R = radius_ratio) and seeded from `seed` and the point.
sweeps:
  # Four more sizes of the Figs. 12-14 family (T = 1, equal density, m = R^3): with the three
  # hand-written cases, R = 0.4 ... 1.0 in steps of 0.1. Each point runs 50 000 sweeps (a fifth of
  # the hand-written cases; the steady-state gate judges it like any case) and costs ~15 CPU s.
  mc_R:
    base:
      engine: mc
      density_ratio: 1.0
      temperature: 1.0
      settings: {production_sweeps: 46000, convergence: {chunk: 10000, min_time: 50000, max_time: 100000}}
    grid: {radius_ratio: [0.4, 0.6, 0.8, 1.0]}
    seed: 211

chute_theory:
  # Theory-only chute figures (Eq. 27): full theory, no temperature diffusion (B_i = 0), no pressure
  # diffusion (no m_i g cos(beta) term), with the quadratic T(z) fitted to the measured dense
  # free-surface EDMD runs of the default (edmd_rho0.5, edmd_R0.7: 10 deg, square base 1.25; bins
  # 2.25-5.75 and 2.25-4.75 R1), and nu0, x0 the measured layer means over z0 +- 1 R1. The same
  # variants with each case's own fit are the lines of Figs. 5, 7, 15 and 16.
  fig08:
    paper_figure: 8
    radius_ratio: 1.0
    density_ratio: 0.5
    beta_deg: 10.0
    z0: 3.0
    nu0: 0.407
    x0: 0.558
    temperature_coefficients: [0.2351, -0.01622, 0.000959]
    temperature_source: "quadratic fit to the dense 10-degree EDMD T(z), rho = 0.5, free surface (nearly flat, falling with height)"
    z_min: 2.0
    z_max: 7.0
  fig18:
    paper_figure: 18
    radius_ratio: 0.7
    density_ratio: 1.0
    beta_deg: 10.0
    z0: 3.0
    nu0: 0.448
    x0: 0.552
    temperature_coefficients: [0.002445, 0.02562, -0.003223]
    temperature_source: "quadratic fit to the dense 10-degree EDMD T(z), R = 0.7, free surface (rising from the base, as in the paper's Fig. 17)"
    z_min: 2.0
    z_max: 6.0

# Beyond the paper (workflow/rules/dynamics.smk): Widom insertion into the MC frames (P_i^ins(z),
# mu_i^E(z), the Eq. 61 flux-reversal test) and the segregation dynamics of the chutes (measured gap
# z1 - z2 from the mixed start against the transient theory with Enskog D12).
widom:
  cases: [R0.5_T1, R0.7_T1, R0.9_T1, R0.7_T1_box14]
  insertions: 100           # per slab, frame and species
  slab_width: 0.5           # R1
  z_max: 30.0               # R1
  frame_stride: 10          # every 10th stored frame (200 of the 2000)
  n_blocks: 10
  seed: 601
  dense_nu_min: 0.1         # Eq. 61 region: slabs with nu >= 0.1 ...
  dense_z_min: 2.0          # ... centred above the wall contact layer
  min_successes: 100

dynamics:
  cases: [edmd_rho0.5, edmd_rho0.25, edmd_rho0.75, edmd_R0.5, edmd_R0.7, edmd_R0.9,
          edmd25_rho0.5, edmd25_rho0.25, edmd25_rho0.75, edmd25_R0.5, edmd25_R0.7, edmd25_R0.9,
          dem_rho0.5, dem_R0.9]
  closure: enskog
  nu_min: 0.001
  nu_smoothing: 2.0         # R1: running mean of the measured nu(z) (one large diameter)
  rtol: 1.0e-6
  prediction_times: 200
  max_wall_s: 60.0
  t_min: 0.0
  frame_stride: 2
