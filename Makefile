# Two commands do all set-up on a fresh machine:
#   make run   - create .venv, install the project, run the main job on the default scenario
#                (thesis-near-w870: the calibrated hexagons, 12 d outlet, at the thesis's
#                regime number, docs/thesis_question.md):
#                two fills simulated on Dask, the synthetic experiments analysed by every
#                method and scored against the truth; the scorecard is out/default/scorecard.md
#   make test  - create .venv, install the project with its test extra, run the test suite
#   make lint  - ruff (lint and format check) and the import contracts (lint-imports)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test lint format docs test-slow bench validation validation-full-scale coverage docs-check calibrate beverloo clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/silo validate --repeats 2 --out out/default

# the scorecard of the shipped scenarios, docs/validation.md, 3 repeats each (finished runs in
# out/validation/*/runs are reused). The full-height model-silo scenarios take 20-25 min a
# run on one core (about 2 hours for the three on 2 cores); the full-scale scenario (8,285
# disks for 150 s simulated, over an hour a run) is not re-run here: docs/validation.md keeps
# the scorecard `make validation-full-scale` last wrote (dated in its section).
validation: $(STAMP)
	$(BIN)/silo validate --all --exclude full-scale-concentric --repeats 3 --out out/validation \
		--docs docs/validation.md
	$(BIN)/silo coverage out/validation $(wildcard $(LEDGER_DIRS)) --docs docs/validation.md

# the opt-in validations whose intervals the coverage ledger adds when they exist (`silo
# validate --posterior` / `--fan-bootstrap 100` / `--timing-sd S --lost F` into these)
LEDGER_DIRS := out/post out/fanboot out/measured out/mm
coverage: $(STAMP)
	$(BIN)/silo coverage $(wildcard out/validation $(LEDGER_DIRS)) --docs docs/validation.md

# does docs/validation.md still say what this code gives? The quick scenarios (3-4 min a run
# on one core; runs in out/validation/*/runs reused) validated again and each one's section
# and table rows compared with the file, nothing written (`silo validate NAME --docs FILE
# --check`): exit 1 if any differs, its lines printed
CHECK_SCENARIOS := tiny tall-silo model-silo-shallow mass-flow-hopper
docs-check: $(STAMP)
	@fail=0; for s in $(CHECK_SCENARIOS); do \
		$(BIN)/silo validate $$s --repeats 3 --out out/validation/$$s --docs docs/validation.md \
			--check --quiet || fail=1; \
	done; exit $$fail

# the full-scale scenario on its own, as docs/validation.md's section of it was made: one run
# (72 min of simulation here) with the posterior, no adaptive template (each would be another
# hour); its section, headline and regime-map rows replaced in place, then the ledger again
validation-full-scale: $(STAMP)
	$(BIN)/silo validate full-scale-concentric --repeats 1 --no-adaptive --posterior \
		--out out/validation/full-scale-concentric --docs docs/validation.md
	$(BIN)/silo coverage $(wildcard out/validation $(LEDGER_DIRS)) --docs docs/validation.md

# the model silo's material calibrated to the thesis's funnel flow (docs/calibration.md):
# 12 proxy runs (2-4 min each) and 6 full-height runs (20-25 min each), about 1.5 hours on
# 2 cores; a rerun replays from out/calibrate/model-silo-funnel/runs
calibrate: $(STAMP)
	$(BIN)/silo calibrate scenarios/calibration/model-silo-funnel.toml \
		--out out/calibrate/model-silo-funnel

# the 2-D Beverloo law on the calibrated material: 5 outlet widths x 2 seeds (docs/beverloo.md)
beverloo: $(STAMP)
	$(BIN)/python benchmarks/bench_beverloo.py model-silo-concentric --out out/beverloo \
		--md docs/beverloo.md

# on every core (pytest-xdist); `make test PYTEST_WORKERS=0` runs it in one process
PYTEST_WORKERS ?= auto
test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(PYTEST_WORKERS)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports

format: $(STAMP)
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

# the HTML API reference (docs/api: autodoc + numpydoc) into out/docs_html; -W: a warning fails
docs: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,docs]'
	$(BIN)/python -m sphinx -b html -q -W --keep-going docs/api out/docs_html

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_scoring.py tiny model-silo-shallow --out docs/performance_scoring.md
	$(BIN)/python benchmarks/bench_dem.py --out docs/performance_table.md
	$(BIN)/python benchmarks/bench_analysis.py --out docs/performance_analysis.md
	$(BIN)/python benchmarks/bench_material.py disk-bed-concentric model-silo-concentric \
		--out docs/performance_material.md
	$(BIN)/python benchmarks/bench_compaction.py --iterations 10 40 80 160 --diameters 0.009

clean:
	rm -rf $(VENV) out .pytest_cache
