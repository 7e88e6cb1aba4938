# Quick start: `make demo` and `make test`. Both create .venv on first use.
# With another environment: `make test VENV=/path/to/venv` uses it as it is (no install).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.hinav-installed
EXTRAS ?= dev,dask,bag,live,gym,animate,ros2,docs,tune
# the tested dependency set (CPython 3.11, Linux x86_64): `make setup` and `make
# wheel-check` install with it; `make lock` regenerates it (see the README, "Install")
CONSTRAINTS := constraints.txt
LOCK_EXTRAS := dev dask bag live gym animate ros2 docs release tune
UV_VERSION  := 0.13.15
# pytest processes per tier (pytest-xdist); JOBS=0 runs in this process
JOBS   ?= 2

# the repository's own .venv is created and kept installed; a VENV given is used as it is
ifeq ($(VENV),.venv)
DEPS := $(STAMP)
else
DEPS :=
endif

# always test this checkout's sources, whichever environment runs them
export PYTHONPATH := $(CURDIR)/src$(if $(PYTHONPATH),:$(PYTHONPATH))

PYTEST := $(BIN)/python -m pytest -q --durations=10
XDIST  := $(if $(filter-out 0 1,$(JOBS)),-n $(JOBS) --dist worksteal,)
NOT_OWN_TARGET := not slow and not ros2

.PHONY: setup demo test lint typecheck unit test-unit test-loop test-fuzz test-slow test-ros2 \
	goldens docs wheel-check lock clean

# hinav with the extras, and the datasets as the editable companion package (the tests
# read them from there, as an installed hinav[benchmarks] does)
$(STAMP): pyproject.toml $(CONSTRAINTS) packages/hinav-benchmarks/pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "hinav needs Python >= 3.11")'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c $(CONSTRAINTS) -e '.[$(EXTRAS)]' \
		-e packages/hinav-benchmarks
	touch $(STAMP)

setup: $(STAMP)

demo: $(DEPS)
	$(BIN)/hinav run --out out/demo

lint: $(DEPS)
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests

typecheck: $(DEPS)
	$(BIN)/mypy src

# The tiers (assigned in tests/conftest.py): unit (< 90 s), closed loop, fuzz.
test-unit: $(DEPS)
	$(PYTEST) $(XDIST) -m "unit and $(NOT_OWN_TARGET)"

test-loop: $(DEPS)
	$(PYTEST) $(XDIST) -m "loop and $(NOT_OWN_TARGET)"

test-fuzz: $(DEPS)
	$(PYTEST) $(XDIST) -m "fuzz and $(NOT_OWN_TARGET)"

# all three tiers in one pytest run (each process collects the suite once, about 7 s of
# CPU, and the two processes share the work of all tiers to the end)
unit: $(DEPS)
	$(PYTEST) $(XDIST) -m "(unit or loop or fuzz) and $(NOT_OWN_TARGET)"

test: lint typecheck unit

test-slow: $(DEPS)
	$(PYTEST) $(XDIST) -m slow

# real ROS 2 nodes over DDS in a network namespace (about 35 s)
test-ros2: $(DEPS)
	$(PYTEST) -m ros2 tests/ros2

# regenerate the golden per-cycle logs (tests/goldens/data) after a deliberate behaviour change
goldens: $(DEPS)
	$(BIN)/python tests/goldens/goldens.py --write

# the reference (mkdocs.yml: the README's sections and an API page per subpackage),
# warnings are errors; into out/site
docs: $(DEPS)
	$(BIN)/python -m mkdocs build --strict --site-dir out/site

# build both sdists and wheels, twine check them, install the wheels (hinav[benchmarks])
# into a fresh venv in a temporary folder with no shared/ above it, smoke-test there
wheel-check:
	PYTHON=$(PYTHON) bash .ci/wheel-check.sh

# regenerate constraints.txt from pyproject.toml; pins already there are kept where they
# still fit (UPGRADE=1 moves every pin to the newest release)
lock:
	rm -rf /tmp/hinav-lock && $(PYTHON) -m venv /tmp/hinav-lock
	/tmp/hinav-lock/bin/python -m pip install --quiet uv==$(UV_VERSION)
	/tmp/hinav-lock/bin/uv pip compile pyproject.toml $(addprefix --extra ,$(LOCK_EXTRAS)) \
		--python-version 3.11 --python-platform linux $(if $(UPGRADE),--upgrade,) \
		--quiet -o $(CONSTRAINTS)
	rm -rf /tmp/hinav-lock

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
