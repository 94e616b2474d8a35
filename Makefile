# Two commands do all set-up on a fresh machine:
#   make run   - create .venv, install the project, run the main job on the default scenario
#   make test  - create .venv, install the project with its test extra, run the test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test test-slow bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/silo run --out out/default

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_dem.py --out docs/performance_table.md
	$(BIN)/python benchmarks/bench_analysis.py --out docs/performance_analysis.md

clean:
	rm -rf $(VENV) out .pytest_cache
