# The verbs people expect. Everything runs from a project-local virtualenv (.venv),
# made on first use from the lock file (requirements-dev.lock: every package pinned and
# hashed), with camcal itself installed editable on top.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
HOST ?= 127.0.0.1
PORT ?= 8000
# `make lock` resolves for every platform and Python camcal supports, not just this one.
LOCK_FLAGS := --universal --generate-hashes --python-version 3.11 --quiet

.PHONY: install run serve test test-fast lint format migrate validate bench lock wheel clean

$(STAMP): requirements-dev.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet --require-hashes -r requirements-dev.lock
	$(BIN)/pip install --quiet --no-deps -e .
	$(BIN)/pip check
	touch $(STAMP)

install: $(STAMP)

run serve: install
	$(BIN)/camcal serve --host $(HOST) --port $(PORT)

test: install
	$(BIN)/pytest

test-fast: install
	$(BIN)/pytest tests/reductions -q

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

# Re-resolve both lock files from pyproject.toml (newest versions in its ranges), then
# install the result. The runtime lock is constrained by the development one, so the two
# agree on every version they share.
lock: $(BIN)/uv
	$(BIN)/uv pip compile $(LOCK_FLAGS) --extra dev pyproject.toml -o requirements-dev.lock
	$(BIN)/uv pip compile $(LOCK_FLAGS) pyproject.toml -c requirements-dev.lock -o requirements.lock
	$(MAKE) install

# uv comes with the dev extra; a virtualenv made before it was there gets it here.
$(BIN)/uv:
	test -d $(VENV) || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet 'uv>=0.5'

wheel: install
	$(BIN)/pip wheel --no-deps --wheel-dir dist .

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache build dist
