# granular-shear: the two user commands are `make figures` and `make test`.
# Every target starts from `setup`, which makes sure the Debian packages are there.

PROFILE ?= quick
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
# Debian's interpreter: it is the one that sees python3-numpy/scipy/matplotlib.
PYTHON ?= /usr/bin/python3
BUILD_DIR ?= build
BIN := $(BUILD_DIR)/bin/granular-shear
RESULTS ?= results
FIG_OUT ?= figures/out
# `make simulate EXECUTOR=slurm SLURM_ARGS="--partition P --account A"` hands
# the runs to Slurm and waits for them (see README, "Running on a cluster").
EXECUTOR ?= local
SLURM_ARGS ?=
ifeq ($(EXECUTOR),local)
RUN_ARGS := --jobs $(JOBS)
else
RUN_ARGS := --executor $(EXECUTOR) --wait $(SLURM_ARGS)
endif

DEB_PACKAGES := cmake g++ make git pkgconf libeigen3-dev libtomlplusplus-dev \
  nlohmann-json3-dev libcli11-dev libgtest-dev \
  python3-numpy python3-scipy python3-matplotlib python3-pytest \
  python3-ase python3-vtk9 \
  python3-jsonschema python3-uncertainties python3-tomli-w \
  latexmk texlive-latex-recommended texlive-latex-extra texlive-fonts-recommended \
  poppler-utils slurm-wlm munge

.PHONY: all setup sim build-all test test-cpp test-python soak bench numerics-study simulate analyse values figures paper status clean

all: sim

# Installs what is missing when run as root on Debian; elsewhere prints the
# command to run and stops.
setup:
	@missing=""; \
	for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && [ -f /etc/debian_version ]; then \
	    echo "setup: installing$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null || exit 1; \
	  else \
	    echo "setup: missing Debian packages. Run:"; \
	    echo "  sudo apt-get install$$missing"; \
	    exit 1; \
	  fi; \
	fi
	@test -x $(PYTHON) || { echo "setup: $(PYTHON) not found (set PYTHON=...)"; exit 1; }
	@$(PYTHON) -c "import numpy, scipy, matplotlib, pytest, ase, vtk, jsonschema, uncertainties, tomli_w" || { echo "setup: $(PYTHON) cannot import numpy/scipy/matplotlib/pytest/ase/vtk/jsonschema/uncertainties/tomli_w"; exit 1; }

$(BUILD_DIR)/CMakeCache.txt:
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release

# `sim` builds only what the pipeline needs; `test` and `bench` build the rest.
sim: setup $(BUILD_DIR)/CMakeCache.txt
	cmake --build $(BUILD_DIR) -j $(JOBS) --target granular-shear

build-all: setup $(BUILD_DIR)/CMakeCache.txt
	cmake --build $(BUILD_DIR) -j $(JOBS)

test: build-all
	$(MAKE) --no-print-directory test-cpp test-python

test-cpp:
	cd $(BUILD_DIR) && ctest -j $(JOBS) --output-on-failure

test-python:
	GRANULAR_SMOKE_RESULTS=$(BUILD_DIR)/smoke-results $(PYTHON) -m pytest -q tests/python

# SIGKILL the pipeline at SOAK_KILLS random moments of the smoke profile
# (tests/fault_soak.py); `make test` runs a short version.
SOAK_KILLS ?= 20
soak: sim
	$(PYTHON) tests/fault_soak.py --binary $(BIN) --kills $(SOAK_KILLS) --work $(BUILD_DIR)/soak

bench: build-all
	$(BUILD_DIR)/bin/granular-bench

# The studies behind the numerics defaults (BENCHMARKS.md); hours of CPU.
# Finished runs in $(STUDY_DIR) are kept, an interrupted one resumes.
STUDY_DIR ?= $(BUILD_DIR)/numerics-study
numerics-study: build-all
	$(BUILD_DIR)/bin/granular-convergence 1000 4 > $(STUDY_DIR)-convergence.md
	$(PYTHON) bench/numerics_study.py run --binary $(BIN) --out $(STUDY_DIR) --jobs $(JOBS)
	$(PYTHON) bench/numerics_study.py report --out $(STUDY_DIR) --plots bench/plots

simulate: sim
	$(PYTHON) -m pipeline run --profile $(PROFILE) --results $(RESULTS) --binary $(BIN) $(RUN_ARGS)

status: sim
	$(PYTHON) -m pipeline status --profile $(PROFILE) --results $(RESULTS) --binary $(BIN)

analyse: simulate
	$(PYTHON) -m pipeline analyse --profile $(PROFILE) --results $(RESULTS) --binary $(BIN)

values: analyse
	$(PYTHON) -m pipeline values --profile $(PROFILE) --results $(RESULTS)

figures: values
	$(PYTHON) -m figures --results $(RESULTS) --profile $(PROFILE) --out $(FIG_OUT)

paper: setup
	$(PYTHON) -m paper.build_paper --values $(RESULTS)/$(PROFILE)/values.json --figures $(FIG_OUT) \
	  --profiles pipeline/profiles --profile $(PROFILE) --build paper/build

clean:
	rm -rf $(BUILD_DIR) paper/build $(FIG_OUT)
