# Preset: the one swept regime where the paper's furrow contrast appears (issue 13,
# docs/validation/README.md "Regime map"). Overlay of config/paper.yaml:
#   snakemake --cores 2 --configfile config/paper.yaml config/contrast.yaml
# Legacy stiffness reading (the original code's moduli), a 16x thicker shell (h = 8 um:
# bending 4096x the paper's h = 0.5 um) and lambda = 50. The 8-cell dorsal band forms a
# furrow at gamma = 20 while the full mesoderm at gamma = 100 is pushed ~23 um in but stays
# convex across the ventral midline (no furrow by analysis.indicators' definition). The
# classification is marginal: at L = 36 the band's concave fraction is 0.50 (threshold
# 0.5) and the mesoderm's 0.46. Not the paper's stated parameters: the default stays
# config/config.yaml. Its own sample name keeps the paper overlay's results/paper/ untouched.
samples: config/samples_contrast.tsv
simulation:
  legacy_stiffness: true
  stiffness_ratio: 50.0
  material:
    thickness: 8.0
  solver:
    max_evaluations: 12000
scenarios:
  vf:
    description: "contrast preset: the 8-cell dorsal band, gamma 2 -> 20 -> 100 (furrow at 20)"
    gamma_steps: [2.0, 20.0, 100.0]
    events:
      - {name: vf, kind: dorsal_band, band_cells: 8}
  meso:
    description: "contrast preset: the full mesoderm (16 %), gamma 2 -> 20 -> 100 (no furrow at 100)"
    gamma_steps: [2.0, 20.0, 100.0]
    events:
      - {name: meso, kind: mesoderm, target_fraction: 0.16}
  vf_cf: null
