# make demo / make test: each does every missing set-up step (Debian packages, .venv, Python
# dependencies, extension build), then runs. Stamps in .venv/ make a second run skip what is done.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMPS := $(VENV)/stamps
BUILD  := build/dev
CPP_SOURCES := $(shell find cpp cmake -type f) CMakeLists.txt

.PHONY: all setup demo test test-cpp test-python bench clean

all: demo

$(STAMPS)/system: tools/install-system-deps.sh
	tools/install-system-deps.sh
	mkdir -p $(STAMPS) && touch $@

$(PY): | $(STAMPS)/system
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	mkdir -p $(STAMPS)

# Build tools live in the venv so the extension builds without isolation (incrementally, in $(BUILD)).
$(STAMPS)/python-deps: pyproject.toml | $(PY)
	$(PY) -m pip install -q scikit-build-core pybind11 cmake ninja
	$(PY) -m pip install -q $$($(PY) tools/project_dependencies.py)
	touch $@

$(STAMPS)/extension: $(CPP_SOURCES) pyproject.toml $(STAMPS)/python-deps $(STAMPS)/system
	@echo "building the C++ core and extension in $(BUILD) ..."
	$(PY) -m pip install -q --no-build-isolation --no-deps -e . \
	  --config-settings=build-dir=$(BUILD) \
	  --config-settings=cmake.define.BAXTER_GUARD_BUILD_TESTS=ON
	touch $@

# Debian's ROS 1 Python packages (docs/design.md) for the venv: a .pth appends their folder after the
# venv's own site-packages (named to run last), so venv packages are never shadowed.
$(STAMPS)/ros-path: $(STAMPS)/system | $(PY)
	$(PY) -c 'import pathlib, sysconfig; pathlib.Path(sysconfig.get_paths()["purelib"], "zz_debian_dist_packages.pth").write_text("/usr/lib/python3/dist-packages\n")'
	touch $@

setup: $(STAMPS)/extension $(STAMPS)/ros-path

demo: setup
	$(VENV)/bin/baxter-guard demo

test: test-cpp test-python

test-cpp: setup
	$(VENV)/bin/ctest --test-dir $(BUILD) --output-on-failure

test-python: setup
	$(VENV)/bin/python -m pytest

bench: setup
	$(VENV)/bin/baxter-guard bench

clean:
	rm -rf build $(VENV)
