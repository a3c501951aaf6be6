"""Snakemake script: write the synthetic embryo (shape + nuclei) via the CLI stage."""

import sys

from spharm_mech.cli import main

snakemake = globals()["snakemake"]  # injected by Snakemake's script directive
out_dir = str(snakemake.output.shape).rsplit("/", 1)[0]
with open(snakemake.log[0], "w") as log:
    sys.stdout = log
    status = main(
        [
            "synthetic",
            "-o",
            out_dir,
            "--lmax",
            str(snakemake.params.lmax),
            "--n-nuclei",
            str(snakemake.params.n_nuclei),
            "--seed",
            str(snakemake.params.seed),
        ]
    )
sys.exit(status)
