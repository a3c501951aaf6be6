# The BDTNP embryo (Fowlkes et al. 2008, via novoSpaRc): overlay of config/config.yaml.
#   snakemake --cores 2 --configfile config/bdtnp.yaml [--config data_dir=/path/to/data]
# data_dir is the folder holding bdtnp/geometry.txt and bdtnp/dge.txt.
samples: config/samples_bdtnp.tsv
data_dir: ../shared/data
plot:
  fields: [mean_curvature, sna, twi]
# BDTNP has no dorsal (dl) field: the dorsal-band scenario cannot run on it, so the
# scenarios are replaced by the mesoderm primordium (sna x twi x exp(-hkb), 16 %).
scenarios:
  vf: null
  meso:
    description: the mesoderm primordium (sna x twi x exp(-hkb), 16 % of the area)
    events:
      - {name: meso, kind: mesoderm, target_fraction: 0.16}
