$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  spharm-mech workflow configuration (config/config.yaml, documented in config/README.md).
  Defaults are those of the package's dataclasses, one per block (spharm_mech.stages.config
  CONFIG_BLOCKS; SimulationConfig, Material, SolverSettings); tests/test_defaults_once.py
  and tests/test_workflow_config.py check that they agree.
  Unknown keys are errors (additionalProperties: false) so a typo cannot pass silently.
type: object
additionalProperties: false
required: [samples, scenarios]

$defs:
  nonneg_int: {type: integer, minimum: 0}
  gamma_steps:
    description: preferred-curvature multiples, each a full optimisation from the previous result
    type: array
    minItems: 1
    maxItems: 20
    items: {type: number, exclusiveMinimum: 0}
  curvature_mode: {type: string, enum: [paper, additive]}
  activity_edge: {type: string, enum: [mixture, linear]}
  reference_curvature: {type: [number, "null"]}
  stiffness_ratio: {type: number, exclusiveMinimum: 0}
  stretch_ratio: {type: number, exclusiveMinimum: 0}
  event:
    description: one activity event (spharm_mech.activity.ActivityEvent)
    type: object
    additionalProperties: false
    required: [name]
    properties:
      name: {type: string, pattern: "^[A-Za-z0-9_]+$"}
      kind: {type: string, enum: [mesoderm, dorsal_band, gradient, expression]}
      genes:
        type: [object, "null"]
        additionalProperties: {type: number}
        minProperties: 1
      hkb_decay: {type: number, minimum: 0}
      repressor: {type: [string, "null"]}
      target_fraction: {type: [number, "null"], exclusiveMinimum: 0, exclusiveMaximum: 1}
      band_cells: {type: number, exclusiveMinimum: 0}
      nuclear_spacing: {type: number, exclusiveMinimum: 0}
      gamma:
        description: this event's gamma at the last gamma step (earlier steps in proportion); null = the step's gamma
        type: [number, "null"]
        exclusiveMinimum: 0
      stiffness_ratio:
        description: this event's bending-stiffness ratio (lambda); null = simulation.stiffness_ratio
        type: [number, "null"]
        exclusiveMinimum: 0
      percentiles:
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number, minimum: 0, maximum: 100}
      rescale: {type: boolean}
      edge: {type: string, enum: [cell, sharp]}

