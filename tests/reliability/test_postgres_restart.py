"""PostgreSQL restarted under load: the service answers writes again without being
restarted itself, refuses cleanly while the database is away (503, or a dropped
connection), and loses no acknowledged write. How long the recovery takes is printed,
not asserted: a test on a shared machine cannot hold a service to a speed.

It restarts the local PostgreSQL cluster, so it runs only in CI or when
CAMCAL_TEST_RESTART_POSTGRES=1 says this machine's server may be restarted.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import threading
import time
from pathlib import Path

import httpx
import pytest
from sqlalchemy import select

from app.customers.models import Customer
from app.db import Database
from tests.conftest import IN_CI
from tests.reliability.conftest import LiveServer

ALLOWED = IN_CI or os.environ.get("CAMCAL_TEST_RESTART_POSTGRES") == "1"


def _restart_postgres() -> None:
    version = sorted(p.name for p in Path("/etc/postgresql").iterdir())[0]
    subprocess.run(
        [
            shutil.which("pg_ctlcluster") or "pg_ctlcluster",
            "--skip-systemctl-redirect",
            version,
            "main",
            "restart",
            "-m",
            "fast",
        ],
        check=True,
        capture_output=True,
        timeout=120,
    )


@pytest.mark.postgres
@pytest.mark.alone
@pytest.mark.skipif(not ALLOWED, reason="restarts the PostgreSQL server: CI only")
@pytest.mark.parametrize("database", ["postgres"], indirect=True)
def test_service_recovers_from_a_database_restart(live_server: LiveServer) -> None:
    acknowledged: list[str] = []
    failures: list[int] = []
    stop = threading.Event()

    def writer(n: int) -> None:
        with httpx.Client(
            base_url=live_server.url, headers=live_server.headers(), timeout=10
        ) as client:
            i = 0
            while not stop.is_set():
                name = f"writer {n} customer {i}"
                try:
                    response = client.post("/api/v1/customers", json={"name": name})
                except httpx.TransportError:
                    failures.append(-1)
                    continue
                if response.status_code == 201:
                    acknowledged.append(name)
                    i += 1
                else:
                    failures.append(response.status_code)
                    time.sleep(0.05)

    assert live_server.process is not None
    server_pid = live_server.process.pid
    threads = [threading.Thread(target=writer, args=(n,)) for n in range(4)]
    for thread in threads:
        thread.start()
    try:
        time.sleep(1.0)
        before = len(acknowledged)
        assert before > 0
        _restart_postgres()
        restarted_at = time.monotonic()
        recovered_after = None
        # A guard against a service that never recovers, not a speed target.
        while time.monotonic() - restarted_at < 60:
            count = len(acknowledged)
            time.sleep(0.1)
            if len(acknowledged) > count:
                recovered_after = time.monotonic() - restarted_at
                break
        time.sleep(0.5)
    finally:
        stop.set()
        for thread in threads:
            thread.join()

    assert recovered_after is not None, "no write succeeded after the restart"
    print(f"answered again {recovered_after:.2f} s after the restart")
    # The server started before the restart answered: nothing restarted it.
    assert live_server.process is not None and live_server.process.pid == server_pid
    assert live_server.process.poll() is None
    assert all(code == 503 or code == -1 for code in failures), set(failures)
    database = Database(live_server.database_url)
    with database.transaction(write=False) as db:
        stored = set(db.scalars(select(Customer.name)))
    database.dispose()
    missing = [name for name in acknowledged if name not in stored]
    assert not missing, f"{len(missing)} acknowledged writes were lost"
