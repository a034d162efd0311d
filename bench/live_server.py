"""camcal served by uvicorn in a process of its own, as it is deployed: the one launcher for
the benchmarks and for the tests that need a real server (browser and reliability tests).

It lives under bench/ rather than tests/ because the tests already build on bench/ (the
seeded records of bench/seed.py) and bench/ must run without the test suite's fixtures:
so the dependency goes one way, tests → bench, never back.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import httpx

ROOT = Path(__file__).resolve().parent.parent
# On a two-core machine shared with a test run, two uvicorn workers importing the app can
# take well over ten seconds; a minute means "it will not start", not "it is slow".
STARTUP_S = 60.0
STOP_S = 30.0


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@dataclass
class ServerProcess:
    """uvicorn serving ``app`` (an app factory) with ``workers`` processes on a free port.

    ``env`` is added to this process's environment (``CAMCAL_DATABASE_URL`` at least).
    The server runs in a process group of its own, so a signal reaches uvicorn's
    supervisor and every worker alike; it can be killed and started again on the same
    port. Its output goes to ``log``.
    """

    env: Mapping[str, str]
    log: Path
    app: str = "app.main:create_app"
    workers: int = 2
    port: int = field(default_factory=free_port)
    process: subprocess.Popen[bytes] | None = field(default=None, init=False)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self) -> None:
        """Start the server and return once ``/health`` answers."""
        command = [
            sys.executable, "-m", "uvicorn", self.app, "--factory",
            "--host", "127.0.0.1", "--port", str(self.port), "--workers", str(self.workers),
            "--log-level", "warning", "--no-access-log",
        ]  # fmt: skip
        with self.log.open("ab") as log:
            self.process = subprocess.Popen(
                command,
                cwd=ROOT,
                env={**os.environ, **self.env},
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        deadline = time.monotonic() + STARTUP_S
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                break
            try:
                if httpx.get(f"{self.url}/health", timeout=1).status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        self.kill()
        tail = self.log.read_text(errors="replace")[-2000:]
        raise RuntimeError(f"the server did not start within {STARTUP_S:g} s:\n{tail}")

    def kill(self, sig: int = signal.SIGKILL) -> None:
        """Send ``sig`` to the whole server and wait for it to end, its port with it."""
        if self.process is not None and self.process.poll() is None:
            os.killpg(self.process.pid, sig)
            self.process.wait(timeout=STOP_S)
            self._wait_until_port_is_free()
        self.process = None

    def _wait_until_port_is_free(self) -> None:
        # The supervisor is reaped first; its workers, killed with it, may still hold the
        # listening socket a moment longer, and a restart on the same port would then fail
        # with "Address already in use".
        deadline = time.monotonic() + STOP_S
        while time.monotonic() < deadline:
            with socket.socket() as probe:
                probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                try:
                    probe.bind(("127.0.0.1", self.port))
                except OSError:
                    time.sleep(0.05)
                    continue
                return

    def stop(self) -> None:
        """Shut down as an operator would (SIGTERM), or kill a server that will not."""
        try:
            self.kill(signal.SIGTERM)
        except subprocess.TimeoutExpired:
            self.kill(signal.SIGKILL)

    def __enter__(self) -> ServerProcess:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.stop()
