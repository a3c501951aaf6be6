# spharm-mech workflow entry point. Rules live in workflow/rules/*.smk; they name files
# and parameters, the spharm_mech package does the work (workflow/scripts/*.py call it).
#
#   snakemake --cores 2                              # the default run (config/config.yaml)
#   snakemake --cores 2 --configfile config/test.yaml  # overlay another config
#   snakemake --report results/report.html           # after a run
#
# The default config is read from this file's folder, so the workflow also runs with
# --directory elsewhere; a --configfile overlays it key by key.
import os


configfile: os.path.join(workflow.basedir, "config", "config.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/reconstruct.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/export.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/viewer.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/sweep_common.smk"
include: "workflow/rules/sweep.smk"


rule all:
    default_target: True
    input:
        final_outputs(),
        viewer_outputs(),
        sweep_outputs(),
