# spharm-mech workflow configuration: the default run on the embedded synthetic embryo.
# Validated at parse time against workflow/schemas/config.schema.yaml (types, ranges,
# defaults; unknown keys are errors). Every key is described in config/README.md.
# Another file given with --configfile overlays this one key by key (see config/test.yaml).

# Samples table: one row per embryo (workflow/schemas/samples.schema.yaml).
samples: config/samples.tsv
# Folder substituted for "{data_dir}" in the samples table (the shared real data).
data_dir: ../shared/data

# Threads of the heavy rules (numpy/BLAS honour them: OMP_NUM_THREADS & co. and threadpoolctl).
# simulate: 1 — threaded BLAS does not speed the mechanics' small products up, so the two
# scenarios run side by side on 2 cores, one thread each, instead of one after the other.
threads:
  reconstruct: 2
  simulate: 1

# The embedded synthetic embryo (samples with points = synthetic).
synthetic:
  lmax: 36          # SH degree of the true outline and gene fields
  n_nuclei: 6000    # target number of nuclei (the result has ~97 % of it)
  seed: 0           # random seed: same seed -> identical nuclei and outputs
  noise: 0.03       # additive noise (SD) on nucleus gene values, clipped to [0, 1]

# points -> surface -> parameterize -> fit -> align (spharm_mech.fit.config.ReconstructConfig).
reconstruct:
  lmax: 36                 # SH degree of the fit (paper: 36)
  smoothing: 1.0e-8        # Tikhonov weight on [L(L+1)]^2 c^2
  surface_method: rbf      # rbf (implicit RBF + isosurface) or poisson (open3d)
  target_triangles: 20000  # triangles of the surfaced mesh (null: as surfaced)
  spacing: null            # surfacing grid step, um (null: bounding box / 200)
  area_iterations: 300     # area-relaxation iterations of the sphere map
  conformal_weight: 0.02   # weight of the conformal term during area relaxation
  field_neighbours: 8      # k of the Gaussian k-NN transfer of gene values to vertices
  field_sigma: null        # its Gaussian width, um (null: median nucleus spacing)
  ventral_field: auto      # gene orienting d-v (ventral at -z); auto = sna, else twi; null = shape only
  anterior_field: auto     # gene orienting a-p (anterior at -x); auto = Dfd; null = shape only
  align: true              # put the fitted shape in the canonical pose
  max_hole_edges: 200      # from-mesh: refuse to close a longer boundary loop
  min_points: 100          # fewest points accepted

# Figures of each sample's shape (angular map + 3D view per field).
plot:
  fields: [mean_curvature, sna]   # gene fields are drawn for samples that have them
  level: 4                        # icosphere level of the 3D views

# ParaView meshes (VTK, per-vertex fields, curvature, normals, displacement).
export:
  level: 5          # icosphere level (5 -> 20,480 triangles)

# Predicted fields of each scenario's last gamma step: flow and a-p anisotropy.
analysis:
  dt: 10.0          # minutes from the undeformed shape to the last gamma step (velocity = displacement / dt)
  level: 5          # icosphere level of the predicted-fields table and figures

# Synthetic tracks/cells of synthetic samples, from a different run than the one they are
# compared with (the scenario's first gamma step, else another scenario's last step).
observations:
  n_tracks: 300     # tracked cells (times 0, 5, 10 min)
  n_cells: 1000     # segmented cells
  noise: 0.5        # SD of the position noise, um
  cell_noise: 0.05  # relative noise on the cell semi-axes
  seed: 0           # random seed

# Predictions vs observations: the synthetic ones and the samples table's tracks/cells.
compare:
  t0: 0.0               # first time point of the tracks compared (minutes, or frames)
  t1: 10.0              # second time point
  use_frames: null      # true: t0/t1 are frames; null: frames only if the tracks have no times
  minutes_per_unit: null  # minutes per time unit (or frame) of the tracks (null: 1)
  max_distance: 20.0    # farthest an observation may be from the surface, um (farther: warned, dropped)
  n_boot: 200           # bootstrap resamples of the confidence intervals
  seed: 0               # bootstrap seed

