# regard: the two commands of the README. Each creates .venv and installs what it needs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast lint typecheck unit bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
		{ echo "regard needs Python >= 3.11 (set PYTHON=...)"; exit 1; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e ".[rl,pepper,camera,study,speech,transport,console,dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/regard demo

# The whole suite (what .ci/run runs); pytest in parallel, one worker per core.
PYTEST_WORKERS ?= auto

test: lint typecheck unit

# The inner loop: lint, the import contracts and the tests not marked slow (under a minute).
test-fast: $(STAMP)
	$(BIN)/ruff check src tests bench
	$(BIN)/lint-imports
	$(BIN)/pytest -q -m "not slow" -n $(PYTEST_WORKERS)

lint: $(STAMP)
	$(BIN)/ruff check src tests bench
	$(BIN)/lint-imports
	$(BIN)/ruff format --check src tests bench

typecheck: $(STAMP)
	$(BIN)/mypy

unit: $(STAMP)
	$(BIN)/pytest -n $(PYTEST_WORKERS)

BENCHMARKS := dgei sim gcrl hmm attention animation runtime perception latency intents speech console transport remote_console

bench: $(STAMP)
	for b in $(BENCHMARKS); do $(BIN)/python -m bench.$$b || exit 1; done

clean:
	rm -rf $(VENV) .mypy_cache .pytest_cache .ruff_cache
