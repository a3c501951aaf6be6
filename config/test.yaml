# Small overlay of config/config.yaml for the end-to-end test (tests/test_workflow.py):
#   snakemake --cores 2 --configfile config/test.yaml
# Low Lmax, few nuclei, coarse membrane/intersection meshes, one gamma step.
# one thread per simulation: the two scenarios and the symmetry study run side by side
threads:
  simulate: 1
synthetic:
  lmax: 8
  n_nuclei: 1500
  noise: 0.0
reconstruct:
  lmax: 8
  target_triangles: 3000
  area_iterations: 100
plot:
  fields: [mean_curvature]
  level: 3
export:
  level: 3
analysis:
  level: 4
observations:
  n_tracks: 150
  n_cells: 300
compare:
  n_boot: 50
symmetry:
  replicates: 2
  lmax: 6
simulation:
  gamma_steps: [2.0]
  membrane_level: 4
  intersection_level: 4
  solver:
    max_time: 120.0
    progress_interval: 0.0
