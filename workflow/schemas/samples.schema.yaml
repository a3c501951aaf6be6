$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  One row of config/samples.tsv: one embryo. Give points (a nuclei table, BDTNP geometry.txt,
  a PLY point cloud, or the word "synthetic" for the embedded synthetic embryo), a mesh or
  an SH shape.
  Empty cells are allowed; "{data_dir}" in a path is replaced by the config's data_dir.
type: object
additionalProperties: false
required: [sample]
properties:
  sample:
    description: sample name (results/<sample>/...)
    type: string
    pattern: "^[A-Za-z0-9_-]+$"
  points:
    description: nuclei positions (x, y, z [genes...]), or "synthetic"
    type: string
  genes:
    description: separate gene table whose rows are the first points (BDTNP dge.txt)
    type: string
  mesh:
    description: a triangle mesh (PLY/OBJ/STL/OFF) instead of points
    type: string
  shape:
    description: >-
      an SH shape (.shp3, ours or the original's; its <file>.json sidecar is read if present)
      instead of points or mesh: it enters the chain at the canonical pose
    type: string
  tracks:
    description: >-
      tracked cells for the comparison stage: TrackMate spots CSV/TSV or XML, track_id,t,x,y,z,
      or any table with tracks_columns
    type: string
  tracks_columns:
    description: >-
      column for each role of the tracks table, "track=cell,t=time,x=x,y=y,z=z" (or frame=...),
      or a YAML file with columns, scale, time_scale
    type: string
  tracks_scale:
    description: um per unit of the tracks' x,y,z (one number or three, "0.5,0.5,2"); overrides the file's unit
    type: string
    pattern: "^\\s*[0-9.eE+-]+\\s*(,\\s*[0-9.eE+-]+\\s*,\\s*[0-9.eE+-]+\\s*)?$"
  tracks_time_scale:
    description: minutes per time unit (or frame) of the tracks; overrides the file's unit
    type: string
    pattern: "^\\s*[0-9.eE+-]+\\s*$"
  tracks_allow_2d:
    description: compare 2D tracks (all z equal) with the 3D surface anyway
    type: string
    enum: ["true", "false", "yes", "no", "1", "0", "True", "False"]
  cells:
    description: segmented cells (for the anisotropy comparison)
    type: string
