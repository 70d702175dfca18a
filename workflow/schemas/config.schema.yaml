$schema: "https://json-schema.org/draft/2020-12/schema"
title: granseg configuration
description: >
  Configuration of the granseg workflow. All quantities are dimensionless in the theory's units
  (large radius R1, large mass m1 and gravity g set to 1) unless a description says otherwise.
  Validated at start-up with defaults filled in; unknown keys are rejected (typos fail early).
type: object
additionalProperties: false
required: [cases, figures]

properties:
  extends:
    type: string
    description: >
      Another config file (path from the repository root) this one overlays, key by key; without
      it a `--configfile` stands alone (config/config.yaml is read only when no --configfile is given).

  results_dir:
    type: string
    description: Folder for every output of the workflow (relative to the repository root).
    default: results
    pattern: "^[A-Za-z0-9_./-]+$"

  mc:
    type: object
    description: Monte Carlo run settings shared by every case with engine `mc` (docs/theory.md §6).
    additionalProperties: false
    default: {}
    properties:
      n1:
        type: integer
        description: Number of species-1 (heavy/large) particles [-].
        default: 300
        minimum: 1
        maximum: 200000
      n2:
        type: integer
        description: Number of species-2 (light/small) particles [-].
        default: 300
        minimum: 0
        maximum: 200000
      box_width:
        type: number
        description: Side of the square, periodic cross-section [R1] (50 R1 = 25 large diameters, paper Sec. IV.A).
        default: 50.0
        minimum: 4.0
        maximum: 1000.0
      lid_height:
        type: number
        description: Height of the hard lid above the hard floor [R1]; must stay far above the highest particle (the run records the highest particle top).
        default: 150.0
        minimum: 4.0
        maximum: 10000.0
      equilibration_sweeps:
        type: integer
        description: Sweeps (N trial moves each) of equilibration, during which the step size is tuned [-].
        default: 4000
        minimum: 0
      production_sweeps:
        type: integer
        description: Sweeps of production, written as frames every frame_interval sweeps [-].
        default: 200000
        minimum: 1
      frame_interval:
        type: integer
        description: Sweeps between written frames [-].
        default: 100
        minimum: 1
      checkpoint_interval:
        type: integer
        description: Sweeps between checkpoints; a killed run resumes from the last one [-].
        default: 10000
        minimum: 1
      swap_fraction:
        type: number
        description: Probability that a trial move is an identity swap of an unlike pair (Eq. 55) [-].
        default: 0.1
        minimum: 0.0
        maximum: 1.0
      target_acceptance:
        type: number
        description: Displacement acceptance rate aimed at while tuning the step size in equilibration [-].
        default: 0.4
        exclusiveMinimum: 0.0
        exclusiveMaximum: 1.0
      # run-until-converged budget and initial order; the edmd and dem blocks reuse these anchors
      convergence: &convergence
        type: object
        description: >
          Run-until-converged budget of every case of this engine (analysis.convergence.settings): the run advances
          chunk by chunk from its checkpoint until the steady-state gate passes (a window long enough)
          and at least min_time is simulated, or until max_time or max_wall_s runs out (then recorded
          converged false). Times in the engine's unit: MC sweeps, EDMD sqrt(R1/g), DEM sqrt(d/g).
          A case overrides single keys with settings: {convergence: {...}}.
        additionalProperties: false
        default: {chunk: 50000, min_time: 204000, max_time: 404000, max_wall_s: 600}
        properties:
          chunk:
            type: number
            description: Simulated time between two assessments by the gate [engine time unit].
            exclusiveMinimum: 0.0
          min_time:
            type: number
            description: Simulated time before which the run never stops as converged [engine time unit].
            minimum: 0.0
          max_time:
            type: number
            description: Simulated-time budget; at least chunk [engine time unit].
            exclusiveMinimum: 0.0
          max_wall_s:
            type: number
            description: Wall-time budget of the case, summed over interrupted invocations [s].
            exclusiveMinimum: 0.0
          min_production_tau:
            type: [number, "null"]
            description: >
              Production window the gate asks for, in relaxation times tau_seg [-], when it differs from
              profiles.convergence.min_production_taus (the gate's own setting, used when absent or null).
            minimum: 0.0
        required: [chunk, min_time, max_time, max_wall_s]
      initial_order: &initial_order
        type: string
        description: >
          Species order of the initial lattice: mixed (random), sorted (species 1 below species 2) or
          reverse (species 1 on top); a second start from the other side brackets the steady state.
        default: mixed
        enum: [mixed, sorted, reverse]

  edmd:
    type: object
    description: Event-driven MD chute settings shared by every case with engine `edmd` (paper Sec. IV.B.1).
    additionalProperties: false
    default: {}
    properties:
      n1:
        type: integer
        description: Number of species-1 (heavy/large) particles [-].
        default: 300
        minimum: 1
      n2:
        type: integer
        description: Number of species-2 particles [-].
        default: 300
        minimum: 0
      box_width:
        type: number
        description: Period of the square cross-section [R1] (30 R1 = 15 large diameters, paper).
        default: 30.0
        minimum: 4.0
      lid_height:
        type: [number, "null"]
        description: >
          Height of a hard lid above the base [R1] (its restitution: restitution_lid), or null for a free surface. Without a lid no
          steady flow of the size mixtures exists at any angle (they decelerate to rest or run away); a lid
          bounds the runaway and gives a steady, dilute-topped flow (README).
        default: null
        exclusiveMinimum: 2.0
      base_bead_radius:
        type: number
        description: Radius of the fixed base beads [R1] (paper 0.5).
        default: 0.5
        exclusiveMinimum: 0.0
        maximum: 2.0
      base_layout:
        type: string
        description: Arrangement of the base beads (square or hex lattice, or random).
        default: square
        enum: [square, hex, random]
      base_spacing:
        type: number
        description: Bead spacing in bead diameters (>= 1; larger is rougher) [-].
        default: 1.5
        minimum: 1.0
        maximum: 4.0
      base_jitter:
        type: number
        description: Random vertical bead offsets as a fraction of the bead radius [-].
        default: 0.0
        minimum: 0.0
        maximum: 1.0
      restitution:
        type: number
        description: Particle-particle coefficient of restitution e [-] (paper 0.9).
        default: 0.9
        exclusiveMinimum: 0.0
        maximum: 1.0
      restitution_base:
        type: number
        description: Particle-base coefficient of restitution [-].
        default: 0.9
        exclusiveMinimum: 0.0
        maximum: 1.0
      restitution_lid:
        type: number
        description: Particle-lid coefficient of restitution [-] (1 is an elastic lid; used only with lid_height).
        default: 1.0
        exclusiveMinimum: 0.0
        maximum: 1.0
      equilibration_time:
        type: number
        description: Simulated time before frames are written [sqrt(R1/g)].
        default: 300.0
        minimum: 0.0
      production_time:
        type: number
        description: Simulated time of production [sqrt(R1/g)].
        default: 1000.0
        exclusiveMinimum: 0.0
      frame_interval:
        type: number
        description: Time between frames [sqrt(R1/g)].
        default: 1.0
        exclusiveMinimum: 0.0
      checkpoint_interval:
        type: number
        description: Time between checkpoints [sqrt(R1/g)].
        default: 100.0
        exclusiveMinimum: 0.0
      tc:
        type: number
        description: Duration of the TC model against inelastic collapse (collisions within tc of the last one are elastic) [sqrt(R1/g)].
        default: 1.0e-5
        minimum: 0.0
      kick_angle:
        type: [number, "null"]
        description: >
          Inclination of a start-up stage before the flow runs at the case's beta_deg [deg]: a bed started
          at rest can jam at an angle where a flowing bed keeps flowing. null: no kick.
        default: null
        minimum: 0.0
        exclusiveMaximum: 90.0
      kick_time:
        type: number
        description: Duration of the kick, a whole number of frame intervals within equilibration_time [sqrt(R1/g)].
        default: 0.0
        minimum: 0.0
      jam_temperature:
        type: number
        description: >
          The run stops with an error when the bed's temperature about its mean velocity (shear included)
          stays below this for jam_samples frame intervals: the flow has stopped [m1 g R1] (flowing beds
          have 0.05 or more); 0 disables.
        default: 5.0e-3
        minimum: 0.0
      jam_samples:
        type: integer
        description: Consecutive frame intervals below jam_temperature that stop the run [-].
        default: 10
        minimum: 1
      max_collision_rate:
        type: number
        description: >
          Inelastic-collapse guard: the run stops with an error above this many collisions per particle
          per unit time [sqrt(g/R1)] (measured: 3-15 in the flowing 600-sphere chutes, 500-2000 and rising
          once a bed comes to rest, above 1e3 briefly while a bed settles on a low-restitution base).
        default: 10000.0
        exclusiveMinimum: 0.0
      convergence:
        <<: *convergence
        default: {chunk: 250.0, min_time: 1300.0, max_time: 4000.0, max_wall_s: 600}
      initial_order: *initial_order

  dem:
    type: object
    description: >
      LAMMPS DEM chute settings shared by every case with engine `dem` (paper Sec. IV.B.2; docs/theory.md §8).
      Lengths in large diameters d, times in sqrt(d/g) (LAMMPS lj units); profiles are converted to R1.
    additionalProperties: false
    default: {}
    properties:
      n1:
        type: integer
        description: Number of large/heavy grains (type 1) [-].
        default: 500
        minimum: 1
      n2:
        type: integer
        description: Number of small/light grains (type 2) [-].
        default: 500
        minimum: 0
      model:
        type: string
        description: Contact model, hooke (pair granular, velocity-independent e, §8.1) or hertz (gran/hertz/history calibrated at v_ref, §8.2).
        default: hooke
        enum: [hooke, hertz]
      k_n:
        type: number
        description: Normal stiffness [m1 g/d] (Hooke) or Hertz Kn [m1 g/d^2] (paper k1 = 1e4; unit uncertain, docs/theory.md §8.1).
        default: 10000.0
        exclusiveMinimum: 0.0
      e:
        type: number
        description: Coefficient of restitution [-] (paper 0.7).
        default: 0.7
        exclusiveMinimum: 0.0
        exclusiveMaximum: 1.0
      mu:
        type: number
        description: Friction coefficient [-] (paper 0.5).
        default: 0.5
        minimum: 0.0
      kt_ratio:
        type: number
        description: Tangential to normal stiffness ratio [-] (paper 0.8).
        default: 0.8
        exclusiveMinimum: 0.0
      limit_damping:
        type: boolean
        description: >
          Clip the normal contact force at zero (LAMMPS limit_damping), so that the dashpot never pulls at
          the end of a contact (Walton-Braun never does; without it 1.5 % of the contacts of a flowing
          chute pull, by up to 2.8 m1 g). e stays the realised restitution: the Hooke coeff_restitution
          value becomes 0.6792 for e = 0.7 (docs/theory.md §8.1).
        default: true
      v_ref:
        type: [number, "null"]
        description: Hertz calibration speed [sqrt(g d)]; required for model hertz.
        default: null
      lx:
        type: number
        description: Periodic length along the flow [d] (paper 14).
        default: 14.0
        minimum: 2.0
      ly:
        type: number
        description: Periodic width across the flow [d] (paper 10).
        default: 10.0
        minimum: 2.0
      base_diameter:
        type: [number, "null"]
        description: >
          Diameter of the frozen base beads [d]; null uses the paper's bases, 1 for equal sizes and 1/4
          for size cases. Larger beads make a rougher base.
        default: null
        exclusiveMinimum: 0.0
        maximum: 4.0
      kick_angle:
        type: number
        description: Inclination of the short kick that unjams the settled pile [deg] (docs/theory.md §11).
        default: 30.0
        minimum: 0.0
        exclusiveMaximum: 90.0
      t_settle:
        type: number
        description: Settling time of the untilted pile [sqrt(d/g)].
        default: 10.0
        minimum: 0.0
      t_kick:
        type: number
        description: Duration of the kick [sqrt(d/g)].
        default: 30.0
        minimum: 0.0
      t_flow:
        type: number
        description: >
          Flow time at the chute angle before production [sqrt(d/g)], for fixed-length runs
          (lammps_inputs.workflow.simulate_dem_case); the run-until-converged loop ignores it.
        default: 100.0
        minimum: 0.0
      t_production:
        type: number
        description: >
          Production window of fixed-length runs [sqrt(d/g)] (frames and in-run binning run from the
          start; the run-until-converged loop ignores it).
        default: 100.0
        exclusiveMinimum: 0.0
      dump_interval:
        type: number
        description: Time between dump frames [sqrt(d/g)].
        default: 1.0
        exclusiveMinimum: 0.0
      sample_interval:
        type: number
        description: Time between in-run binning samples [sqrt(d/g)].
        default: 0.1
        exclusiveMinimum: 0.0
      restart_interval:
        type: number
        description: Time between restart files; a killed run resumes from the last one [sqrt(d/g)].
        default: 10.0
        exclusiveMinimum: 0.0
      steps_per_contact:
        type: number
        description: >
          Timesteps per shortest contact (force pulse), dt = t_c/steps_per_contact. 25 realises e within
          0.2 % (phase-averaged, 1.2 % per collision), and continued from the same flowing state for 100
          time units it gives the mean flow speed of 50 within 0.3 % (R = 0.9) and within the flow's own
          fluctuation (rho = 0.5; README); below 20 is refused.
        default: 50.0
        minimum: 20.0
      mpi_ranks:
        type: integer
        description: MPI ranks of lmp (bundled mpirun); pays off above a few thousand grains.
        default: 1
        minimum: 1
      omp_threads:
        type: integer
        description: OpenMP threads of lmp (pair granular has no OpenMP variant, so 1 is right for it).
        default: 1
        minimum: 1
      initial_order:
        type: string
        description: >
          Species in the initial filling: mixed (random), sorted (species 1 in the lower layer, species 2
          above) or reverse (species 2 below species 1); a second start from the other side of the steady
          state brackets it (sorted for the density cases, reverse for the size cases).
        default: mixed
        enum: [mixed, sorted, reverse]
      convergence:
        type: object
        description: >
          Run-until-converged budget of every DEM case (analysis.convergence.settings), in sqrt(d/g): the run advances
          chunk by chunk from its restart file until the steady-state gate passes and at least min_time
          is simulated, or until max_time or max_wall_s runs out (then recorded converged false). A case
          overrides single keys with settings: {convergence: {...}}.
        additionalProperties: false
        default: {chunk: 200.0, min_time: 600.0, max_time: 2500.0, max_wall_s: 900}
        properties:
          chunk:
            type: number
            description: Simulated time between two assessments by the gate [sqrt(d/g)].
            exclusiveMinimum: 0.0
          min_time:
            type: number
            description: Simulated time before which the run never stops as converged [sqrt(d/g)].
            minimum: 0.0
          max_time:
            type: number
            description: Simulated-time budget; at least chunk [sqrt(d/g)].
            exclusiveMinimum: 0.0
          max_wall_s:
            type: number
            description: Wall-time budget of the case, summed over interrupted invocations [s].
            exclusiveMinimum: 0.0
          min_production_tau:
            type: [number, "null"]
            description: >
              Production window the gate asks for, in relaxation times tau_seg [-], when it differs from
              the gate's own setting (used when absent or null).
            minimum: 0.0
        required: [chunk, min_time, max_time, max_wall_s]

  profiles:
    type: object
    description: Binning of particle frames into height profiles.
    additionalProperties: false
    default: {}
    properties:
      bin_width:
        type: number
        description: Height of one bin [R1].
        default: 0.5
        exclusiveMinimum: 0.0
        maximum: 10.0
      z_max:
        type: number
        description: Top of the binned range [R1]; particles above it are not binned.
        default: 60.0
        exclusiveMinimum: 0.0
      n_blocks:
        type: integer
        description: Number of contiguous blocks of frames for the block-averaged standard errors [-].
        default: 10
        minimum: 2
        maximum: 1000
      stationarity_rel_tol:
        type: number
        description: >
          Chute runs: after MSER-5 truncation a kinetic-energy, u_x or centre-of-mass series passes the
          steady-state test if its drift is statistically insignificant (|b|/SE < 4) or smaller than this
          fraction of its mean over the window; runaway and jammed flows drift by far more [-].
        default: 0.02
        minimum: 0.0
        maximum: 0.5
      discard_frames:
        type: integer
        description: Leading frames dropped before binning (the MC writes production frames only) [-].
        default: 0
        minimum: 0
      convergence:
        type: object
        description: >
          Criteria of the convergence gate (analysis.convergence.gate.assess_convergence) that picks the analysed
          window of chute runs and decides `converged` for every case.
        additionalProperties: false
        default: {}
        properties:
          min_production_taus:
            type: number
            description: The analysed window must span this many relaxation times tau_seg of the species gap [-].
            default: 3.0
            minimum: 0.0
          max_truncation:
            type: number
            description: Largest fraction of the run MSER may cut as transient; a cut at this cap refuses the run [-].
            default: 0.5
            exclusiveMinimum: 0.0
            maximum: 0.9
          transient_taus:
            type: number
            description: The analysed window starts no earlier than this many tau_seg after the mixed start [-].
            default: 3.0
            minimum: 0.0
          block_taus:
            type: number
            description: >
              Shortest block for the standard errors, in correlation times of the slowest watched series
              (blocks of b tau_corr underestimate the variance of the mean by about 2/b) [-].
            default: 5.0
            minimum: 1.0
          min_blocks:
            type: integer
            description: Fewest such blocks the analysed window must hold [-].
            default: 5
            minimum: 2

  theory:
    type: object
    description: Kinetic-theory profile settings.
    additionalProperties: false
    default: {}
    properties:
      z0:
        type: number
        description: >
          Height where the theory takes n_i(z0) from the simulation (Eq. 12) [R1]; a few diameters above
          the floor, outside the wall-layering region. A case may override it.
        default: 7.0
        exclusiveMinimum: 0.0
      z0_window:
        type: number
        description: Half-width of the window of bins around z0 whose log-densities are fitted (parabola) to estimate n_i(z0) [R1].
        default: 1.5
        exclusiveMinimum: 0.0
      max_relative_error:
        type: number
        description: Bins where either species' number density has a larger relative standard error are left out of slope fits and comparisons [-].
        default: 0.3
        exclusiveMinimum: 0.0
      agreement_height:
        type: number
        description: Height above the floor from which simulation and theory n_i(z) are compared (bulk region, above the wall layering) [R1].
        default: 6.0
        minimum: 0.0
      dilute_volume_fraction:
        type: number
        description: Volume fraction below which the comparison table reports the 'dilute' region separately from the dense bottom (paper Fig. 12, nu < 0.2) [-].
        default: 0.2
        exclusiveMinimum: 0.0
        exclusiveMaximum: 0.74

  cases:
    type: object
    description: Named simulation cases; each name is a `{case}` wildcard (simulate → profiles → theory).
    minProperties: 1
    propertyNames:
      pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"
    additionalProperties:
      $ref: "#/$defs/case"

  sweeps:
    type: object
    description: >
      Parameter sweeps: each entry generates one case per point of the Cartesian product of its grid
      (workflow/config_checks.py expand_sweeps, before every other check), named
      <sweep>_<field><value>_... (fields radius_ratio, density_ratio, temperature, beta_deg and restitution
      abbreviated R, rho, T, beta, e), with a seed derived from the sweep's seed and the point. The
      sweep's name in the `cases` list of a figure, `widom:` or `dynamics:` stands for all its cases.
    default: {}
    propertyNames:
      pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"
    additionalProperties:
      $ref: "#/$defs/sweep"

  regime_maps:
    type: object
    description: >
      Regime maps of the frictionless chute (analysis.observables.regime): each entry runs one EDMD point per
      mixture x base x boundary x angle for a fixed time (hardspheres.edmd.run_regime_point), classifies
      it as rest, steady, runaway or undecided by its written rule and measures the steady ones (nu of
      the lowest layer, slip ratio, dT/dz in the dense region, fluctuation-energy flux through the base,
      gap and slope with block SEs). A figure of kind regime_map names maps in its `cases`.
    default: {}
    propertyNames:
      pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"
    additionalProperties:
      $ref: "#/$defs/regime_map"

  figures:
    type: object
    description: Figures of the report, each drawn from one or more cases.
    propertyNames:
      pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"
    additionalProperties:
      $ref: "#/$defs/figure"

  chute_theory:
    type: object
    description: >
      Theory-only chute figures (paper Figs. 8, 18): Eq. 27 solved for a given T(z) in three variants,
      full / no temperature diffusion / no pressure diffusion.
    default: {}
    propertyNames:
      pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"
    additionalProperties:
      $ref: "#/$defs/chute_theory_figure"

  widom:
    type: object
    description: >
      Widom test-particle insertion into the stored frames of MC cases (docs/theory.md §5, KMO Eq. 60):
      P_i^ins(z), mu_i^E(z) = -T ln P_i^ins per slab, and the Eq. 61 flux-reversal test.
    additionalProperties: false
    default: {}
    properties:
      cases:
        type: array
        description: MC cases to insert into (empty = none); each must be under `cases:` with engine mc.
        items: {type: string}
        default: []
      insertions:
        type: integer
        description: Test insertions per slab, frame and species [-].
        default: 100
        minimum: 1
        maximum: 1000000
      slab_width:
        type: number
        description: Width of the insertion slabs [R1].
        default: 0.5
        exclusiveMinimum: 0.0
      z_max:
        type: number
        description: Top of the highest slab [R1].
        default: 30.0
        exclusiveMinimum: 0.0
      frame_stride:
        type: integer
        description: Use every k-th stored frame [-].
        default: 10
        minimum: 1
      n_blocks:
        type: integer
        description: Blocks over frames for the standard errors [-].
        default: 10
        minimum: 2
      seed:
        type: integer
        description: Seed of the insertion points (recorded in the output) [-].
        default: 601
        minimum: 0
      dense_nu_min:
        type: number
        description: Slabs with measured volume fraction at least this form the dense bottom region of the Eq. 61 test [-].
        default: 0.1
        exclusiveMinimum: 0.0
        exclusiveMaximum: 0.74
      dense_z_min:
        type: number
        description: Lowest slab centre of the dense region, above the wall contact layer [R1].
        default: 2.0
        minimum: 0.0
      min_successes:
        type: integer
        description: Slabs with fewer successful insertions of either species are left out of the Eq. 61 fit [-].
        default: 100
        minimum: 1

  dynamics:
    type: object
    description: >
      Segregation dynamics of chute cases: the measured gap z1 - z2 from the mixed start against the
      transient theory (theory.transient, prescribed measured bed, Enskog D12) from the same start.
    additionalProperties: false
    default: {}
    properties:
      cases:
        type: array
        description: Chute cases (engine edmd or dem) to compare (empty = none).
        items: {type: string}
        default: []
      closure:
        type: string
        description: Thermal-diffusion closure of the prediction, a name of theory.closures.CLOSURES with a kernel code (checked against that table at start-up, workflow/config_checks.py).
        default: enskog
      nu_min:
        type: number
        description: Top of the bed for the prediction (last bin with nu at least this) [-].
        default: 0.001
        exclusiveMinimum: 0.0
      nu_smoothing:
        type: number
        description: Width of the running mean of the measured nu(z) (the local theory cannot follow base layering) [R1].
        default: 2.0
        minimum: 0.0
      rtol:
        type: number
        description: Relative tolerance of the stiff integrator (BDF) [-].
        default: 1.0e-6
        exclusiveMinimum: 0.0
        maximum: 0.01
      prediction_times:
        type: integer
        description: Output times of the predicted gap series [-].
        default: 200
        minimum: 10
      max_wall_s:
        type: number
        description: Wall-time bound of one transient solve [s].
        default: 60.0
        exclusiveMinimum: 0.0
      t_min:
        type: number
        description: Start of the measured exponential fit [sqrt(R1/g)] (0 = from the first frame).
        default: 0.0
        minimum: 0.0
      frame_stride:
        type: integer
        description: Use every k-th frame for the measured gap series [-].
        default: 2
        minimum: 1

$defs:
  regime_map:
    type: object
    additionalProperties: false
    required: [mixtures, beta_deg, bases, boundaries, duration, seed]
    properties:
      mixtures:
        type: array
        description: Mixtures of the map, each {radius_ratio, density_ratio} [-].
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [radius_ratio, density_ratio]
          properties:
            radius_ratio: {type: number, minimum: 0.1, maximum: 1.0, description: "R̄ = R2/R1 [-]."}
            density_ratio: {type: number, exclusiveMinimum: 0.0, maximum: 10.0, description: "ρ̄ [-]."}
      beta_deg:
        type: array
        description: Inclinations of the map [deg].
        minItems: 1
        items: {type: number, minimum: 0.0, exclusiveMaximum: 90.0}
      bases:
        type: array
        description: >
          Bases of the map, each {base_layout, base_spacing[, base_jitter]} as in the `edmd:` block.
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [base_layout, base_spacing]
          properties:
            base_layout: {type: string, enum: [square, hex, random], description: "Bead arrangement."}
            base_spacing: {type: number, minimum: 1.0, maximum: 4.0, description: "Bead spacing in bead diameters [-]."}
            base_jitter: {type: number, minimum: 0.0, maximum: 1.0, description: "Vertical bead offsets as a fraction of the bead radius [-]."}
      boundaries:
        type: array
        description: Upper boundaries, each a lid height [R1] or null for a free surface.
        minItems: 1
        items: {type: [number, "null"], exclusiveMinimum: 2.0}
      duration:
        type: number
        description: Simulated time of each point from t = 0, kick included [sqrt(R1/g)].
        exclusiveMinimum: 0.0
      seed:
        type: integer
        description: Seed of the map; each point's seed is derived from it and the point's name.
        minimum: 1
      settings:
        type: object
        description: >
          Overrides of the `edmd:` block for every point of the map (e.g. kick_angle, kick_time,
          frame_interval, max_collision_rate); checked by the EDMD's own checks.
        default: {}
      rule:
        type: object
        description: Thresholds of the classification (analysis.observables.regime.RegimeRule).
        additionalProperties: false
        default: {window_fraction: 0.5, drift_tol: 0.1, rest_velocity: 0.05}
        properties:
          window_fraction:
            type: number
            description: The classification window is this last fraction of the run [-].
            default: 0.5
            exclusiveMinimum: 0.0
            maximum: 1.0
          drift_tol:
            type: number
            description: Largest fitted change of u_x and z_cm across the window, relative to its scale, of a steady run [-].
            default: 0.1
            exclusiveMinimum: 0.0
          rest_velocity:
            type: number
            description: Mean u_x over the last tenth below which a bed is at rest [sqrt(g R1)].
            default: 0.05
            minimum: 0.0
      dense_nu:
        type: number
        description: Solids fraction that marks the dense lower region of the dT/dz fit [-].
        default: 0.3
        exclusiveMinimum: 0.0
        exclusiveMaximum: 0.74
  chute_theory_figure:
    type: object
    additionalProperties: false
    required: [paper_figure, radius_ratio, density_ratio, temperature_coefficients, temperature_source]
    properties:
      paper_figure:
        type: integer
        description: Figure of Khakhar, McCarthy & Ottino (1999) that this figure reproduces.
        minimum: 1
        maximum: 21
      radius_ratio:
        type: number
        description: Size ratio R̄ = R2/R1 [-].
        minimum: 0.1
        maximum: 1.0
      density_ratio:
        type: number
        description: Material density ratio ρ̄; m̄ = ρ̄R̄³ [-].
        exclusiveMinimum: 0.0
        maximum: 10.0
      beta_deg:
        type: number
        description: Chute inclination β [deg].
        default: 25.0
        minimum: 0.0
        exclusiveMaximum: 90.0
      z0:
        type: number
        description: Height of the boundary state [R1].
        default: 4.0
        exclusiveMinimum: 0.0
      nu0:
        type: number
        description: Volume fraction at z0 [-].
        default: 0.3
        exclusiveMinimum: 0.0
        exclusiveMaximum: 0.64
      x0:
        type: number
        description: Number fraction of species 1 at z0 [-].
        default: 0.5
        exclusiveMinimum: 0.0
        exclusiveMaximum: 1.0
      temperature_coefficients:
        type: array
        description: T̄(z̄) = c0 + c1 z̄ + c2 z̄² + … (increasing powers); must stay positive on [z_min, z_max].
        minItems: 1
        maxItems: 6
        items:
          type: number
      temperature_source:
        type: string
        description: Where the temperature profile comes from, stated in the caption (e.g. a stand-in until the EDMD case exists).
      z_min:
        type: number
        description: Lowest height of the solved range [R1].
        default: 1.0
        exclusiveMinimum: 0.0
      z_max:
        type: number
        description: Highest height of the solved range [R1].
        default: 20.0
        exclusiveMinimum: 0.0
      closure:
        type: string
        description: Thermal-diffusion closure, a name of theory.closures.CLOSURES with a kernel code (e.g. `enskog`, docs/theory.md §3.5; checked against that table at start-up, workflow/config_checks.py).
        default: enskog

  sweep:
    type: object
    additionalProperties: false
    required: [base, grid, seed]
    properties:
      base:
        type: object
        description: >
          The case every point starts from: the keys of a case under `cases:` (engine required), without
          seed and label; each point's values replace or add to it.
        required: [engine]
        properties:
          engine:
            type: string
            enum: [mc, edmd, dem]
      grid:
        type: object
        description: >
          Swept field -> list of values. A field is a case field the engine reads (mc: radius_ratio,
          density_ratio, temperature, box_width, z0, agreement_height; edmd and dem: radius_ratio,
          density_ratio, beta_deg, n1, n2, z0, agreement_height, theory_temperature) or a key of the
          engine's block (e.g. restitution, mu, e, lid_height), which the point sets under `settings:`.
        minProperties: 1
        additionalProperties:
          type: array
          minItems: 1
          items:
            type: [number, integer, string, boolean, "null"]
      seed:
        type: integer
        description: Seed of the sweep; each point's seed is derived from it and the point's name (recorded in the case's `sweep:`).
        minimum: 0

  case:
    type: object
    additionalProperties: false
    required: [engine, seed]
    properties:
      engine:
        type: string
        description: >
          Simulation engine: mc (Metropolis MC, elastic, isothermal box), edmd (event-driven MD,
          inelastic frictionless chute), dem (LAMMPS DEM, inelastic frictional chute).
        enum: [mc, edmd, dem]
      radius_ratio:
        type: number
        description: Size ratio R̄ = R2/R1 (species 1 is the large one) [-].
        default: 1.0
        minimum: 0.1
        maximum: 1.0
      density_ratio:
        type: number
        description: Material density ratio ρ̄ = ρ_s2/ρ_s1; the mass ratio is m̄ = ρ̄ R̄³ [-].
        default: 1.0
        exclusiveMinimum: 0.0
        maximum: 10.0
      temperature:
        type: number
        description: Dimensionless granular temperature T̄ = T/(m1 g R1) [-].
        default: 1.0
        exclusiveMinimum: 0.0
        maximum: 1000.0
      seed:
        type: integer
        description: Seed of every random number of the case (recorded in its outputs).
        minimum: 0
      z0:
        type: [number, "null"]
        description: Per-case override of theory.z0 [R1]; null uses theory.z0.
        default: null
      agreement_height:
        type: [number, "null"]
        description: Per-case override of theory.agreement_height [R1] (chute beds are thinner than the MC bed); null uses theory.agreement_height.
        default: null
        minimum: 0.0
      box_width:
        type: [number, "null"]
        description: Per-case override of mc.box_width [R1] (a narrower box gives a deeper, denser bed); null uses mc.box_width.
        default: null
        minimum: 4.0
        maximum: 1000.0
      label:
        type: [string, "null"]
        description: Legend label in figures; null builds one from the parameters.
        default: null
      beta_deg:
        type: [number, "null"]
        description: Chute inclination β [deg]; required for the chute engines (edmd, dem), unused by mc.
        default: null
        minimum: 0.0
        exclusiveMaximum: 90.0
      n1:
        type: [integer, "null"]
        description: Per-case override of the engine block's n1 (e.g. DEM size runs, where N rises as R̄ falls); null keeps it.
        default: null
        minimum: 1
      n2:
        type: [integer, "null"]
        description: Per-case override of the engine block's n2; null keeps it.
        default: null
        minimum: 0
      settings:
        type: object
        description: >
          Per-case overrides of the engine block (`mc:`, `edmd:` or `dem:`), e.g. a longer t_flow or a
          rougher base for one DEM case; each key must be one of that block's and is checked against
          its schema. Empty keeps the block as it is.
        default: {}
      sweep:
        type: object
        description: >
          Written by the expansion of `sweeps:` only (a hand-written case must not set it): the sweep's
          name, the point's values and the sweep's seed; recorded in the case's outputs.
        additionalProperties: false
        required: [name, point, sweep_seed]
        properties:
          name: {type: string}
          point: {type: object}
          sweep_seed: {type: integer}
      regime:
        type: [string, "null"]
        description: >
          Flow regime the case is in, in words (e.g. "dense free surface, 13 deg" or "paper's stated
          angle, 25 deg under a lid: sheared gas"), named on its claims-table rows and figure
          captions; null: none stated.
        default: null
      theory_temperature:
        type: string
        description: >
          Temperature profile the chute theory uses: measured (quadratic fit of the simulated T̄(z̄),
          Figs. 5-8, 15-18), effective_constant (constant T̄ from the slope of ln(n1/n2), Figs. 9-10),
          effective_linear (T̄ = a + b z̄ fitted to ln(n1/n2), Figs. 19-20). Unused by mc.
        default: measured
        enum: [measured, effective_constant, effective_linear]

  figure:
    type: object
    additionalProperties: false
    required: [kind, cases]
    properties:
      kind:
        type: string
        description: >
          What the figure shows: number_density (n̄_1, n̄_2 vs z̄ of one case with theory),
          number_ratio (ln(n1/n2) vs z̄ of several cases with theory), volume_fraction (ν vs z̄ of several cases),
          temperature (granular temperature T̄(z̄) of one chute case with the quadratic fit the theory uses),
          segregation_map (steady ln(n1/n2) slope of two or more cases against the parameter that varies
          across them, e.g. a sweep's, with the full, no-T-diffusion and no-p-diffusion theories),
          regime_map (the classified runs of the regime maps its `cases` name, `regime_maps:`),
          inelastic_theory (chute cases' ln(n1/n2) slopes against the paper's theory with the measured T
          and the inelastic GHD theory, and the measured against predicted T1/T2),
          chute_theory (the theory-only profiles of the one `chute_theory:` entry its `cases` names),
          widom (Widom insertion into MC cases: mu_i^E(z) against BMCSL and the Eq. 61 test, with the
          settings of `widom:`), dynamics (the gap z1 - z2 of chute cases from the mixed start against
          the transient theory, with the settings of `dynamics:`), convergence (the convergence panel
          of one chute case). The workflow adds the chute_theory, widom, dynamics and convergence
          figures that `chute_theory:`, `widom:`, `dynamics:` and the chute cases imply
          (docs/figures.md); an entry here draws another. The kinds are the table
          analysis.report.figure_kinds.FIGURE_KINDS (checked against it at start-up, so the schema lists
          no kinds and a new kind needs no schema change).
      cases:
        type: array
        description: Cases drawn in the figure.
        minItems: 1
        items:
          type: string
      paper_figure:
        type: [integer, "null"]
        description: >
          Number of the figure of Khakhar, McCarthy & Ottino (1999) that this figure reproduces; null
          for a figure beyond the paper.
        default: null
        minimum: 1
        maximum: 21
      title:
        type: [string, "null"]
        description: Figure title; null uses the paper figure number (or the kind's caption).
        default: null
