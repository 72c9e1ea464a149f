PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SCENARIO ?= scenarios/outdoor_flight.yaml
STUDY ?= scenarios/studies/wind_robustness.yaml
export MUJOCO_GL ?= egl

.PHONY: run plan test test-all bench study lock clean browser

# constraints.txt pins every package of the tested install (the lock); `make lock` regenerates it
$(STAMP): pyproject.toml constraints.txt
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -c constraints.txt -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/longtake run $(SCENARIO) --out renders/$(basename $(notdir $(SCENARIO)))

plan: $(STAMP)
	$(BIN)/longtake plan $(SCENARIO) --out renders/$(basename $(notdir $(SCENARIO)))

# A study: every run of the sweep file on every core, into renders/studies/<name>/ (finished runs
# are kept: run it again to resume). REPEATS=3 runs the first 3 repeats only.
study: $(STAMP)
	$(BIN)/longtake sweep $(STUDY) --out renders/studies/$(basename $(notdir $(STUDY))) $(if $(REPEATS),--repeats $(REPEATS))

# Headless Chromium for the browser test of report.html (Debian's package; Playwright drives it,
# it never downloads a browser of its own).
CHROMIUM := /usr/bin/chromium
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

$(CHROMIUM):
	$(SUDO) apt-get update -q
	DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends chromium

browser: $(CHROMIUM)

test: $(STAMP) $(CHROMIUM)
	$(BIN)/python -m pytest -q

test-all: $(STAMP) $(CHROMIUM)
	$(BIN)/pip install -q -c constraints.txt -e '.[test,cluster]'
	$(BIN)/python -m pytest -q -m ''

bench: $(STAMP)
	$(BIN)/pip install -q -c constraints.txt -e '.[bench]' || true
	for f in bench/bench_*.py; do $(BIN)/python $$f || exit 1; done

# the newest versions pyproject.toml allows, installed into a fresh venv; after the suite passed
# with them (make test), commit constraints.txt
lock:
	rm -rf .venv-lock
	$(PY) -m venv .venv-lock
	.venv-lock/bin/pip install -q --upgrade pip
	.venv-lock/bin/pip install -q -e '.[test]'
	.venv-lock/bin/pip freeze --exclude-editable | grep -v '^pip==' > constraints.txt
	rm -rf .venv-lock

clean:
	rm -rf $(VENV) build *.egg-info
