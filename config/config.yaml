# spharm-mech default configuration: the embedded synthetic embryo.
synthetic:
  lmax: 36          # SH degree of outline and gene fields (paper: 36)
  n_nuclei: 6000    # target number of nuclei on the outline
  seed: 0           # random seed (same seed -> identical outputs)
export:
  level: 5          # icosphere level of the exported mesh (5 -> 20,480 triangles)
