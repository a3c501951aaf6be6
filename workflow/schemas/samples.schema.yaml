$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  One row of config/samples.tsv: one embryo. Give points (a nuclei table, BDTNP geometry.txt,
  a PLY point cloud, or the word "synthetic" for the embedded synthetic embryo) or a mesh.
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
  tracks:
    description: tracked cells (TrackMate spots CSV or track_id,t,x,y,z), for the comparison stage
    type: string
  cells:
    description: segmented cells (for the anisotropy comparison)
    type: string
