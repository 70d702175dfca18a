# Bracketing runs: a steady state must be reached from both sides. Extends the default
# configuration with second starts of one density case and one size case of each chute engine,
# the species sorted the other way (`initial_order`), to compare their converged gap and ln(n1/n2)
# slope with the mixed starts of the default cases:
#   snakemake --cores 2 $(for c in edmd_rho0.5 edmd_rho0.5_sorted \
#     edmd_rho0.5_reverse edmd_R0.7 edmd_R0.7_sorted edmd_R0.7_reverse; do echo results_bracket/$c/profiles.json; done) --configfile config/bracket.yaml
# The DEM pair needs several thousand sqrt(d/g) from the sorted side (the layered beds remix slowly),
# far beyond the default budget: run it on a cluster.
extends: config/config.yaml
results_dir: results_bracket

cases:
  edmd_rho0.5_sorted:  {engine: edmd, radius_ratio: 1.0, density_ratio: 0.5, beta_deg: 25.0, seed: 301, z0: 3.0, agreement_height: 2.0,
                        settings: {initial_order: sorted}}
  edmd_rho0.5_reverse: {engine: edmd, radius_ratio: 1.0, density_ratio: 0.5, beta_deg: 25.0, seed: 301, z0: 3.0, agreement_height: 2.0,
                        settings: {initial_order: reverse}}
  edmd_R0.7_sorted:    {engine: edmd, radius_ratio: 0.7, density_ratio: 1.0, beta_deg: 25.0, seed: 322, z0: 3.0, agreement_height: 2.0,
                        settings: {initial_order: sorted}}
  edmd_R0.7_reverse:   {engine: edmd, radius_ratio: 0.7, density_ratio: 1.0, beta_deg: 25.0, seed: 322, z0: 3.0, agreement_height: 2.0,
                        settings: {initial_order: reverse}}
  dem_rho0.5_sorted:   {engine: dem, radius_ratio: 1.0, density_ratio: 0.5, beta_deg: 24.0, seed: 401, z0: 10.0, agreement_height: 8.0, theory_temperature: effective_constant,
                        settings: {initial_order: sorted, convergence: {max_time: 6000.0, max_wall_s: 7200}}}
  dem_R0.9_reverse:    {engine: dem, radius_ratio: 0.9, density_ratio: 1.0, beta_deg: 24.0, seed: 501, n1: 175, n2: 240, z0: 10.0, agreement_height: 8.0, theory_temperature: effective_linear,
                        settings: {initial_order: reverse, convergence: {max_time: 6000.0, max_wall_s: 7200}}}
