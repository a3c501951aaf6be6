# The regime map of issue 13: where does the 8-cell dorsal band fold at gamma = 20 while
# the mesoderm stays frustrated at gamma = 100? Overlay of config/paper.yaml:
#   snakemake --cores 2 --configfile config/paper.yaml config/regime.yaml -- \
#     results/paper_L20/sweep/regime/table.csv results/paper_L20/sweep/regime_curvature/table.csv
# On a cluster: add --profile workflow/profiles/slurm (one job per point).
#
# The sample is the paper's embryo (vfi_result.shp3) truncated to L = 20 (sample paper_L20:
# its own results folder, so the L = 36 paper runs are untouched); docs/validation/README.md
# ("Regime map") re-runs the points near the furrow / no-furrow boundary at L = 36 and 48.
#   regime:            2 readings x 2 thicknesses (k_b x 4096: 3.6 decades) x 4 lambdas
#                      x 7 activity maps = 112 points, reference curvature from the data
#   regime_curvature:  the second reference curvature (-0.05 1/um, a 20 um furrow radius)
#                      for band8 and the mesoderm, 2 readings x 2 thicknesses x 2 lambdas = 16
# Each point runs gamma 2 -> 20 -> 100 (one table row per step).
samples: config/samples_regime.tsv
reconstruct:
  lmax: 20
# a deterministic budget (not a time limit, which would make the table machine-dependent):
# about 3x what the converged legacy gamma = 100 steps need at L = 20; a step that reaches
# it is in the table as not converged (status violated), not silently dropped
simulation:
  solver:
    max_evaluations: 12000
sweep:
  regime:
    description: where does the 8-cell band fold while the mesoderm stays frustrated?
    scenario: vf
    samples: [paper_L20]
    axes:
      material.thickness: [0.5, 8.0]
      stiffness_ratio: [1.0, 5.0, 20.0, 50.0]
      events:
        - [{name: band4, kind: dorsal_band, band_cells: 4}]
        - [{name: band6, kind: dorsal_band, band_cells: 6}]
        - [{name: band8, kind: dorsal_band, band_cells: 8}]
        - [{name: band10, kind: dorsal_band, band_cells: 10}]
        - [{name: band12, kind: dorsal_band, band_cells: 12}]
        - [{name: band16, kind: dorsal_band, band_cells: 16}]
        - [{name: meso, kind: mesoderm, target_fraction: 0.16}]
      gamma_steps: [[2.0, 20.0, 100.0]]
    points:
      - {legacy_stiffness: false}
      - {legacy_stiffness: true}
    plot: {x: stiffness_ratio, y: material.thickness}
  regime_curvature:
    description: the same question at a prescribed reference curvature of -0.05 1/um
    scenario: vf
    samples: [paper_L20]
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
