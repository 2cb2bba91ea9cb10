# tisph: `make run` sets up .venv and runs the default case; `make test` sets up and runs the tests.
VENV ?= .venv
PY := $(VENV)/bin/python

.PHONY: setup run test validation clean-runs
setup:
	@bash scripts/setup_env.sh

run: setup
	$(PY) scripts/run.py hydrostatic

test: setup
	$(PY) -m pytest -q -n auto

validation: setup
	$(PY) -m pytest -q -m validation

clean-runs:
	rm -rf runs
