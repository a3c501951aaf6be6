# The regime map at the paper's degree (issue 13): config/regime.yaml's 128 points on the
# paper's embryo at L = 36 (sample `paper`, the data's own degree) instead of L = 20 (a
# screening: its classes change with L, docs/validation/README.md "Regime map").
# Overlay of config/paper.yaml:
#   snakemake --cores 2 --configfile config/paper.yaml config/regime_L36.yaml -- \
#     results/paper/sweep/regime36/table.csv results/paper/sweep/regime36_curvature/table.csv
# On a cluster: add --profile workflow/profiles/slurm (one job per point).
#   regime36:            2 readings x 2 thicknesses x 4 lambdas x 7 activity maps = 112
#   regime36_curvature:  C_ref = -0.05 1/um, band8 and the mesoderm, 2 readings x
#                        2 thicknesses x 2 lambdas = 16
# Each point runs gamma 2 -> 20 -> 100 (one table row per step).
# the same deterministic evaluation budget as the L = 20 map (config/regime.yaml)
simulation:
  solver:
    max_evaluations: 12000
sweep:
  regime36:
    description: where does the 8-cell band fold while the mesoderm stays frustrated? (L = 36)
    scenario: vf
    samples: [paper]
    axes:
      material.thickness: [0.5, 8.0]
      stiffness_ratio: [1.0, 5.0, 20.0, 50.0]
      events:
        - [{name: band8, kind: dorsal_band, band_cells: 8}]
        - [{name: meso, kind: mesoderm, target_fraction: 0.16}]
        - [{name: band4, kind: dorsal_band, band_cells: 4}]
        - [{name: band6, kind: dorsal_band, band_cells: 6}]
        - [{name: band10, kind: dorsal_band, band_cells: 10}]
        - [{name: band12, kind: dorsal_band, band_cells: 12}]
        - [{name: band16, kind: dorsal_band, band_cells: 16}]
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
