# Build skeleton for attrition-kit.  GNU make; recipes are tab-indented.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
.DEFAULT_GOAL := setup

# Debian packages the project needs (checked one by one, installed only if missing).
APT_PACKAGES := python3 python3-venv python3-dev g++ make cmake \
                liggghts libliggghts-dev libopenmpi-dev openmpi-bin lammps \
                chromium chromium-driver wrk

# Use Debian's interpreter for the venv, never whatever python3 is first on PATH.
SYSTEM_PYTHON := /usr/bin/python3
VENV          := .venv
VENV_CFG      := $(VENV)/pyvenv.cfg
STAMP         := $(VENV)/.installed
PY            := $(VENV)/bin/python
PIP           := $(VENV)/bin/pip

# Only directories that exist are linted.
LINT_DIRS := $(wildcard attrition refmodel service harness tests bench notebooks)

SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

export PIP_DISABLE_PIP_VERSION_CHECK := 1
# REQUIRE_LIGGGHTS is deliberately not set here: it is inherited from the environment.

.PHONY: setup apt addon lint test mutants run serve bench notebooks lab fuzz clean distclean

setup: apt $(STAMP) addon

apt:
	@missing=""; \
	for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' "$$p" 2>/dev/null | grep -q 'install ok installed' \
	    || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "apt: installing$$missing"; \
	  $(SUDO) apt-get update; \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive \
	    apt-get install -y --no-install-recommends $$missing; \
	fi

$(VENV_CFG): | apt
	$(SYSTEM_PYTHON) -m venv $(VENV) || { rm -rf $(VENV); exit 1; }

$(STAMP): pyproject.toml requirements.lock $(VENV_CFG)
	$(PIP) install -c requirements.lock -e '.[dev]'
	touch $@

# The C++ add-on: liggghts-attrition = Debian's LIGGGHTS + tangential history/attrition.
ADDON_DIR     := harness/engines/liggghts/addon
ADDON_BUILD   := build/addon
ADDON         := $(ADDON_BUILD)/liggghts-attrition
ADDON_SOURCES := $(wildcard $(ADDON_DIR)/CMakeLists.txt $(ADDON_DIR)/src/*.cpp \
                   $(ADDON_DIR)/src/*.h $(ADDON_DIR)/src/*/*.h)

addon: $(ADDON)

# -O2 as Debian builds LIGGGHTS itself (no fast-math: results stay IEEE)
$(ADDON): $(ADDON_SOURCES) | apt
	@mkdir -p $(ADDON_BUILD)
	cmake -S $(ADDON_DIR) -B $(ADDON_BUILD) -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_CXX_FLAGS_RELEASE=-O2 > $(ADDON_BUILD).cmake.log 2>&1 \
	  || { cat $(ADDON_BUILD).cmake.log; exit 1; }
	cmake --build $(ADDON_BUILD) -j2
	@touch $@

lint: setup
	$(VENV)/bin/ruff check $(LINT_DIRS)
	$(VENV)/bin/ruff format --check $(LINT_DIRS)
	$(VENV)/bin/mypy
	$(VENV)/bin/lint-imports --no-logo

test: setup lint
	$(VENV)/bin/pytest -n 2

# the mutation check: each defect of tests/mutants/*.toml planted in a throwaway copy of
# the checkout, two at a time, and its tests run there; every one must make them fail
# (out/mutants/mutants.md, mutants.json). Not part of test: about 3 minutes (40 mutants, measured 2026-12-25).
mutants: setup
	$(PY) tests/mutants/run.py

# the bundled cases against the add-on and against LAMMPS (its dialect, mechanics only),
# then every bundled sweep (cases/sweeps/) against the add-on
run: setup
	$(VENV)/bin/attrition check --report out/report
	$(VENV)/bin/attrition check --engine lammps --report out/lammps
	@status=0; for sweep in cases/sweeps/*.toml; do \
	  $(VENV)/bin/attrition check --sweep $$sweep --quiet \
	    --report out/sweeps/$$(basename $$sweep .toml) || status=1; \
	done; exit $$status

# random scenes in every production engine: FUZZ_N two-body scenes and FUZZ_ASSEMBLIES
# small assemblies each, one seed from the clock (printed, so a run can be repeated with
# --seed); disagreements shrunk into out/fuzz/ENGINE/ and out/fuzz/ENGINE-assemblies/
FUZZ_N ?= 10000
FUZZ_ASSEMBLIES ?= 200
fuzz: setup
	@seed=$$(date +%s); status=0; for engine in liggghts-attrition liggghts lammps; do \
	  $(VENV)/bin/attrition fuzz --engine $$engine --n $(FUZZ_N) --seed $$seed \
	    --out out/fuzz/$$engine || status=1; \
	  $(VENV)/bin/attrition fuzz --engine $$engine --assemblies --n $(FUZZ_ASSEMBLIES) \
	    --seed $$seed --out out/fuzz/$$engine-assemblies || status=1; \
	done; exit $$status

serve: setup
	$(VENV)/bin/attrition serve

# the teaching notebooks executed, as .ipynb and as HTML that loads nothing remote (math
# as MathML), and an index.html linking them with their run times;
# some set LIGGGHTS (the add-on) and LAMMPS beside the reference, hence the whole setup
notebooks: setup
	$(PY) -m notebooks.execute out/notebooks

# JupyterLab (the optional extra `lab`, not in dev: some 35 packages more) on 127.0.0.1;
# jupytext opens notebooks/*.py as notebooks (double-click), in this venv's kernel
LAB_PORT     ?= 8888
LAB_STAMP    := $(VENV)/.installed-lab
LAB_SETTINGS := $(VENV)/share/jupyter/lab/settings/overrides.json
$(LAB_STAMP): $(STAMP)
	$(PIP) install -c requirements.lock -e '.[dev,lab]'
	$(PY) -m ipykernel install --sys-prefix --name attrition-kit --display-name attrition-kit
	@mkdir -p $(dir $(LAB_SETTINGS))
	echo '{"@jupyterlab/docmanager-extension:plugin": {"defaultViewers": {"python": "Jupytext Notebook"}}}' > $(LAB_SETTINGS)
	touch $@

lab: $(LAB_STAMP)
	$(VENV)/bin/jupyter lab --ip=127.0.0.1 --port=$(LAB_PORT) --no-browser --notebook-dir=notebooks \
	  --ServerApp.contents_manager_class=jupytext.TextFileContentsManager \
	  $(if $(filter 0,$(shell id -u)),--allow-root)

bench: setup
	@if [ -d bench ]; then $(PY) -m bench; else echo "no bench/ yet"; fi

clean:
	rm -rf out build dist .mypy_cache .ruff_cache .pytest_cache .hypothesis
	rm -rf *.egg-info
	find . -path ./$(VENV) -prune -o -type d -name __pycache__ -print0 | xargs -0 rm -rf

distclean: clean
	rm -rf $(VENV)
