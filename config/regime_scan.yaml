# The scan that chose the default's dense frictionless conditions (README "Regimes of the
# frictionless chute"): every family of Figs. 5-7 and 15-17 on the square base of spacing 1.25
# (which spheres of R = 0.5 cannot pass) with a free surface, kicked as the default map, at the
# angles between the last steady (10 deg) and the first runaway (12 deg) of the default map.
# `snakemake --cores 2 --configfile config/regime_scan.yaml results/figures/regime_scan.png`
extends: config/config.yaml

regime_maps:
  scan:
    mixtures:
      - {radius_ratio: 1.0, density_ratio: 0.25}
      - {radius_ratio: 1.0, density_ratio: 0.5}
      - {radius_ratio: 1.0, density_ratio: 0.75}
      - {radius_ratio: 0.5, density_ratio: 1.0}
      - {radius_ratio: 0.7, density_ratio: 1.0}
      - {radius_ratio: 0.9, density_ratio: 1.0}
    beta_deg: [10.0, 10.5, 11.0, 11.5]
    bases: [{base_layout: square, base_spacing: 1.25}]
    boundaries: [null]
    duration: 1200.0
    seed: 711
    settings: {kick_angle: 16.0, kick_time: 30.0, frame_interval: 5.0, max_collision_rate: 10000.0}

figures:
  regime_scan: {kind: regime_map, paper_figure: 5, cases: [scan],
                title: "Scan for the dense frictionless families (square 1.25 base, free surface)"}
