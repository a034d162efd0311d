# The checks of `make lint`, before every commit: `.venv/bin/pre-commit install` once
# (after `make install`). Local hooks call the project's own ruff and mypy from .venv, so
# the versions are those pyproject.toml installs and nothing is downloaded. Like
# `make lint`, each hook checks the whole of its directories, not only the staged files.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check app tests bench migrations
        language: system
        pass_filenames: false
        files: ^(app|tests|bench|migrations)/.*\.pyi?$|^pyproject\.toml$
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check app tests bench migrations
        language: system
        pass_filenames: false
        files: ^(app|tests|bench|migrations)/.*\.pyi?$|^pyproject\.toml$
      - id: mypy
        name: mypy (strict, app/)
        entry: .venv/bin/mypy app
        language: system
        pass_filenames: false
        files: ^app/.*\.pyi?$|^pyproject\.toml$
