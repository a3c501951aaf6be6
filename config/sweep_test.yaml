# A tiny sweep for the workflow tests (tests/test_sweep_workflow.py), overlaid on
# config/test.yaml:
#   snakemake --cores 2 --configfile config/test.yaml config/sweep_test.yaml \
#       results/synthetic/sweep/tiny/table.csv
# 2 x 2 points at Lmax 8, one gamma step each.
sweep:
  tiny:
    description: bending stiffness ratio x band width, corrected stiffness, Lmax 8
    scenario: vf
    axes:
      stiffness_ratio: [5.0, 20.0]
      events.vf.band_cells: [6, 10]
