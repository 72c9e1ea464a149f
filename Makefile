PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SCENARIO ?= scenarios/outdoor_flight.yaml
STUDY ?= scenarios/studies/wind_robustness.yaml
export MUJOCO_GL ?= egl

.PHONY: run plan test test-all bench study clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/longtake run $(SCENARIO) --out renders/$(basename $(notdir $(SCENARIO)))

plan: $(STAMP)
	$(BIN)/longtake plan $(SCENARIO) --out renders/$(basename $(notdir $(SCENARIO)))

# A study: every run of the sweep file on every core, into renders/studies/<name>/ (finished runs
# are kept: run it again to resume). REPEATS=3 runs the first 3 repeats only.
study: $(STAMP)
	$(BIN)/longtake sweep $(STUDY) --out renders/studies/$(basename $(notdir $(STUDY))) $(if $(REPEATS),--repeats $(REPEATS))

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-all: $(STAMP)
	$(BIN)/pip install -q -e '.[test,cluster]'
	$(BIN)/python -m pytest -q -m ''

bench: $(STAMP)
	$(BIN)/pip install -q -e '.[bench]' || true
	for f in bench/bench_*.py; do $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info
