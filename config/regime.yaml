# The full regime map whose table the README quotes (84 runs of 800 time units, about 12 min on
# 2 cores): both mixtures, seven angles, three bases (hex 1.7 and square 1.4, which spheres of
# R = 0.5 cannot pass; the stated-angle cases' square 1.25), free surface and a lid 9 R1 high.
# `snakemake results/figures/regime.png --cores 2 --configfile config/regime.yaml`
extends: config/config.yaml

regime_maps:
  frictionless:
    beta_deg: [10.0, 12.0, 13.0, 15.0, 17.0, 20.0, 25.0]
    bases:
      - {base_layout: hex, base_spacing: 1.7}
      - {base_layout: square, base_spacing: 1.4}
      - {base_layout: square, base_spacing: 1.25}
