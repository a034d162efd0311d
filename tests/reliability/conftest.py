"""A real camcal server process (uvicorn, two workers) on a test database."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest

from bench.seed import seed_lab
from tests.api.conftest import _password_hash
from tests.conftest import DatabaseUnderTest


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@dataclass
class LiveServer:
    url: str
    database_url: str
    log: Path
    token: str
    camera_id: int
    instrument_id: int
    specification_id: int
    process: subprocess.Popen[bytes] | None = None
    port: int = 0
    workers: int = 2
    env: dict[str, str] = field(default_factory=dict)

    def start(self) -> None:
        command = [
            sys.executable,
            "-m",
            "uvicorn",
            "app.main:create_app",
            "--factory",
            "--host",
            "127.0.0.1",
            "--port",
            str(self.port),
            "--workers",
            str(self.workers),
            "--log-level",
            "warning",
        ]
        with self.log.open("ab") as log:
            self.process = subprocess.Popen(
                command,
                env=self.env,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            try:
                if httpx.get(f"{self.url}/health", timeout=1).status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        raise RuntimeError(f"the server did not start: {self.log.read_text()[-2000:]}")

    def kill(self, sig: int = signal.SIGKILL) -> None:
        if self.process is not None and self.process.poll() is None:
            os.killpg(self.process.pid, sig)
            self.process.wait(timeout=30)
        self.process = None

    def headers(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.token}"}


@pytest.fixture
def live_server(database: DatabaseUnderTest, tmp_path: Path) -> Iterator[LiveServer]:
    seeded = seed_lab(database.url, _password_hash())
    port = free_port()
    server = LiveServer(
        url=f"http://127.0.0.1:{port}",
        database_url=database.url,
        log=tmp_path / "server.log",
        token=seeded.token,
        camera_id=seeded.camera_id,
        instrument_id=seeded.instrument_id,
        specification_id=seeded.specification_id,
        port=port,
        env={**os.environ, "CAMCAL_DATABASE_URL": database.url},
    )
    server.start()
    try:
        yield server
    finally:
        server.kill(signal.SIGTERM)
