# Two commands on a fresh machine: `make demo` (main job) and `make test` (test suite).
# Each creates the virtual environment in .venv on first use. Torch is pinned to the CPU
# build that lies on this machine kind's disk; an unpinned torch pulls a multi-GB CUDA build.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# The Ray tests (Tune sweeps, RLlib) run in a second environment: ray[rllib] pins gymnasium 1.2.2,
# the main one stays on the newest gymnasium.
RAY_VENV ?= .venv-ray
RAY_PY := $(RAY_VENV)/bin/python
RAY_STAMP := $(RAY_VENV)/.installed
RAY_TESTS := tests/test_sweep_tune.py tests/test_rllib.py

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e ".[test]"
	touch $(STAMP)

$(RAY_STAMP): pyproject.toml
	python3 -m venv $(RAY_VENV)
	$(RAY_PY) -m pip install -q --upgrade pip
	$(RAY_PY) -m pip install -q torch==2.13.0
	$(RAY_PY) -m pip install -q -e ".[rllib,test]"
	touch $(RAY_STAMP)

.PHONY: install demo test test-ray lint typecheck check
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

# the Ray tests in .venv-ray (fails, not skips, when ray.rllib cannot be imported there)
test-ray: $(RAY_STAMP)
	$(RAY_PY) -c "import ray.rllib, ray.tune"
	$(RAY_PY) -m pytest -q $(RAY_TESTS)
