# Two commands for a fresh machine with Python 3.11 (see README.md):
#   make study   set up .venv from the pinned requirements, run the whole study (snakemake -j2)
#                and write its report, results/report.html
#   make test    set up .venv and run the tests
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
JOBS ?= 2

.PHONY: study test venv clean-results

venv: $(STAMP)

# Re-created whenever the pinned requirements or the package metadata change.
$(STAMP): requirements.lock.txt pyproject.toml
	@$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11), f"Python 3.11 needed, found {sys.version.split()[0]}: make PYTHON=/path/to/python3.11"'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.lock.txt
	$(BIN)/python -m pip install --quiet --no-deps -e .
	touch $(STAMP)

study: $(STAMP)
	$(BIN)/snakemake -j$(JOBS)
	$(BIN)/snakemake --report results/report.html

test: $(STAMP)
	$(BIN)/python -m pytest

clean-results:
	rm -rf results .snakemake
