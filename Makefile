# Quick start: `make demo` and `make test`. Both create .venv on first use.
# With another environment: `make test VENV=/path/to/venv` uses it as it is (no install).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.hinav-installed
EXTRAS ?= dev,dask,bag,gym,animate,ros2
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
	goldens clean

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "hinav needs Python >= 3.11")'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[$(EXTRAS)]'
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

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
