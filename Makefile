# spharm-mech: one-command set-up, demo, tests and benchmarks.
# `make install` is idempotent: it creates .venv, installs the package and the
# Debian library open3d needs (libusb-1.0), and records what it did in a stamp.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install demo test test-all bench lint format clean

install: $(STAMP)

$(STAMP): pyproject.toml
	@bash .ci/system-deps.sh
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@$(BIN)/python -m pip install --quiet --upgrade pip
	@$(BIN)/python -m pip install --quiet -e '.[dev]'
	@$(BIN)/python -c "import open3d, nlopt, snakemake" \
	  || { echo "install: a dependency does not import (see above)"; exit 1; }
	@touch $(STAMP)
	@echo "install: ready ($(VENV))"

# The whole default workflow (config/config.yaml: the synthetic embryo, L=36, scenarios
# vf and meso, gamma 2 and 20) on 2 cores, then the Snakemake report with the figures.
demo: install
	@$(BIN)/snakemake --cores 2
	@$(BIN)/snakemake --report results/report.html
	@echo "demo: results are in $(CURDIR)/results/ (report: $(CURDIR)/results/report.html)"

# The suite CI runs: everything but tests marked slow.
# pytest exits 5 when it collects no tests: that is a failure here, not a pass.
TEST_ARGS ?= -m "not slow" tests
test: install
	@$(BIN)/python -m pytest -q $(TEST_ARGS); rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "test: no tests collected (failure)"; fi; exit $$rc

test-all: install
	@$(BIN)/python -m pytest -q tests

# The workflow on a real single-node SLURM (installs slurm-wlm + munge; root only, else
# skipped): config/test.yaml locally and via --executor slurm, outputs compared.
.PHONY: test-slurm
test-slurm: install
	@bash tests/slurm/run_slurm_test.sh

bench: install
	@$(BIN)/spharm-mech bench --stage sh reconstruct compare mechanics faces

lint: install
	@$(BIN)/ruff check spharm_mech tests workflow
	@$(BIN)/lint-imports --no-cache
	@$(BIN)/snakefmt --check Snakefile workflow/rules

format: install
	@$(BIN)/ruff format spharm_mech tests workflow
	@$(BIN)/snakefmt Snakefile workflow/rules

clean:
	rm -rf results .snakemake
