# The regime map of issue 13 (not run yet): overlay of config/paper.yaml.
#   snakemake --cores 2 --configfile config/paper.yaml config/regime.yaml results/paper/sweep/regime/table.csv
# 2 readings x 3 thicknesses (k_b over 3.6 decades: h^3) x 4 lambdas x 7 activity maps
# x 2 reference curvatures = 336 points, each gamma 2 -> 20 -> 100 on vfi_result.shp3.
# On a cluster: --profile workflow/profiles/slurm (one job per point).
sweep:
  regime:
    description: where does the 8-cell band fold while the mesoderm stays frustrated?
    scenario: vf
    samples: [paper]
    axes:
      material.thickness: [0.5, 2.0, 8.0]
      stiffness_ratio: [1.0, 5.0, 20.0, 50.0]
      events:
        - [{name: band4, kind: dorsal_band, band_cells: 4}]
        - [{name: band6, kind: dorsal_band, band_cells: 6}]
        - [{name: band8, kind: dorsal_band, band_cells: 8}]
        - [{name: band10, kind: dorsal_band, band_cells: 10}]
        - [{name: band12, kind: dorsal_band, band_cells: 12}]
        - [{name: band16, kind: dorsal_band, band_cells: 16}]
        - [{name: meso, kind: mesoderm, target_fraction: 0.16}]
      # null: -(mean undeformed H over the active region); -0.05 1/um: a 20 um furrow radius
      reference_curvature: [null, -0.05]
      gamma_steps: [[2.0, 20.0, 100.0]]
    points:
      - {legacy_stiffness: false}
      - {legacy_stiffness: true}
    plot: {x: stiffness_ratio, y: material.thickness}
