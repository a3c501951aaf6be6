# NOT INCLUDED YET (see the Snakefile). Placeholders for the analysis stages that another
# engineer is building in spharm_mech/analysis/; wire them here once the package functions
# exist, then add their outputs to sample_outputs() in common.smk and include this file.
#
# TODO(analysis): rule flow        - displacement / dt at material points per gamma step
#   input:  results/{sample}/{scenario}/{step}/shape.shp3, .../activity.shp3
#   output: results/{sample}/{scenario}/{step}/flow.csv (+ report figure)
# TODO(analysis): rule anisotropy  - cell-shape anisotropy from the deformation gradient F
#   output: results/{sample}/{scenario}/{step}/anisotropy.csv, mesh field in the VTK export
# TODO(analysis): rule compare     - predicted flow vs tracked cells (samples.tsv: tracks),
#   anisotropy vs segmented cells (samples.tsv: cells); speed/direction per region
#   output: results/{sample}/{scenario}/comparison.csv (report table + figure)
# TODO(analysis): rule symmetry_study - paper Fig. 4: reduced / a-p-mirrored outlines x
#   replicates, each simulated like a scenario; output results/{sample}/symmetry/summary.csv
# TODO(analysis): synthetic tracks/cells for the synthetic sample (known truth).
