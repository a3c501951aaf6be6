# The software of every rule: the spharm-mech package with its pinned-by-range dependencies
# (pyproject.toml), installed from this repository. `make install` builds the same thing as
# a venv (.venv), which is what the default and SLURM profiles use; this file is for
# `snakemake --software-deployment-method conda` (not exercised here: no conda on the CI
# machine). pip resolves the path relative to this file.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python =3.11
  - pip
  - pip:
      - -e ../..
