# Newcomer entry points. Only python3, make and the package registries are assumed.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.crawlstance-installed

.PHONY: test-full demo test lint bench browser clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	$(BIN)/python -m stability._numba.warm
	$(BIN)/python -m planner.warm
	touch $(STAMP)

# The main job on a built-in default (see README).
demo: $(STAMP)
	$(BIN)/crawlstance demo --out out/demo

# Headless Chromium for the browser tests (Debian's package; needs root or sudo, skipped otherwise).
browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
	  { if [ "$$(id -u)" = 0 ]; then (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) >/dev/null; \
	    elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then (sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) >/dev/null; \
	    else echo "no root: browser tests will be skipped (install Debian's chromium to run them)"; fi; } || \
	  echo "could not install chromium: browser tests will be skipped"

test: $(STAMP) browser
	$(BIN)/python -m pytest -n 2 -q

test-full: $(STAMP) browser  # every robot x terrain simulation and every navigation course
	CRAWLSTANCE_FULL_SUITES=1 $(BIN)/python -m pytest -n 2 -q

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# The peers (hpp-centroidal-dynamics, pypoman, jet-leg); pypoman's pycddlib builds against
# Debian's libcdd-dev. A peer that does not install is reported and skipped by the benchmarks.
bench: $(STAMP)
	@if [ "$$(id -u)" = 0 ] && ! dpkg -s libcdd-dev >/dev/null 2>&1; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libcdd-dev libgmp-dev) >/dev/null || true; fi
	@for peer in hpp-centroidal-dynamics pypoman "jet-leg cvxopt"; do \
	  $(BIN)/python -m pip install --quiet $$peer || echo "$$peer did not install: its rows are skipped"; done
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache .hypothesis
