# The verbs people expect. Everything runs from a project-local virtualenv (.venv),
# made on first use from pyproject.toml.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run serve test test-quick lint format migrate revision validate bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

run serve: install
	$(BIN)/camcal serve

# Tests run in parallel, one pytest-xdist worker a core; worksteal lets an idle worker take
# queued tests from a busy one, so a few long tests do not end up behind each other.
# Override with e.g. `make test PARALLEL="-n 4"`, or `PARALLEL=` to run serially.
PARALLEL ?= -n 2 --dist worksteal
QUICK := not slow and not browser and not postgres

# Everything (what CI runs). Tests marked `alone` disturb what other tests use (they
# restart the PostgreSQL server), so they run after the others, by themselves.
test: install
	$(BIN)/pytest $(PARALLEL) -m "not alone"
	$(BIN)/pytest -m alone

# The inner loop: everything except the slow, browser and PostgreSQL tests.
test-quick: install
	$(BIN)/pytest -q $(PARALLEL) -m "$(QUICK)"

lint: install
	$(BIN)/ruff check app tests bench migrations
	$(BIN)/ruff format --check app tests bench migrations
	$(BIN)/mypy app

format: install
	$(BIN)/ruff format app tests bench migrations
	$(BIN)/ruff check --fix app tests bench migrations

migrate: install
	$(BIN)/camcal migrate

validate: install
	$(BIN)/camcal validate

bench: install
	$(BIN)/python -m bench

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
