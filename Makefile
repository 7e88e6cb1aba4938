# Quick start: `make demo` and `make test`. Both create .venv on first use.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.hinav-installed
EXTRAS ?= dev,dask,bag,gym,animate,ros2

.PHONY: setup demo test lint typecheck unit test-slow test-ros2 goldens clean

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "hinav needs Python >= 3.11")'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[$(EXTRAS)]'
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	$(BIN)/hinav run --out out/demo

lint: $(STAMP)
	$(BIN)/ruff check src tests
	$(BIN)/ruff format --check src tests

typecheck: $(STAMP)
	$(BIN)/mypy src

unit: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow and not ros2"

test: lint typecheck unit

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

# real ROS 2 nodes over DDS in a network namespace (about 35 s)
test-ros2: $(STAMP)
	$(BIN)/python -m pytest -q -m ros2 tests/ros2

# regenerate the golden per-cycle logs (tests/goldens/data) after a deliberate behaviour change
goldens: $(STAMP)
	$(BIN)/python tests/goldens/goldens.py --write

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
