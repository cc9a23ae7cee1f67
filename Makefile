# make demo / make test: each does every missing set-up step (Debian packages, .venv, Python
# dependencies, extension build), then runs. Stamps in .venv/ make a second run skip what is done.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMPS := $(VENV)/stamps
BUILD  := build/dev
CPP_SOURCES := $(shell find cpp cmake -type f) CMakeLists.txt

.PHONY: all setup demo test lint format stubs test-cpp test-python bench clean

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

test: lint test-cpp sanitize test-python

# Python by ruff (pyproject.toml [tool.ruff]), C++ by clang-format (.clang-format).
CPP_FORMATTED = $(shell find cpp -name '*.cpp' -o -name '*.hpp')
lint: setup
	$(VENV)/bin/ruff check python tests tools
	$(VENV)/bin/ruff format --check python tests tools
	clang-format --dry-run --Werror $(CPP_FORMATTED)

format: setup
	$(VENV)/bin/ruff check --fix python tests tools
	$(VENV)/bin/ruff format python tests tools
	clang-format -i $(CPP_FORMATTED)

# The type stubs of the compiled module, after a binding changed (tests/test_stubs.py checks them).
stubs: setup
	$(VENV)/bin/python -m pybind11_stubgen baxter_guard._core -o build/stubs --numpy-array-use-type-var
	cp build/stubs/baxter_guard/_core.pyi python/baxter_guard/_core.pyi

test-cpp: setup
	$(VENV)/bin/ctest --test-dir $(BUILD) --output-on-failure

test-python: setup
	$(VENV)/bin/python -m pytest

# The C++ core and its gtests under AddressSanitizer + UndefinedBehaviorSanitizer (build/sanitize, every
# ctest test), then the threaded source and buffer tests under ThreadSanitizer (build/tsan, the tests
# labelled `threaded`); not the Python module. Any report fails the run. cpp/tests/sanitizers/*.supp
# suppress reports inside third-party libraries (OpenNI2). The options are exported to the build too: it
# runs each gtest binary to list its tests.
.PHONY: sanitize
SANITIZE_CMAKE = $(VENV)/bin/cmake -S . -G Ninja -DCMAKE_MAKE_PROGRAM=$(CURDIR)/$(VENV)/bin/ninja \
  -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" -DBAXTER_GUARD_BUILD_TESTS=ON
sanitize: export ASAN_OPTIONS = detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_string_checks=1
sanitize: export UBSAN_OPTIONS = print_stacktrace=1:halt_on_error=1
sanitize: export LSAN_OPTIONS = suppressions=$(CURDIR)/cpp/tests/sanitizers/lsan.supp
sanitize: export TSAN_OPTIONS = suppressions=$(CURDIR)/cpp/tests/sanitizers/tsan.supp:halt_on_error=1:second_deadlock_stack=1
sanitize: $(STAMPS)/python-deps $(STAMPS)/system
	$(SANITIZE_CMAKE) -B build/sanitize -DBAXTER_GUARD_SANITIZE=address,undefined
	$(VENV)/bin/ninja -C build/sanitize
	$(VENV)/bin/ctest --test-dir build/sanitize --output-on-failure
	$(SANITIZE_CMAKE) -B build/tsan -DBAXTER_GUARD_SANITIZE=thread
	$(VENV)/bin/ninja -C build/tsan threaded_tests
	$(VENV)/bin/ctest --test-dir build/tsan -L threaded --output-on-failure

bench: setup
	$(VENV)/bin/baxter-guard bench

# The mutation check of the C++ core (docs/testing.md): a scratch copy of HEAD in /tmp, built there;
# not part of make test (about half an hour on 2 cores). The table goes to build/mutation.md.
.PHONY: mutation
mutation: $(STAMPS)/python-deps $(STAMPS)/system
	$(PY) tools/mutation_check.py -o build/mutation.md

clean:
	rm -rf build $(VENV)
