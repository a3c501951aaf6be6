# SLURM profile for snakemake-executor-plugin-slurm (pip install snakemake-executor-plugin-slurm):
#   snakemake --profile workflow/profiles/slurm [--configfile config/test.yaml]
# Resource mapping: each rule's threads -> --cpus-per-task, resources.mem_mb -> --mem,
# resources.runtime (minutes) -> --time. Every rule declares all three (workflow/rules).
# The venv (.venv) and the working directory must be on a file system the nodes share.
# Without an accounting database (no sacct) take job states from squeue and keep
# finished jobs visible for longer than the polling interval (slurm.conf MinJobAge >= 120):
#   --slurm-status-command squeue --slurm-no-account
# Proven on a single-node Debian slurm-wlm cluster by `make test-slurm`
# (tests/slurm/run_slurm_test.sh: local and SLURM outputs equal).
executor: slurm
jobs: 50
latency-wait: 60
rerun-incomplete: true
show-failed-logs: true
default-resources:
  mem_mb: 2000
  runtime: 30
  # slurm_partition: "<partition>"   # uncomment for your cluster (default: its default)
  # slurm_account: "<account>"
