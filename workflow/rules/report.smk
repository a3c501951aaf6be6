# The Snakemake report (snakemake --report results/report.html): figures and tables are
# flagged with report() where they are made; this file holds the run-level description.


report: "../report/workflow.rst"
