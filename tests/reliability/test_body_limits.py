"""Oversized and anonymous bodies against a real server process (uvicorn, one worker), over
raw sockets so that what the server reads is what the test sends: a body over the limit
by its Content-Length, or sent without a credential to a route that needs one, is
answered before a byte of it is sent; a chunked body is stopped at the limit; an upload
route takes more than a JSON route; and a burst of anonymous 50 MB bodies leaves the
server's memory flat. On SQLite and PostgreSQL."""

from __future__ import annotations

import json
import select
import socket
from collections.abc import Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest

from bench.live_server import ServerProcess
from bench.seed import seed_lab
from tests.api.conftest import _password_hash
from tests.conftest import DatabaseUnderTest

pytestmark = pytest.mark.slow

MiB = 1024 * 1024
# What the client may have handed to the kernel before it sees the answer: loopback
# sockets' send and receive buffers grow to several MiB each under load. Far below the
# 50 and 200 MB sent, so a server that read the whole body still fails these tests.
IN_FLIGHT = 12 * MiB
JSON_LIMIT = MiB  # CAMCAL_MAX_BODY_BYTES's default


@dataclass
class Answer:
    status: int
    headers: dict[str, str]
    body: bytes
    sent_body_bytes: int


@dataclass
class Served:
    server: ServerProcess
    token: str

    def rss_bytes(self) -> int:
        assert self.server.process is not None
        status = Path(f"/proc/{self.server.process.pid}/status").read_text()
        line = next(x for x in status.splitlines() if x.startswith("VmRSS:"))
        return int(line.split()[1]) * 1024

    def raw(
        self, method: str, path: str, headers: dict[str, str], body: Iterable[bytes] = ()
    ) -> Answer:
        """Send the head, then the body piece by piece only while the server has not
        answered; return its answer and how much of the body it was sent."""
        head = f"{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n"
        head += "".join(f"{name}: {value}\r\n" for name, value in headers.items()) + "\r\n"
        sent = 0
        with socket.create_connection(("127.0.0.1", self.server.port), timeout=30) as sock:
            sock.sendall(head.encode())
            for piece in body:
                readable, _, _ = select.select([sock], [], [], 0)
                if readable:
                    break
                try:
                    sock.sendall(piece)
                except (BrokenPipeError, ConnectionResetError):
                    break
                sent += len(piece)
            return self._answer(sock, sent)

    @staticmethod
    def _answer(sock: socket.socket, sent: int) -> Answer:
        data = b""
        while b"\r\n\r\n" not in data or not _complete(data):
            try:
                chunk = sock.recv(65536)
            except ConnectionResetError:
                break
            if not chunk:
                break
            data += chunk
        head, _, rest = data.partition(b"\r\n\r\n")
        lines = head.decode("latin-1").split("\r\n")
        headers = {k.lower(): v.strip() for k, _, v in (x.partition(":") for x in lines[1:])}
        return Answer(int(lines[0].split()[1]), headers, rest, sent)


def _complete(data: bytes) -> bool:
    head, _, rest = data.partition(b"\r\n\r\n")
    for line in head.decode("latin-1").split("\r\n"):
        if line.lower().startswith("content-length:"):
            return len(rest) >= int(line.split(":")[1])
    return False


def _pieces(total: int, size: int = 64 * 1024) -> Iterator[bytes]:
    while total > 0:
        yield b" " * min(size, total)
        total -= size


def _chunked(total: int, size: int = 64 * 1024) -> Iterator[bytes]:
    for piece in _pieces(total, size):
        yield f"{len(piece):x}\r\n".encode() + piece + b"\r\n"
    yield b"0\r\n\r\n"


@pytest.fixture
def served(database: DatabaseUnderTest, tmp_path: Path) -> Iterator[Served]:
    seeded = seed_lab(database.url, _password_hash())
    server = ServerProcess(
        {"CAMCAL_DATABASE_URL": database.url}, tmp_path / "server.log", workers=1
    )
    with server:
        yield Served(server, seeded.token)


