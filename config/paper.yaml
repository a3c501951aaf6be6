# The paper's own embryo through the workflow: overlay of config/config.yaml.
#   snakemake --cores 2 --configfile config/paper.yaml [--config data_dir=/path/to/data]
# The sample is the original's vfi_result.shp3 (L = 36, BDTNP cohort-6 genes + dorsal):
# the only embryo with the dorsal field the paper's dorsal-band map needs. It enters the
# chain at the canonical pose (samples table column `shape`), oriented by sna__6 (d-v)
# and Dfd__6 (a-p), as docs/validation/vfi_scenarios.py does.
samples: config/samples_paper.tsv
data_dir: ../shared/data
plot:
  fields: [mean_curvature, sna__6, dorsal, Dfd__6]
# the symmetry study has its own validation run (docs/validation/README.md)
symmetry:
  enabled: false
# the paper's parameters (config/config.yaml: E = 100 Pa, nu = 0.45, h = 0.5 um, lambda = 20)
scenarios:
  vf:
    description: ventral furrow, the paper's dorsal band (dl x exp(-hkb), 8 cells wide), gamma 2 -> 20
    events:
      - {name: vf, kind: dorsal_band, band_cells: 8}
  meso:
    description: the full mesoderm primordium (sna x twi x exp(-hkb), 16 % of the area), gamma 2 -> 20 -> 100
    gamma_steps: [2.0, 20.0, 100.0]
    events:
      - {name: meso, kind: mesoderm, target_fraction: 0.16}
  vf_cf:
    description: >-
      Fig. 2d: ventral and cephalic furrow simultaneously; the ventral furrow at the
      steps' gamma (20 at the last) and lambda 20, the cephalic furrow (Dfd, 5 % of the
      area) with its own gamma 10 and lambda 10
    events:
      - {name: vf, kind: dorsal_band, band_cells: 8}
      - {name: cf, kind: expression, genes: {Dfd: 1.0}, repressor: null, gamma: 10.0, stiffness_ratio: 10.0}
