# granflow: `make figures` (the main job) and `make test` do all set-up on a fresh clone.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.DEFAULT_GOAL := help
.PHONY: help setup test test-slow bench figures lint clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $@

setup: $(STAMP)  ## create .venv and install granflow with its dependencies

test: $(STAMP)  ## run the default test suite (under ~15 min on 2 cores)
	$(BIN)/python -m pytest

test-slow: $(STAMP)  ## run the slow tests too
	$(BIN)/python -m pytest -m ''

bench: $(STAMP)  ## run benchmarks/ and rewrite benchmarks/RESULTS.md
	$(BIN)/python -m benchmarks

figures: $(STAMP)  ## solve what the catalog lacks, then regenerate every figure into paper_figures/out/
	$(BIN)/granflow solve --missing
	$(MAKE) -C paper_figures PYTHON=$(abspath $(BIN)/python) all

lint: $(STAMP)  ## ruff (installed into .venv on first use)
	$(BIN)/python -m ruff --version > /dev/null 2>&1 || $(BIN)/pip install --quiet ruff
	$(BIN)/python -m ruff check granflow tests benchmarks analysis paper_figures

clean:  ## remove generated outputs (not the catalog)
	rm -rf paper_figures/out benchmarks/out .pytest_cache
