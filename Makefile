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
	touch $@

$(VENV)/.installed-dev: $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@

# The main job. Until the runtime lands it builds a pedestrian body and renders it; nothing more.
demo: $(VENV)/.installed
	$(VENV)/bin/pacer-plus humanoid --height 1.72 --mass 68 --sex female \
		--mjcf $(DEMO_OUT)/body.xml --urdf $(DEMO_OUT)/body.urdf --png $(DEMO_OUT)/body.png
	@echo "demo: built one pedestrian body (no simulation yet); open $(DEMO_OUT)/body.png"

test: $(VENV)/.installed-dev
	$(VENV)/bin/ruff check .
	$(PY) -m pytest

lint: $(VENV)/.installed-dev
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

bench: $(VENV)/.installed
	$(PY) benchmarks/bench_humanoid.py

clean:
	rm -rf $(VENV) out build install log *.egg-info
