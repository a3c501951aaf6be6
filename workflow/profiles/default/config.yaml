# Local profile: snakemake --profile workflow/profiles/default
# (2 cores, as on the reference machine; rules' threads and mem_mb are honoured).
cores: 2
resources:
  mem_mb: 8000
printshellcmds: true
rerun-incomplete: true
keep-going: false
show-failed-logs: true
latency-wait: 5
