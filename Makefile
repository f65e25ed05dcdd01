# uavland: two commands set everything up on a fresh machine.
#   make demo   creates .venv if absent, installs uavland, runs the main job
#   make test   creates .venv if absent, installs, runs lint, docs and the whole test suite
# Installing also compiles the engine once (`uavland warmup`, about 20 s).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.uavland-installed
LINTED := $(wildcard src tests benchmarks docs examples)
EXTRAS ?= dev,docs,viz,robots,dask

.PHONY: install demo test lint format docs bench clean urdf wheel

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): $(PY) pyproject.toml
	$(PY) -m pip install --quiet -e ".[$(EXTRAS)]"
	$(VENV)/bin/uavland warmup
	@touch $(STAMP)

install: $(STAMP)

demo: install
	$(VENV)/bin/uavland info
	$(VENV)/bin/uavland adapt --terrain step:0.05
	$(VENV)/bin/uavland adapt --terrain slope:10
	mkdir -p out
	$(VENV)/bin/uavland drop --terrain step:0.05 --duration 1.0 --plot out/drop_step.png --save out/drop_step.npz --html out/drop_step.html
	$(VENV)/bin/uavland drop --terrain slope:10 --duration 1.0 --plot out/drop_slope.png --json > out/drop_slope.json
	@tail -n 1 out/drop_slope.json
	$(VENV)/bin/uavland drop --terrain flat --vy 1.5 --start touchdown --duration 2.5 --plot out/case1_adaptive.png
	$(VENV)/bin/uavland drop --terrain flat --vy 1.5 --start touchdown --duration 2.5 --gear conventional --plot out/case1_conventional.png
	$(VENV)/bin/uavland drop --terrain slope:10 --vy -0.2 --start touchdown --duration 2.5 --gear conventional --plot out/case2_conventional.png
	$(VENV)/bin/uavland boundary --slopes 0:20:5 --resolution 0.05 --plot out/boundary.png --csv out/boundary.csv --db out/boundary.sqlite --quiet
	$(VENV)/bin/uavland validate --no-boundaries --quiet

lint: install
	$(VENV)/bin/ruff check $(LINTED)
	$(VENV)/bin/ruff format --check $(LINTED)
	$(VENV)/bin/mypy

format: install
	$(VENV)/bin/ruff format $(LINTED)
	$(VENV)/bin/ruff check --fix $(LINTED)

docs: install
	$(VENV)/bin/sphinx-build -W --keep-going -q -b html docs docs/_build/html

test: lint docs
	$(PY) -m pytest -q

bench: install
	$(PY) benchmarks/run_all.py

urdf: install
	$(VENV)/bin/uavland urdf --out urdf/uav.urdf --gear adaptive
	$(VENV)/bin/uavland urdf --out urdf/conventional.urdf --gear conventional

wheel: install
	rm -rf dist
	$(PY) -m build --wheel --sdist --outdir dist .
	$(VENV)/bin/twine check --strict dist/*

clean:
	rm -rf $(VENV) docs/_build .mypy_cache .ruff_cache .pytest_cache dist build
