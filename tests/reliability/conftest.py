"""A real camcal server process (uvicorn, two workers) on a test database, with the records
a load test needs (bench/seed.py) and a technician's token."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from bench.live_server import ServerProcess
from bench.seed import Seeded, seed_lab
from tests.api.conftest import _password_hash
from tests.conftest import DatabaseUnderTest


@dataclass(kw_only=True)
class LiveServer(ServerProcess):
    """The server, the database it serves and the seeded records in it."""

    database_url: str
    seeded: Seeded

    @property
    def token(self) -> str:
        return self.seeded.token

    @property
    def camera_id(self) -> int:
        return self.seeded.camera_id

    @property
    def instrument_id(self) -> int:
        return self.seeded.instrument_id

    @property
    def specification_id(self) -> int:
        return self.seeded.specification_id

    def headers(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.token}"}


@pytest.fixture
def live_server(database: DatabaseUnderTest, tmp_path: Path) -> Iterator[LiveServer]:
    server = LiveServer(
        {"CAMCAL_DATABASE_URL": database.url},
        tmp_path / "server.log",
        database_url=database.url,
        seeded=seed_lab(database.url, _password_hash()),
    )
    with server:
        yield server
