# Two commands for users:  `make demo` and `make test`. Both create .venv in the checkout.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
DEMO_OUT ?= out/demo

.PHONY: demo test lint bench clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip==26.3
	$(PY) -m pip install --quiet -e .
	# compile the planner's numba kernels once (~10 s; cached in __pycache__, loaded in ~0.3 s after)
	$(PY) -c "from pacer_plus_core.runtime.planning import warm_kernels; warm_kernels()"
	touch $@

$(VENV)/.installed-dev: $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@

# The main job: a street of physics pedestrians (the shipped policy under its disclosed assist) recorded
# to an MCAP bag plus a GIF.
demo: $(VENV)/.installed
	$(VENV)/bin/pacer-plus demo --out $(DEMO_OUT)

# Core suite in .venv, then the ROS package built with colcon from PyPI's ros-jazzy wheels and its rclpy
# tests inside a loopback-only network namespace (scripts/ros-ci-test; needs root for unshare -n).
test: $(VENV)/.installed-dev
	$(VENV)/bin/ruff check .
	$(PY) -m pytest
	scripts/ros-ci-test

lint: $(VENV)/.installed-dev
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

bench: $(VENV)/.installed
	$(PY) benchmarks/bench_humanoid.py

clean:
	rm -rf $(VENV) out build install log build-ros *.egg-info