def _problem(answer: Answer, status: int) -> dict[str, object]:
    assert answer.status == status, (answer.status, answer.body[:300])
    assert answer.headers["content-type"].startswith("application/problem+json")
    body: dict[str, object] = json.loads(answer.body)
    return body


def test_a_body_over_the_limit_is_refused_before_it_is_sent(served: Served) -> None:
    bearer = {"Authorization": f"Bearer {served.token}", "Content-Type": "application/json"}
    answer = served.raw(
        "POST",
        "/api/v1/customers",
        {**bearer, "Content-Length": str(200 * MiB)},
        _pieces(200 * MiB),
    )
    body = _problem(answer, 413)
    assert str(JSON_LIMIT) in str(body["detail"])
    assert answer.sent_body_bytes < IN_FLIGHT  # the socket buffers, not the 200 MB


def test_an_anonymous_body_is_refused_before_it_is_read(served: Served) -> None:
    plain = {"Content-Type": "application/json"}
    small = served.raw("POST", "/api/v1/customers", {**plain, "Content-Length": "500000"})
    assert small.sent_body_bytes == 0
    _problem(small, 401)  # answered with the body still unsent: the credential came first
    chunked = served.raw(
        "POST", "/api/v1/cameras", {**plain, "Transfer-Encoding": "chunked"}, _chunked(50 * MiB)
    )
    _problem(chunked, 401)
    assert chunked.sent_body_bytes < IN_FLIGHT


def test_a_chunked_body_is_stopped_at_the_limit(served: Served) -> None:
    bearer = {"Authorization": f"Bearer {served.token}", "Content-Type": "application/json"}
    answer = served.raw(
        "POST", "/api/v1/customers", {**bearer, "Transfer-Encoding": "chunked"}, _chunked(50 * MiB)
    )
    _problem(answer, 413)
    assert answer.sent_body_bytes < JSON_LIMIT + IN_FLIGHT


def test_upload_routes_take_more_than_json_routes(served: Served) -> None:
    file = b"%PDF-1.7\n" + b"0" * (3 * MiB)
    verify = httpx.post(
        f"{served.server.url}/api/v1/verify/CAMCAL-2026-0001",
        files={"file": ("c.pdf", file, "application/pdf")},
        timeout=30,
    )
    assert verify.status_code == 200, verify.text
    assert verify.json()["found"] is False
    too_big = served.raw(
        "POST",
        "/api/v1/verify/CAMCAL-2026-0001",
        {"Content-Type": "multipart/form-data; boundary=x", "Content-Length": str(30 * MiB)},
    )
    _problem(too_big, 413)


def test_a_burst_of_anonymous_50_mb_bodies_leaves_memory_flat(served: Served) -> None:
    before = served.rss_bytes()
    requests = [
        ("/api/v1/customers", {"Content-Length": str(50 * MiB)}, _pieces(50 * MiB)),
        ("/api/v1/sessions", {"Content-Length": str(50 * MiB)}, _pieces(50 * MiB)),
        ("/api/v1/cameras", {"Transfer-Encoding": "chunked"}, _chunked(50 * MiB)),
        ("/api/v1/reductions/fiducial", {"Content-Length": str(50 * MiB)}, _pieces(50 * MiB)),
    ]
    with ThreadPoolExecutor(len(requests)) as pool:
        answers = list(
            pool.map(
                lambda r: served.raw(
                    "POST", r[0], {"Content-Type": "application/json", **r[1]}, r[2]
                ),
                requests,
            )
        )
    assert [a.status for a in answers] == [413, 413, 401, 413]
    growth = served.rss_bytes() - before
    assert growth < 20 * MiB, f"RSS grew by {growth / MiB:.1f} MiB"
    assert httpx.get(f"{served.server.url}/health", timeout=10).status_code == 200
