"""A real camcal server process (uvicorn, two workers) on a test database."""

from __future__ import annotations

import datetime as dt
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

from app.auth.models import User
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.schemas import TokenCreate
from app.auth.service import create_token
from app.cameras.models import CameraBody
from app.db import Database
from app.instruments.models import Instrument
from app.specifications.models import Specification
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
            sys.executable, "-m", "uvicorn", "app.main:create_app", "--factory",
            "--host", "127.0.0.1", "--port", str(self.port), "--workers", str(self.workers),
            "--log-level", "warning",
        ]
        with self.log.open("ab") as log:
            self.process = subprocess.Popen(
                command, env=self.env, stdout=log, stderr=subprocess.STDOUT,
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


def seed(database_url: str) -> tuple[str, int, int, int]:
    """A technician with a token, a camera, a microscope; the seeded specification."""
    database = Database(database_url)
    today = dt.date.today()
    with database.transaction() as db:
        user = User(
            email="tech@lab.test", name="Tech", role=Role.TECHNICIAN.value,
            password_hash=_password_hash(), active=True,
        )
        db.add(user)
        camera = CameraBody(
            make="Wild", model="RC10", serial="RC10-LOAD", format_width_mm=230.0,
            format_height_mm=230.0, fiducial_layout="side", fiducial_distance_mm=226.0,
        )
        microscope = Instrument(
            kind="microscope", name="M-load", serial="M-load", certificate_number="C-1",
            calibrated_on=today - dt.timedelta(days=10), due_on=today + dt.timedelta(days=300),
            division_mm=0.0454, division_u_mm=0.00005, reading_u_div=0.05,
        )
        db.add_all([camera, microscope])
        db.flush()
        owner = Principal(user.id, user.email, user.name, Role.TECHNICIAN, "cli")
        _, raw = create_token(db, owner, TokenCreate(name="load"))
        spec_id = db.query(Specification.id).order_by(Specification.id).first()
        assert spec_id is not None
        ids = (camera.id, microscope.id, int(spec_id[0]))
    database.dispose()
    return raw, *ids


@pytest.fixture
def live_server(database: DatabaseUnderTest, tmp_path: Path) -> Iterator[LiveServer]:
    token, camera_id, instrument_id, specification_id = seed(database.url)
    port = free_port()
    server = LiveServer(
        url=f"http://127.0.0.1:{port}",
        database_url=database.url,
        log=tmp_path / "server.log",
        token=token,
        camera_id=camera_id,
        instrument_id=instrument_id,
        specification_id=specification_id,
        port=port,
        env={**os.environ, "CAMCAL_DATABASE_URL": database.url},
    )
    server.start()
    try:
        yield server
    finally:
        server.kill(signal.SIGTERM)
