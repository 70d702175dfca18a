# The default pipeline with every DEM case of the default settings: `make report CONFIG=config/full.yaml`.
# Extends config/config.yaml (same results folder, so the default's finished runs are reused and
# only the cases below are added) with the other two density ratios of Fig. 10 and the R = 0.7 size
# case of Fig. 20, at the default's 7 x 7 d cross-section, dt = t_c/25 and budgets: 27 CPU-min of
# LAMMPS more than the default, about 14 min on 2 cores after a default run, 35 min from scratch.
extends: config/config.yaml

cases:
  dem_rho0.75: {engine: dem, radius_ratio: 1.0, density_ratio: 0.75, beta_deg: 24.0, seed: 403, z0: 10.0, agreement_height: 8.0, theory_temperature: effective_constant}
  dem_rho0.25: {engine: dem, radius_ratio: 1.0, density_ratio: 0.25, beta_deg: 24.0, seed: 402, z0: 10.0, agreement_height: 8.0, theory_temperature: effective_constant}
  # beta = 26 deg for R = 0.7, as in the paper; N2 = N1/R^3 (equal solid volume)
  dem_R0.7: {engine: dem, radius_ratio: 0.7, density_ratio: 1.0, beta_deg: 26.0, seed: 502, n1: 175, n2: 510, z0: 10.0, agreement_height: 8.0, theory_temperature: effective_linear}

figures:
  fig10: {kind: number_ratio, paper_figure: 10, cases: [dem_rho0.5, dem_rho0.25, dem_rho0.75]}
  fig20: {kind: number_ratio, paper_figure: 20, cases: [dem_R0.7, dem_R0.9]}

dynamics:
  cases: [edmd_rho0.5, edmd_rho0.25, edmd_rho0.75, edmd_R0.5, edmd_R0.7, edmd_R0.9,
          edmd25_rho0.5, edmd25_rho0.25, edmd25_rho0.75, edmd25_R0.5, edmd25_R0.7, edmd25_R0.9,
          dem_rho0.5, dem_rho0.25, dem_rho0.75, dem_R0.7, dem_R0.9]
