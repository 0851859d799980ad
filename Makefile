# Two commands on a fresh machine: `make demo` (main job) and `make test` (test suite).
# Each creates the virtual environment in .venv on first use. Torch is pinned to the CPU
# build that lies on this machine kind's disk; an unpinned torch pulls a multi-GB CUDA build.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e ".[test]"
	touch $(STAMP)

.PHONY: install demo test lint typecheck check
install: $(STAMP)

# ruff: lint rules and formatting (config in pyproject.toml [tool.ruff]); check only, no fixes
lint: $(STAMP)
	$(VENV)/bin/ruff check forl_ma tests benchmarks scripts
	$(VENV)/bin/ruff format --check forl_ma tests benchmarks scripts

# mypy on the public API (the files listed in pyproject.toml [tool.mypy])
typecheck: $(STAMP)
	$(VENV)/bin/mypy

# what CI runs: lint, type check, then the tests
check: lint typecheck test

demo: $(STAMP)
	$(VENV)/bin/forl-ma demo

test: $(STAMP)
	$(PY) -m pytest -q -n 2
