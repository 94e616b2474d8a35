# Two commands do all set-up on a fresh machine:
#   make run   - create .venv, install the project, run the main job on the default scenario:
#                two fills simulated on Dask, the synthetic experiments analysed by every
#                method and scored against the truth; the scorecard is out/default/scorecard.md
#   make test  - create .venv, install the project with its test extra, run the test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test test-slow bench validation clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/silo validate --repeats 2 --out out/default

# the scorecard of every shipped scenario, docs/validation.md (long: about an hour on 2 cores;
# finished runs in out/validation/*/runs are reused)
validation: $(STAMP)
	$(BIN)/silo validate --all --repeats 2 --out out/validation --docs docs/validation.md

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_dem.py --out docs/performance_table.md
	$(BIN)/python benchmarks/bench_analysis.py --out docs/performance_analysis.md

clean:
	rm -rf $(VENV) out .pytest_cache
