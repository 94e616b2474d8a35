# Two commands do all set-up on a fresh machine:
#   make run   - create .venv, install the project, run the main job on the default scenario:
#                two fills simulated on Dask, the synthetic experiments analysed by every
#                method and scored against the truth; the scorecard is out/default/scorecard.md
#   make test  - create .venv, install the project with its test extra, run the test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test test-slow bench validation validation-full-scale clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/silo validate --repeats 2 --out out/default

# the scorecard of the shipped scenarios, docs/validation.md (about 25 minutes on 2 cores;
# finished runs in out/validation/*/runs are reused). The full-scale scenario (8,285 disks for
# 150 s simulated, over an hour a run on this machine) is not re-run here: docs/validation.md
# keeps the scorecard `make validation-full-scale` last wrote (dated in its section).
validation: $(STAMP)
	$(BIN)/silo validate --all --exclude full-scale-concentric --repeats 2 --out out/validation \
		--docs docs/validation.md

# the full-scale scenario on its own (about 1.5 hours on 2 cores, its two runs in parallel),
# then the combined scorecard again (the other scenarios' runs are reused)
validation-full-scale: $(STAMP)
	$(BIN)/silo validate full-scale-concentric --repeats 2 --out out/validation/full-scale-concentric
	$(MAKE) validation

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_dem.py --out docs/performance_table.md
	$(BIN)/python benchmarks/bench_analysis.py --out docs/performance_analysis.md

clean:
	rm -rf $(VENV) out .pytest_cache
