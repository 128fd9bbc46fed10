# Quick start: `make run` (set-up + the main job), `make test` (set-up + lint + every test) and
# `make check` (lint + the tests that start no process, in about a minute).
# Set-up creates .venv if it is missing and installs the pinned requirements and this package.

VENV ?= .venv
PYTHON ?= python3
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check -q
STAMP := $(VENV)/.slide_sim-installed
SOURCES := setup.py setup.cfg package.xml resource/slide_sim requirements.txt requirements-dev.txt \
	$(wildcard slide_sim/*.py slide_sim/*/*.py config/*.yaml config/*/*.yaml config/*/*.json launch/*.py)

# The ROS wheels find their packages through the ament index at the venv prefix.
export AMENT_PREFIX_PATH := $(abspath $(VENV))
# Keep DDS discovery on this machine unless the caller widens it (see README, "Network").
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: setup run test check lint bench bench-connect bench-reliability clean

$(PY):
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(PY) $(SOURCES)
	$(PIP) install -r requirements-dev.txt
	@# The kernels' cache is keyed by the content of every core module (slide_sim/core/_jit.py),
	@# so a reinstall of changed kernels never reuses a stale one and an unchanged one is kept.
	@# setuptools copies into build/ without removing what is gone from the sources: a stale
	@# build/ would install modules that no longer exist.
	rm -rf build slide_sim.egg-info
	$(PIP) install --no-deps --no-build-isolation --force-reinstall .
	@# From the venv folder: run from here, python -m would import (and compile into) the
	@# checkout's slide_sim/ instead of the installed package.
	cd $(VENV) && $(abspath $(PY)) -m slide_sim.venv_setup --link-executables --warm-up
	touch $@

# The ROS simulation standard's interfaces (simulation_interfaces) are not on PyPI: built from
# third_party/ into the venv, once per change of their sources or the pins (the script keeps a
# hash in the venv and does nothing when it matches). docs/development.md says why this way.
setup: $(STAMP)
	$(PY) third_party/build_simulation_interfaces.py $(VENV)

# The main job: the default ride, 60 s of simulated time at 20x real time, then a summary.
run: setup
	$(VENV)/bin/zipline_sim --ros-args --params-file config/zipline.yaml

lint: setup
	$(VENV)/bin/ruff check .

# Every test, in parallel pytest-xdist workers: most of a node test's time is spent waiting
# (discovery, a ride in real time), so more workers than cores pay. Each worker is on a DDS
# domain of its own (test/conftest.py); the tests that compile every kernel share one
# (loadgroup). TEST_WORKERS=0 runs them all in this one process.
TEST_WORKERS ?= 4
test: setup lint
	$(VENV)/bin/pytest -q -n $(TEST_WORKERS) --dist loadgroup --durations=15

# Lint and the tests that start no process and no ROS context (CHECK_FILES in
# test/conftest.py, which fails such a test if it starts one).
check: setup lint
	$(VENV)/bin/pytest -q -m check

bench: setup
	$(PY) bench/physics.py
	$(PY) bench/node.py all
	$(PY) bench/closed_loop.py

# Lockstep against discovery timing: 20 runs of each start order of the controller (~5 min).
bench-connect: setup
	$(PY) bench/closed_loop.py connect --repeat 20

# The long reliability runs (about 15 min): flood, kill -9 x20, 1 h max, 10 min realtime.
bench-reliability: setup
	$(PY) bench/reliability.py flood --seconds 10
	$(PY) bench/reliability.py kill --times 20
	$(PY) bench/reliability.py long-max --minutes 60
	$(PY) bench/reliability.py long-realtime --minutes 10

clean:
	rm -rf $(VENV) build install log *.egg-info
