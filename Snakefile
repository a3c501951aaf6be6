# spharm-mech workflow entry point. Rules live in workflow/rules/*.smk; they name
# files and parameters, the spharm_mech package does the work.


configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/foundation.smk"


rule all:
    default_target: True
    input:
        "results/synthetic/measurements.csv",
        "results/synthetic/embryo.vtk",