# Symmetry study per sample (paper Fig. 4): sphere, 1-4 coefficient reductions, full and
# a-p mirrored outlines x replicates, each simulated with the scenario's mechanics.
symmetry:
  enabled: true
  scenario: null          # scenario whose mechanics and first event are used (null: the first)
  replicates: 3           # replicates per outline (paper: 6)
  lmax: 8                 # SH degree of the study's outlines
  perturbation: 0.5       # SD of the seeded random coefficient perturbation, um
  symmetric_activity: true  # activity map mirrored a-p for the a-p symmetric outlines
  seed: 0                 # base seed of the perturbations

# Shell mechanics shared by all scenarios: the paper's VFI run (docs/architecture.md, "Mechanics").
simulation:
  material:
    young_modulus: 100.0   # E, Pa
    poisson_ratio: 0.45    # nu
    thickness: 0.5         # h, um
  gamma_steps: [2.0, 20.0] # preferred-curvature multiples, each a full optimisation
  curvature_mode: paper    # paper: C0 = (1-a) H0 + a*gamma*C_ref; additive: C0 = H0 + a*gamma*C_ref
  activity_edge: mixture   # edge nodes: mixture of the covered tissue (exact) or linear C0
  reference_curvature: null  # C_ref, 1/um (null: -(mean undeformed H over the active region))
  stiffness_ratio: 20.0    # bending stiffness multiplier in the active region (lambda)
  stretch_ratio: 1.0       # in-plane stiffness multiplier in the active region
  membrane_gap: 5.25       # vitelline membrane offset, um (h/2 + 5 um)
  mirror: true             # impose sagittal mirror symmetry (fewer unknowns)
  lmax_fit: null           # highest free degree (null: the shape's Lmax)
  intersection_level: 5    # icosphere level of the self-intersection check
  membrane_level: 6        # icosphere level of the membrane constraint
  volume_tolerance: 1.0e-6 # accepted |dV|/V of a step
  membrane_tolerance: 0.01 # accepted membrane penetration, um
  legacy_stiffness: false  # true: the original code's stiffness handling (comparison only)
  self_contact: true       # repel parts of the shell a fold brings together
  contact_distance: null   # gap a fold may close to, um (null: the shell thickness)
  bisection_steps: 3       # gamma bisections after a self-intersecting step
  oversampling: null       # quadrature nodes per (Lmax+1) in theta (null: 3); raise if flagged
  quadrature_check: true   # re-check each step on a grid with twice the nodes
  quadrature_tolerance: 1.0e-4  # flag a step whose energy differs more there (relative)
  gauss_tolerance: 1.0e-6  # flag a step whose int K dA/4pi is off 1 by more
  solver:
    algorithm: LD_LBFGS    # gradient-based default; LN_SBPLX = SubPlex (the original's)
    ftol_rel: 1.0e-10      # relative energy change to stop
    xtol_rel: 1.0e-9       # relative coefficient change to stop
    volume_tolerance: 1.0e-8  # |dV|/V allowed inside the optimiser
    max_evaluations: 50000 # evaluation budget per step (reaching it = not converged)
    max_time: 1800.0       # time budget per step, s
    progress_interval: 5.0 # seconds between progress lines in the log (0 = silent)
    precondition: true     # per-degree preconditioning of the free coefficients
    restarts: 2            # restarts after an NLopt failure or roundoff stop
    volume_by_scaling: true # hold the volume exactly by scaling about c00 (else an AUGLAG equality)

# Scenarios: each runs on every sample; events build the activity map; a scenario may
# override gamma_steps, curvature_mode, reference_curvature, stiffness_ratio, stretch_ratio.
scenarios:
  vf:
    description: ventral furrow, the paper's dorsal band (dl x exp(-hkb), 8 cells wide)
    events:
      - {name: vf, kind: dorsal_band, band_cells: 8}
  meso:
    description: the full mesoderm primordium (sna x twi x exp(-hkb), 16 % of the area)
    events:
      - {name: meso, kind: mesoderm, target_fraction: 0.16}
