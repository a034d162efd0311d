"""Starting and stopping a real camcal server for the packaging tests, and reading what
it serves."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[2]
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
# A bound for a hung server, not a speed check: on a busy two-core CI machine a cold
# start (imports, migrations, two workers) has taken well over a minute.
STARTUP_S = 240.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def wait_until_up(url: str, process: subprocess.Popen[bytes] | None = None) -> None:
    deadline = time.monotonic() + STARTUP_S
    while time.monotonic() < deadline:
        if process is not None and process.poll() is not None:
            raise AssertionError(f"the server exited with {process.returncode}")
        try:
            if httpx.get(url + "/health", timeout=2).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    raise AssertionError(f"{url} did not answer /health within {STARTUP_S:g} s")


def clean_environment(**settings: str) -> dict[str, str]:
    """The environment without the test run's own camcal settings or Python paths, plus
    ``settings``."""
    kept = {
        key: value
        for key, value in os.environ.items()
        if not key.startswith(("CAMCAL_", "PYTHON", "VIRTUAL_ENV", "FORWARDED_ALLOW_IPS"))
    }
    return {**kept, **settings}


@contextmanager
def running(
    command: Sequence[str], *, cwd: Path, env: dict[str, str], log: Path, url: str
) -> Iterator[subprocess.Popen[bytes]]:
    """``command`` (a camcal server answering at ``url``) running until the block ends."""
    with log.open("wb") as out:
        process = subprocess.Popen(command, cwd=cwd, env=env, stdout=out, stderr=subprocess.STDOUT)
        try:
            try:
                wait_until_up(url, process)
            except AssertionError as error:
                raise AssertionError(f"{error}; its log:\n{log.read_text()}") from None
            yield process
        finally:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def assert_serves_the_login_page(url: str) -> None:
    """/login, the stylesheet and the scripts it links, as a browser would fetch them."""
    login = httpx.get(url + "/login", timeout=10)
    assert login.status_code == 200, login.text
    assert "Sign in" in login.text
    assert 'href="/static/css/camcal.css"' in login.text
    css = httpx.get(url + "/static/css/camcal.css", timeout=10)
    assert css.status_code == 200
    assert css.headers["content-type"].startswith("text/css")
    assert css.content == (ROOT / "static" / "css" / "camcal.css").read_bytes()
    htmx = httpx.get(url + "/static/js/htmx-2.0.11.min.js", timeout=10)
    assert htmx.status_code == 200
    assert "javascript" in htmx.headers["content-type"]
    assert htmx.content == (ROOT / "static" / "js" / "htmx-2.0.11.min.js").read_bytes()
