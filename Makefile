# granseg: two commands. `make report` runs the default pipeline and builds report.html;
# `make test` runs the test suite. Both create .venv on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
CONFIG ?= config/config.yaml
CORES  ?= all
REPORT ?= report.html
# `make report PROFILE=slurm` runs the jobs through workflow/profiles/slurm (SLURM executor plugin)
PROFILE ?=
PROFILE_ARGS := $(if $(PROFILE),--workflow-profile workflow/profiles/$(PROFILE))
STAMP  := $(VENV)/.installed

export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache
export MPLBACKEND := Agg

.PHONY: setup report test test-slow lint bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e .
	touch $(STAMP)

report: $(STAMP)
	$(BIN)/snakemake --cores $(CORES) --configfile $(CONFIG) --rerun-incomplete $(PROFILE_ARGS)
	$(BIN)/snakemake --cores 1 --configfile $(CONFIG) --report $(REPORT)
	@echo "Report written to $(CURDIR)/$(REPORT)"

test: $(STAMP)
	$(BIN)/python -m pytest

test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: $(STAMP)
	$(BIN)/python benchmarks/mc.py
	$(BIN)/python benchmarks/theory.py
	$(BIN)/python benchmarks/edmd.py
	$(BIN)/python benchmarks/lammps.py
	$(BIN)/python benchmarks/reader.py

clean:
	rm -rf results logs .snakemake report.html
