"""`camcal serve` believes X-Forwarded-For only from the proxies it is told to trust
(--forwarded-allow-ips, default CAMCAL_TRUSTED_PROXIES, default none). The address camcal
sees is read back from what it stored for a failed sign-in, the record its per-address
throttle counts."""

from __future__ import annotations

import re
import sqlite3
import subprocess
import sys
from pathlib import Path

import httpx
import pytest

from tests.packaging.serving import ROOT, clean_environment, free_port, running

FORGED = "203.0.113.7"


def _seen_address(tmp_path: Path, *options: str, **settings: str) -> str:
    """The client address camcal records for one failed sign-in from 127.0.0.1 that
    claims, in X-Forwarded-For, to come from FORGED."""
    database = tmp_path / "camcal.db"
    env = clean_environment(CAMCAL_DATABASE_URL=f"sqlite:///{database}", **settings)
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    command = [sys.executable, "-m", "app.cli", "serve", "--port", str(port), *options]
    log = tmp_path / "server.log"
    with (
        running(command, cwd=ROOT, env=env, log=log, url=url),
        httpx.Client(base_url=url, timeout=10) as client,
    ):
        form = client.get("/login")
        match = re.search(r'name="csrf_token" value="([^"]+)"', form.text)
        assert match, form.text
        answer = client.post(
            "/login",
            data={"email": "nobody@lab.test", "password": "wrong", "csrf_token": match[1]},
            headers={"X-Forwarded-For": FORGED, "X-Forwarded-Proto": "https"},
        )
        assert answer.status_code == 401, answer.text
    with sqlite3.connect(database) as connection:
        (address,) = connection.execute("SELECT address FROM login_attempt").fetchone()
    return str(address)


def test_a_forged_forwarded_for_from_an_untrusted_peer_is_ignored(tmp_path: Path) -> None:
    assert _seen_address(tmp_path) == "127.0.0.1"


def test_a_proxy_not_named_is_not_believed(tmp_path: Path) -> None:
    assert _seen_address(tmp_path, CAMCAL_TRUSTED_PROXIES="10.1.2.3") == "127.0.0.1"


def test_the_named_proxy_is_believed_from_the_setting(tmp_path: Path) -> None:
    assert _seen_address(tmp_path, CAMCAL_TRUSTED_PROXIES="10.1.2.3, 127.0.0.1") == FORGED


def test_the_option_overrides_the_setting(tmp_path: Path) -> None:
    seen = _seen_address(
        tmp_path, "--forwarded-allow-ips", "127.0.0.0/8", CAMCAL_TRUSTED_PROXIES="10.1.2.3"
    )
    assert seen == FORGED


@pytest.mark.parametrize("value", ["10.0.0.1;10.0.0.2", "*", "proxy.lab"])
def test_a_proxy_list_that_is_not_addresses_is_refused(value: str, tmp_path: Path) -> None:
    env = clean_environment(CAMCAL_DATABASE_URL=f"sqlite:///{tmp_path / 'camcal.db'}")
    done = subprocess.run(
        [sys.executable, "-m", "app.cli", "serve", "--forwarded-allow-ips", value],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2
    assert "is not an IP address or network" in done.stderr
