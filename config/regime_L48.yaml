# The regime map at L = 48 (issue 13): config/regime_L36.yaml's 128 points (the same sweeps,
# the same point ids) on the paper's embryo zero-padded from its L = 36 to L = 48 (sample
# `paper_L48`: the same surface and fields, 12 more degrees the mechanics may deform).
# Overlay of config/paper.yaml and config/regime_L36.yaml:
#   snakemake --cores 2 --configfile config/paper.yaml config/regime_L36.yaml \
#     config/regime_L48.yaml -- results/paper_L48/sweep/regime36/table.csv \
#     results/paper_L48/sweep/regime36_curvature/table.csv
# On a cluster: add --profile workflow/profiles/slurm (one job per point).
# The map the L = 36 reading is checked against (docs/validation/README.md, "Regime map").
samples: config/samples_regime_L48.tsv
reconstruct:
  lmax: 48
simulation:
  solver:
    # the 12,000-evaluation budget of regime_L36.yaml alone ends a step: an L = 48 step
    # takes up to ~10 min here, and the default 1,800 s time budget was reached under load
    # (docs/validation/README.md), which makes a row depend on the machine
    max_time: 86400.0
sweep:
  regime36:
    samples: [paper_L48]
  regime36_curvature:
    samples: [paper_L48]
