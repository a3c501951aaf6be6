# Shell mechanics: the paper's VFI run (Methods, "Model parameters"; docs/architecture.md, "Mechanics").
material:
  young_modulus: 100.0     # E (Pa)
  poisson_ratio: 0.45      # nu
  thickness: 0.5           # h (um)
gamma_steps: [2.0, 20.0]   # preferred-curvature multiples, each a full optimisation
curvature_mode: paper      # paper: C0 = (1-a) H0 + a*gamma*C_ref ; additive: C0 = H0 + a*gamma*C_ref
activity_edge: mixture   # edge nodes: mixture of the covered tissue (exact) or linear C0
reference_curvature: null  # C_ref (1/um); null = -(mean undeformed H over the active region)
stiffness_ratio: 20.0      # bending stiffness multiplier in the active region (lambda)
stretch_ratio: 1.0         # in-plane stiffness multiplier in the active region
membrane_gap: 5.25         # vitelline membrane offset (um): h/2 + 5 um
mirror: true               # sagittal mirror symmetry (about 40 % fewer unknowns)
lmax_fit: null             # highest free degree (null = the shape's Lmax)
legacy_stiffness: false    # true = the original code's stiffness handling (for comparison only)
self_contact: true         # repel parts of the shell a fold brings together
contact_distance: null     # gap a fold may close to (um); null = the shell thickness
bisection_steps: 3         # gamma bisections after a self-intersecting step
oversampling: null         # quadrature nodes per (Lmax+1) in theta (null = 3); raise if a step is flagged
quadrature_check: true     # re-check each step on a grid with twice the nodes
quadrature_tolerance: 1.0e-4  # flag a step whose energy differs more there (relative)
gauss_tolerance: 1.0e-6    # flag a step whose int K dA/4pi is off 1 by more
solver:
  algorithm: LD_LBFGS      # gradient-based (default); LN_SBPLX = SubPlex (the original), same objective
  ftol_rel: 1.0e-10
  xtol_rel: 1.0e-9
  max_evaluations: 50000
  max_time: 1800.0
events:
  - name: vf
    kind: dorsal_band      # dl^alpha * exp(-hkb) > eps, eps set for an 8-cell-wide band
    band_cells: 8