properties:
  samples:
    description: samples table (TSV, one row per embryo; workflow/schemas/samples.schema.yaml)
    type: string
  data_dir:
    description: folder substituted for "{data_dir}" in the samples table's paths
    type: string
    default: ../shared/data
  threads:
    description: threads of the heavy rules (numpy/BLAS/open3d honour them)
    type: object
    additionalProperties: false
    default: {}
    properties:
      reconstruct: {type: integer, minimum: 1, default: 2}
      simulate: {type: integer, minimum: 1, default: 1}

  synthetic:
    description: the embedded synthetic embryo (points = synthetic in the samples table)
    type: object
    additionalProperties: false
    default: {}
    properties:
      lmax: {type: integer, minimum: 2, maximum: 80, default: 36}
      n_nuclei: {type: integer, minimum: 200, maximum: 100000, default: 6000}
      seed: {type: integer, minimum: 0, default: 0}
      noise: {type: number, minimum: 0, maximum: 1, default: 0.03}

  reconstruct:
    description: points/mesh -> surface -> sphere map -> SH fit -> canonical pose (ReconstructConfig)
    type: object
    additionalProperties: false
    default: {}
    properties:
      lmax: {type: integer, minimum: 1, maximum: 80, default: 36}
      smoothing: {type: number, minimum: 0, default: 1.0e-8}
      surface_method: {type: string, enum: [rbf, poisson], default: rbf}
      target_triangles: {type: [integer, "null"], minimum: 100, default: 20000}
      spacing: {type: [number, "null"], exclusiveMinimum: 0, default: null}
      area_iterations: {type: integer, minimum: 0, default: 300}
      conformal_weight: {type: number, minimum: 0, default: 0.02}
      field_neighbours: {type: integer, minimum: 1, default: 8}
      field_sigma: {type: [number, "null"], exclusiveMinimum: 0, default: null}
      ventral_field: {type: [string, "null"], default: auto}
      anterior_field: {type: [string, "null"], default: auto}
      align: {type: boolean, default: true}
      max_hole_edges: {type: [integer, "null"], minimum: 3, default: 200}
      min_points: {type: integer, minimum: 4, default: 100}

  plot:
    description: PNG angular maps and 3D views of each sample's shape
    type: object
    additionalProperties: false
    default: {}
    properties:
      fields:
        description: >-
          fields to draw; mean_curvature, gaussian_curvature, x, y, z always exist, gene
          fields are drawn for the samples that have them
        type: array
        items: {type: string, pattern: "^[A-Za-z0-9_]+$"}
        default: [mean_curvature, sna]
      level: {type: integer, minimum: 1, maximum: 7, default: 4}

  export:
    description: ParaView meshes (VTK) of shapes and simulation steps
    type: object
    additionalProperties: false
    default: {}
    properties:
      level: {type: integer, minimum: 1, maximum: 7, default: 5}

  analysis:
    description: predicted fields of each scenario's last gamma step (spharm_mech.stages.analysis.predict_fields)
    type: object
    additionalProperties: false
    default: {}
    properties:
      dt: {type: number, exclusiveMinimum: 0, default: 10.0}
      level: {type: integer, minimum: 1, maximum: 7, default: 5}

  observations:
    description: synthetic tracks and cells of synthetic samples (spharm_mech.stages.analysis.make_synthetic)
    type: object
    additionalProperties: false
    default: {}
    properties:
      n_tracks: {type: integer, minimum: 10, maximum: 1000000, default: 300}
      n_cells: {type: integer, minimum: 10, maximum: 1000000, default: 1000}
      noise: {type: number, minimum: 0, default: 0.5}
      cell_noise: {type: number, minimum: 0, default: 0.05}
      seed: {type: integer, minimum: 0, default: 0}

  compare:
    description: predictions vs tracked/segmented cells (compare_tracks, compare_cells)
    type: object
    additionalProperties: false
    default: {}
    properties:
      t0: {type: number, default: 0.0}
      t1: {type: number, default: 10.0}
      use_frames: {type: [boolean, "null"], default: null}
      minutes_per_unit: {type: [number, "null"], exclusiveMinimum: 0, default: null}
      max_distance: {type: number, exclusiveMinimum: 0, default: 20.0}
      n_boot: {type: integer, minimum: 0, maximum: 100000, default: 200}
      seed: {type: integer, minimum: 0, default: 0}

  symmetry:
    description: the symmetry study of each sample (paper Fig. 4; run_symmetry_study)
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled: {type: boolean, default: true}
      scenario: {type: [string, "null"], pattern: "^[A-Za-z0-9_-]+$", default: null}
      replicates: {type: integer, minimum: 1, maximum: 100, default: 6}
      lmax: {type: integer, minimum: 4, maximum: 36, default: 8}
      perturbation: {type: number, minimum: 0, default: 0.5}
      symmetric_activity: {type: boolean, default: true}
      seed: {type: integer, minimum: 0, default: 0}

  simulation:
    description: mechanics shared by all scenarios (SimulationConfig; a scenario may override some keys)
    type: object
    additionalProperties: false
    default: {}
    properties:
      material:
        type: object
        additionalProperties: false
        default: {}
        properties:
          young_modulus: {type: number, exclusiveMinimum: 0, default: 100.0}
          poisson_ratio: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 0.5, default: 0.45}
          thickness: {type: number, exclusiveMinimum: 0, default: 0.5}
      gamma_steps: {$ref: "#/$defs/gamma_steps", default: [2.0, 20.0]}
      curvature_mode: {$ref: "#/$defs/curvature_mode", default: paper}
      activity_edge: {$ref: "#/$defs/activity_edge", default: mixture}
      reference_curvature: {$ref: "#/$defs/reference_curvature", default: null}
      stiffness_ratio: {$ref: "#/$defs/stiffness_ratio", default: 20.0}
      stretch_ratio: {$ref: "#/$defs/stretch_ratio", default: 1.0}
      membrane_gap: {type: number, minimum: 0, default: 5.25}
      mirror: {type: boolean, default: true}
      lmax_fit: {type: [integer, "null"], minimum: 1, default: null}
      intersection_level: {type: integer, minimum: 2, maximum: 7, default: 5}
      membrane_level: {type: integer, minimum: 2, maximum: 8, default: 6}
      volume_tolerance: {type: number, exclusiveMinimum: 0, maximum: 0.1, default: 1.0e-6}
      membrane_tolerance: {type: number, minimum: 0, default: 0.01}
      legacy_stiffness: {type: boolean, default: false}
      self_contact: {type: boolean, default: true}
      contact_distance: {type: [number, "null"], exclusiveMinimum: 0, default: null}
      bisection_steps: {type: integer, minimum: 0, default: 3}
      oversampling: {type: [number, "null"], minimum: 1, default: null}
      quadrature_check: {type: boolean, default: true}
      quadrature_tolerance: {type: number, exclusiveMinimum: 0, default: 1.0e-4}
      gauss_tolerance: {type: number, exclusiveMinimum: 0, default: 1.0e-6}
      solver:
        type: object
        additionalProperties: false
        default: {}
        properties:
          algorithm: {type: string, enum: [LD_LBFGS, LD_MMA, LD_CCSAQ, LN_SBPLX], default: LD_LBFGS}
          memory: {type: integer, minimum: 1, default: 20}
          ftol_rel: {type: number, exclusiveMinimum: 0, default: 1.0e-10}
          xtol_rel: {type: number, exclusiveMinimum: 0, default: 1.0e-9}
          volume_tolerance: {type: number, exclusiveMinimum: 0, default: 1.0e-8}
          max_evaluations: {type: integer, minimum: 1, default: 50000}
          max_time: {type: number, exclusiveMinimum: 0, default: 1800.0}
          progress_interval: {type: number, minimum: 0, default: 5.0}
          precondition: {type: boolean, default: true}
          restarts: {type: integer, minimum: 0, maximum: 20, default: 2}
          volume_by_scaling: {type: boolean, default: true}

  scenarios:
    description: named simulations run on every sample (scenario name -> activity events [+ overrides])
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [events]
      properties:
        description: {type: string}
        events:
          type: array
          minItems: 1
          items: {$ref: "#/$defs/event"}
        gamma_steps: {$ref: "#/$defs/gamma_steps"}
        curvature_mode: {$ref: "#/$defs/curvature_mode"}
        activity_edge: {$ref: "#/$defs/activity_edge"}
        reference_curvature: {$ref: "#/$defs/reference_curvature"}
        stiffness_ratio: {$ref: "#/$defs/stiffness_ratio"}
        stretch_ratio: {$ref: "#/$defs/stretch_ratio"}

  sweep:
    description: >-
      named parameter sweeps (spharm_mech.sweep_config): each point of the product of the
      axes (times the explicit points) is simulated on each sample as one job;
      results/<sample>/sweep/<name>/table.csv gathers them. null removes a sweep in an overlay.
    type: object
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
    additionalProperties:
      type: [object, "null"]
      additionalProperties: false
      properties:
        description: {type: string}
        scenario:
          description: the base scenario (its events and overrides); null = the first scenario
          type: [string, "null"]
        samples:
          description: samples to sweep (null = every sample of the table)
          type: [array, "null"]
          items: {type: string}
          minItems: 1
        axes:
          description: >-
            key -> list of values; keys: a simulation key (stiffness_ratio, legacy_stiffness,
            gamma_steps, lmax_fit, ...), a nested one (material.thickness, solver.max_time),
            events (a list of event lists) or events.<event name>.<event key>
          type: object
          propertyNames: {pattern: "^[A-Za-z0-9_.]+$"}
          additionalProperties: {type: array, minItems: 1}
        points:
          description: explicit points (key -> value each), combined with every product point
          type: array
          minItems: 1
          items:
            type: object
            propertyNames: {pattern: "^[A-Za-z0-9_.]+$"}
        plot:
          description: axes of the heatmaps (default the first two varying axes)
          type: object
          additionalProperties: false
          properties:
            x: {type: string}
            y: {type: string}
