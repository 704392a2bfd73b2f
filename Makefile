# Quick start (see README): `make serve` serves the app, `make test` runs every test.
# Both set everything up first on a fresh Debian machine with Python >= 3.11.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
SUDO   := $(shell [ "$$(id -u)" = "0" ] || echo sudo)
PORT   ?= 5006
# `make serve` listens on loopback and accepts websocket connections only from its own
# origin.  Serving to a network is explicit: make serve ADDRESS=0.0.0.0 ORIGIN=host.example:5006
# (ORIGIN: comma-separated host[:port] list, as the browser's address bar shows it).
ADDRESS ?= 127.0.0.1
ORIGIN  ?= localhost:$(PORT),127.0.0.1:$(PORT)
# incoming websocket messages above this are refused (the app's largest honest message is a
# few kB; docs/app.md, "Forged messages")
MAX_MESSAGE_BYTES ?= 1048576
comma  := ,
PIP_VERSION := 26.3.1
# pytest-xdist: one test process per core, at most 4 (each browser-test process runs its own
# `panel serve` and chromium); a test waiting for one is stolen by an idle one.  No test may
# depend on another having run before it.  XDIST= runs the tests in one process.
XDIST ?= -n auto --maxprocesses 4 --dist worksteal

.PHONY: setup lock test-latest chromium serve check test reproduce bench validate clean

# Everything is installed at the versions of requirements.lock (pip constraints; pyproject.toml
# keeps the ranges), so a new Panel or Bokeh release changes nothing until `make lock` takes it.
# Then the numba kernels are compiled into their cache (wetgran.md.warmup, 2-3 min on 2 cores),
# so that the app's first simulation and the tests load them instead of compiling.
$(STAMP): pyproject.toml requirements.lock
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet 'pip==$(PIP_VERSION)'
	$(BIN)/pip install --quiet -c requirements.lock -e '.[test,dev]'
	$(BIN)/python -m wetgran.md.warmup
	touch $(STAMP)

setup: $(STAMP)

# Refresh the lock: resolve pyproject.toml's ranges anew in a scratch venv, write
# requirements.lock from it, reinstall .venv from the new lock and run every test against it.
lock:
	rm -rf .venv-lock && $(PYTHON) -m venv .venv-lock
	.venv-lock/bin/pip install --quiet 'pip==$(PIP_VERSION)'
	.venv-lock/bin/pip install --quiet -e '.[test,dev]'
	{ sed -n '1,3p' requirements.lock; .venv-lock/bin/pip freeze --exclude-editable; } > requirements.lock.new
	mv requirements.lock.new requirements.lock && rm -rf .venv-lock
	$(MAKE) test

# The browser tests against the newest Panel and Bokeh releases (not part of .ci/run): an
# upgrade is a decision, taken with `make lock` once this passes.
test-latest: chromium
	rm -rf .venv-latest && $(PYTHON) -m venv .venv-latest
	.venv-latest/bin/pip install --quiet -c requirements.lock -e '.[test,dev]'
	.venv-latest/bin/pip install --quiet --upgrade panel bokeh
	.venv-latest/bin/pip list 2>/dev/null | grep -iE '^(panel|bokeh) '
	.venv-latest/bin/python -m pytest -q -m ui -p no:cacheprovider

# Debian's chromium for the Playwright UI tests (Playwright cannot download its own browser here).
chromium:
	@[ -x /usr/bin/chromium ] || { $(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq chromium; }

serve: $(STAMP)
	$(BIN)/panel serve app/app.py --address $(ADDRESS) --port $(PORT) --num-procs 1 \
	  --websocket-max-message-size $(MAX_MESSAGE_BYTES) \
	  $(foreach o,$(subst $(comma), ,$(ORIGIN)),--allow-websocket-origin='$(o)')

reproduce: $(STAMP)
	$(BIN)/python -m wetgran reproduce

# The fast loop, under 3 min on 2 cores: every test but the long MD runs (marker `slow`) and
# the browser tests (`ui`), with Hypothesis' "dev" profile (fewer examples, tests/conftest.py),
# then the NUMBA_DISABLE_JIT=1 kernel pass without its slow tests.  `make test` runs them all.
# pytest exit code 5 (no tests collected) is a failure, never a pass.
check: $(STAMP)
	@HYPOTHESIS_PROFILE=dev $(BIN)/python -m pytest -q $(XDIST) -m "not slow and not ui"; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "ERROR: pytest collected no tests"; exit 1; fi; \
	[ $$rc -eq 0 ] || exit $$rc; \
	HYPOTHESIS_PROFILE=dev NUMBA_DISABLE_JIT=1 $(BIN)/python -m pytest -q $(XDIST) -m "kernels and not slow" -p no:cacheprovider; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "ERROR: no kernel tests collected for the NUMBA_DISABLE_JIT=1 pass"; exit 1; fi; \
	exit $$rc

# Every test, with Hypothesis' "ci" profile (the full example counts), in three passes: the
# tests without a browser, the browser tests (`ui`: each process runs its own `panel serve` and
# chromium), then the NUMBA_DISABLE_JIT=1 kernel pass.  A browser test that shares the 2 cores
# with a numba test waits for both, so they run apart (times: docs/app.md, "Tests").  Each pass
# prints its 30 slowest tests.
# pytest exit code 5 (no tests collected) is a failure, never a pass.
test: $(STAMP) chromium
	@for sel in "not ui" "ui"; do \
	  HYPOTHESIS_PROFILE=ci $(BIN)/python -m pytest -q $(XDIST) -m "$$sel" --durations=30; rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "ERROR: pytest collected no tests for -m '$$sel'"; exit 1; fi; \
	  [ $$rc -eq 0 ] || exit $$rc; \
	done; \
	HYPOTHESIS_PROFILE=ci NUMBA_DISABLE_JIT=1 $(BIN)/python -m pytest -q $(XDIST) -m kernels -p no:cacheprovider; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "ERROR: no kernel tests collected for the NUMBA_DISABLE_JIT=1 pass"; exit 1; fi; \
	exit $$rc

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_eos.py
	$(BIN)/python benchmarks/bench_md.py

# Re-run the simulation studies of docs/validation.md (resumable; ~40 min on 2 cores) and redraw the figures.
validate: $(STAMP)
	$(BIN)/python -m validation.run_all
	$(BIN)/python -m validation.plots

clean:
	rm -rf $(VENV) .venv-lock .venv-latest .pytest_cache build dist *.egg-info
