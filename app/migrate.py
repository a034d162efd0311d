"""Running the Alembic migrations from code (the CLI, the server's start, the tests)."""

from __future__ import annotations

from alembic import command
from alembic.config import Config

from app.resources import MIGRATIONS_DIR


def alembic_config(database_url: str) -> Config:
    # Built here rather than read from alembic.ini, which is the developers' file for
    # `alembic revision` in a checkout and is not installed with the package.
    config = Config()
    config.set_main_option("script_location", str(MIGRATIONS_DIR))
    config.set_main_option("path_separator", "os")
    config.attributes["database_url"] = database_url
    return config


def upgrade(database_url: str, revision: str = "heads") -> None:
    command.upgrade(alembic_config(database_url), revision)


def downgrade(database_url: str, revision: str) -> None:
    command.downgrade(alembic_config(database_url), revision)
