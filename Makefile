# Two commands on a fresh machine (see README.md):
#   make reproduce   the main job (creates/reuses .venv, installs everything, runs it)
#   make test        the test suite (same environment)
VENV ?= .venv
PY := $(VENV)/bin/python
export OMP_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

.PHONY: install test reproduce bench clean-venv

$(VENV)/.installed: pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -e '.[test,docs]'
	$(PY) -m pip install --quiet --no-deps imitation==1.0.1  # its pins are stale; its needs are in pyproject.toml
	touch $@

install: $(VENV)/.installed

test: install
	$(PY) -m pytest -n 2 --durations=15 $(PYTEST_ARGS)

reproduce: install
	$(PY) -m slgail_paper.reproduce $(REPRODUCE_ARGS)

bench: install
	$(PY) benchmarks/env_speed.py

clean-venv:
	rm -rf $(VENV)
