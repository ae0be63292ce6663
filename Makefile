# bfsim: `make run` and `make test` each set up .venv from nothing.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
export FIPY_SOLVERS := scipy
export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache
export MPLBACKEND := Agg
export VTK_DEFAULT_OPENGL_WINDOW := vtkEGLRenderWindow

CASE ?= cases/demo.toml
# test processes (pytest-xdist): the suite's CPU time is about 15 min, 8 min of wall time on 2 cores
TEST_WORKERS ?= 2

.PHONY: run test setup bench clean

$(BIN)/bfsim: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(BIN)/bfsim

setup: $(BIN)/bfsim

run: setup
	$(BIN)/bfsim run $(CASE) --force

test: setup
	$(BIN)/python -m pytest -q -x -n $(TEST_WORKERS) --durations=10

bench: setup
	$(BIN)/python benchmarks/profile_speed.py

clean:
	rm -rf $(VENV) results .numba_cache .pytest_cache
