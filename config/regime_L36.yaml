# The regime map's deciding maps at the paper's degree (issue 13): the 8-cell dorsal band
# and the 16 % mesoderm on the paper's embryo at L = 36 (sample `paper`, the data's own
# degree), over the same 24 parameter sets as config/regime.yaml (L = 20, a screening:
# docs/validation/README.md, "Regime map"). Overlay of config/paper.yaml:
#   snakemake --cores 2 --configfile config/paper.yaml config/regime_L36.yaml -- \
#     results/paper/sweep/regime36/table.csv results/paper/sweep/regime36_curvature/table.csv
# On a cluster: add --profile workflow/profiles/slurm (one job per point).
#   regime36:            2 readings x 2 thicknesses x 4 lambdas x {band8, meso} = 32 points
#   regime36_curvature:  C_ref = -0.05 1/um, 2 readings x 2 thicknesses x 2 lambdas x 2 = 16
# Each point runs gamma 2 -> 20 -> 100 (one table row per step).
# the same deterministic evaluation budget as the L = 20 map (config/regime.yaml)
simulation:
  solver:
    max_evaluations: 12000
sweep:
  regime36:
    description: the 8-cell band and the mesoderm at L = 36 over the regime map's parameter sets
    scenario: vf
    samples: [paper]
    axes:
      material.thickness: [0.5, 8.0]
      stiffness_ratio: [1.0, 5.0, 20.0, 50.0]
      events:
        - [{name: band8, kind: dorsal_band, band_cells: 8}]
        - [{name: meso, kind: mesoderm, target_fraction: 0.16}]
      gamma_steps: [[2.0, 20.0, 100.0]]
    points:
      - {legacy_stiffness: false}
      - {legacy_stiffness: true}
    plot: {x: stiffness_ratio, y: material.thickness}
  regime36_curvature:
    description: the same at a prescribed reference curvature of -0.05 1/um, L = 36
    scenario: vf
    samples: [paper]
    axes:
      material.thickness: [0.5, 8.0]
      stiffness_ratio: [1.0, 20.0]
      events:
        - [{name: band8, kind: dorsal_band, band_cells: 8}]
        - [{name: meso, kind: mesoderm, target_fraction: 0.16}]
      reference_curvature: [-0.05]
      gamma_steps: [[2.0, 20.0, 100.0]]
    points:
      - {legacy_stiffness: false}
      - {legacy_stiffness: true}
    plot: {x: stiffness_ratio, y: material.thickness}
