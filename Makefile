# uavland: two commands set everything up on a fresh machine.
#   make demo   creates .venv if absent, installs uavland, runs the main job
#   make test   creates .venv if absent, installs, runs lint, docs and the whole test suite
# Installing also compiles the engine once (`uavland warmup`, about 20 s).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.uavland-installed
LINTED := $(wildcard src tests benchmarks docs examples)
EXTRAS ?= dev,docs,viz,video,data,robots,dask,rl,geo

.PHONY: install demo test lint format docs bench clean urdf wheel generated convergence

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

# The measured tables the docs include (committed, so the docs build runs none of them).
GEN := docs/_generated
SENS := $(VENV)/bin/uavland sensitivity
LUMPED := --set vehicle.fuselage_mass=32 --set vehicle.motor_mass=0.02 \
	--set vehicle.femur_mass=0.05 --set vehicle.tibia_mass=0.05 \
	--set vehicle.metatarsus_mass=0.05 --set vehicle.hip_arm_mass=0.02
generated: install
	$(VENV)/bin/uavland validate --quiet --rst $(GEN)/validation_table.rst
	$(SENS) --vary friction.mu_s=1.2,2,3,5,10 --vary absorber.stiffness=5e3,1e4,4e4,1e5 \
		--vary absorber.damping=100,1000 --vary vehicle.fuselage_com_z=0.1,0.2,0.3,0.4,0.6 \
		--csv $(GEN)/sensitivity_flat.csv > $(GEN)/sensitivity_flat.txt
	$(SENS) --set friction.mu_s=2 --vary vehicle.fuselage_com_z=0.2,0.4,0.6 \
		> $(GEN)/sensitivity_flat_mu2.txt
	$(SENS) --gear conventional --vary friction.mu_s=2,5 --vary vehicle.fuselage_com_z=0.2,0.4 \
		> $(GEN)/sensitivity_flat_conventional.txt
	$(SENS) $(LUMPED) --vary friction.mu_s=1.2,2,5 --vary vehicle.fuselage_com_z=0.1 \
		> $(GEN)/sensitivity_flat_lumped.txt

# The time-step convergence study (docs/convergence.rst; 100 s on two cores on 2026-12-15).
convergence: install
	$(PY) benchmarks/bench_dt.py --write-docs

urdf: install
	$(VENV)/bin/uavland urdf --out urdf/uav.urdf --gear adaptive
	$(VENV)/bin/uavland urdf --out urdf/conventional.urdf --gear conventional

wheel: install
	rm -rf dist
	$(PY) -m build --wheel --sdist --outdir dist .
	$(VENV)/bin/twine check --strict dist/*

clean:
	rm -rf $(VENV) docs/_build .mypy_cache .ruff_cache .pytest_cache dist build
