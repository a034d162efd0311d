"""A flight import through the real server, end to end (upload, parse, check, reduce,
store), while another user writes: the import's time, the server's memory above idle,
and the other writer's wait against its own wait with no import, in the same run; then
the stored flight reduced again (``POST /api/v1/horizon-flights/{id}/reductions``, a
job polled until it ends) while the other user writes.

The file is 2 cameras × 2 points an exposure, about 100 bytes a row: 10⁶ exposures make
a file of about 100 MB.
"""

from __future__ import annotations

import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from sqlalchemy import create_engine, text

from bench.harness import Row, Server
from bench.horizon_benchmark import CAMERAS, make_flight
from bench.seed import Seeded

GOAL_S = 30.0
GOAL_MEMORY_MIB = 300.0
GOAL_WAIT_MS = 250.0
GOAL_REDUCE_S = 10.0
# How long the other writer runs alone, for its baseline.
BASELINE_S = 5.0


def write_flight_file(n: int, directory: Path) -> Path:
    """The flight of bench.horizon_benchmark as a flight file."""
    batch = make_flight(n)
    columns = [np.arange(1, n + 1), batch.altitude_m / 0.3048]
    header = ["frame", "altitude_ft"]
    for camera in CAMERAS:
        points = batch.points_mm[camera.label]
        for k in range(points.shape[1]):
            header += [f"{camera.label}.x{k + 1}_mm", f"{camera.label}.y{k + 1}_mm"]
            columns += [points[:, k, 0], points[:, k, 1]]
    path = directory / f"flight-{n}.csv"
    fmt = ",".join(["F%07d", "%.1f"] + ["%.4f", "%.6f"] * (len(columns) // 2 - 1))
    np.savetxt(path, np.column_stack(columns), fmt=fmt, header=",".join(header), comments="")
    return path


def register(client: httpx.Client, camera_id: int) -> None:
    for camera in CAMERAS:
        response = client.post(
            f"/api/v1/cameras/{camera_id}/horizon-cameras",
            json={
                "label": camera.label,
                "focal_length_mm": camera.focal_length_mm,
                "mount_deg": {
                    "azimuth": camera.azimuth_deg,
                    "elevation": camera.elevation_deg,
                    "roll": camera.roll_deg,
                },
            },
        )
        assert response.status_code == 201, response.text


def database_bytes(url: str) -> int:
    """The database's size on disk (SQLite: the file and its write-ahead log)."""
    if url.startswith("sqlite"):
        path = Path(url.split("///", 1)[1])
        return sum(p.stat().st_size for p in (path, Path(f"{path}-wal")) if p.exists())
    engine = create_engine(url)
    try:
        with engine.connect() as connection:
            return int(connection.scalar(text("SELECT pg_database_size(current_database())")))
    finally:
        engine.dispose()


def _group(pgid: int) -> list[int]:
    """The server's processes (uvicorn's supervisor and its workers)."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid:
            pids.append(int(stat.parent.name))
    return pids


def _memory_kib(pid: int, field: str) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    return 0


class _Writer:
    """Another user writing (a new customer, one request after the other), each
    request's time noted."""

    def __init__(self, server: Server, token: str) -> None:
        self.client = httpx.Client(
            base_url=server.url, headers={"Authorization": f"Bearer {token}"}, timeout=120
        )
        self.waits_ms: list[float] = []
        self.errors = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        k = 0
        while not self._stop.is_set():
            k += 1
            started = time.perf_counter()
            name = f"bench {id(self)} {k}"
            response = self.client.post("/api/v1/customers", json={"name": name})
            self.waits_ms.append((time.perf_counter() - started) * 1e3)
            self.errors += response.status_code != 201
            # A person's pace, not a flood: a write every 50 ms.
            self._stop.wait(0.05)

    def __enter__(self) -> _Writer:
        self._thread.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.client.close()

    def p99(self) -> float:
        return float(np.percentile(self.waits_ms, 99)) if self.waits_ms else float("nan")


def import_flight(server: Server, seeded: Seeded, n: int, backend: str) -> list[Row]:
    headers = {"Authorization": f"Bearer {seeded.token}"}
    client = httpx.Client(base_url=server.url, headers=headers, timeout=600)
    register(client, seeded.camera_id)
    with tempfile.TemporaryDirectory(prefix="camcal-bench-flight-") as tmp:
        path = write_flight_file(n, Path(tmp))
        size_mb = path.stat().st_size / 1e6
        with _Writer(server, seeded.token) as alone:
            time.sleep(BASELINE_S)
        assert server.process.process is not None
        size_before = database_bytes(server.database_url)
        pids = _group(server.process.process.pid)
        idle = {pid: _memory_kib(pid, "VmRSS") for pid in pids}
        with _Writer(server, seeded.token) as writer:
            started = time.perf_counter()
            with path.open("rb") as source:
                response = client.post(
                    f"/api/v1/cameras/{seeded.camera_id}/horizon-flights",
                    files={"file": (path.name, source, "text/csv")},
                    data={"flown_on": "2026-05-01", "label": f"bench {n}"},
                )
            assert response.status_code == 202, response.text
            job = wait(client, response.headers["location"])
            import_s = time.perf_counter() - started
        peak_mib = max(
            (_memory_kib(pid, "VmHWM") - idle[pid]) / 1024 for pid in pids if pid in idle
        )
    ok = job["status"] == "succeeded"
    per_exposure = (database_bytes(server.database_url) - size_before) / n
    rows = [
        Row(
            f"flight import on {backend}, {n:,} exposures × 2 cameras ({size_mb:.0f} MB), "
            "end to end",
            f"{import_s:.1f} s ({job['status']})",
            f"goal {GOAL_S:.0f} s",
            import_s / GOAL_S,
            f"≤ {GOAL_S:.0f} s, whole",
            ok and import_s <= GOAL_S,
        ),
        Row(
            f"flight import on {backend}: server memory above idle",
            f"{peak_mib:.0f} MiB (peak of the busiest process)",
            f"goal {GOAL_MEMORY_MIB:.0f} MiB",
            peak_mib / GOAL_MEMORY_MIB,
            f"≤ {GOAL_MEMORY_MIB:.0f} MiB",
            peak_mib <= GOAL_MEMORY_MIB,
        ),
        Row(
            f"flight import on {backend}: another user's writes meanwhile, p99",
            f"{writer.p99():.0f} ms ({len(writer.waits_ms)} writes, {writer.errors} errors)",
            f"{alone.p99():.0f} ms with no import",
            writer.p99() / max(alone.p99(), 1e-9),
            f"p99 ≤ {GOAL_WAIT_MS:.0f} ms",
            writer.p99() <= GOAL_WAIT_MS and writer.errors == 0,
        ),
    ]
    rows.append(
        Row(
            f"flight import on {backend}: database size an exposure (2 cameras × 2 points, "
            "its result and each camera's)",
            f"{per_exposure:.0f} bytes",
            f"{size_mb * 1e6 / n:.0f} bytes of CSV",
            per_exposure / (size_mb * 1e6 / n),
            "reported",
            True,
        )
    )
    if ok:
        rows += _reduce_again(server, seeded, client, job["flight_id"], n, backend)
    client.close()
    return rows


def wait(client: httpx.Client, location: str) -> dict[str, Any]:
    while True:
        job: dict[str, Any] = client.get(location).json()
        if job["status"] not in ("queued", "running"):
            return job
        time.sleep(0.2)


def _reduce_again(
    server: Server, seeded: Seeded, client: httpx.Client, flight_id: int, n: int, backend: str
) -> list[Row]:
    """The stored flight reduced again (a job: 202, then polled until it ends), while
    another user writes."""
    with _Writer(server, seeded.token) as writer:
        started = time.perf_counter()
        response = client.post(
            f"/api/v1/horizon-flights/{flight_id}/reductions", json={"reason": "benchmark"}
        )
        assert response.status_code == 202, response.text
        job = wait(client, response.headers["location"])
        took = time.perf_counter() - started
    ok = job["status"] == "succeeded"
    return [
        Row(
            f"re-reduction of a stored flight on {backend}, {n:,} exposures, end to end",
            f"{took:.1f} s ({job['status']}, set {job['set']})",
            f"goal {GOAL_REDUCE_S:.0f} s",
            took / GOAL_REDUCE_S,
            f"≤ {GOAL_REDUCE_S:.0f} s, whole",
            ok and took <= GOAL_REDUCE_S,
        ),
        Row(
            f"re-reduction on {backend}: another user's writes meanwhile, p99",
            f"{writer.p99():.0f} ms ({len(writer.waits_ms)} writes, {writer.errors} errors)",
            f"goal {GOAL_WAIT_MS:.0f} ms",
            writer.p99() / GOAL_WAIT_MS,
            f"p99 ≤ {GOAL_WAIT_MS:.0f} ms",
            writer.p99() <= GOAL_WAIT_MS and writer.errors == 0,
        ),
    ]
