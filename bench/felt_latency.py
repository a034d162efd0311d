"""Latency people feel while others work: 8 technicians go through the wizard (the new
session page, create, the set page, live previews as they type, a set saved, submit)
while a flight imports and a certificate is issued. Each kind of request's p99 is set
against the bare endpoint's p99, asked for meanwhile by one more client in the same run
on the same server, under the same load.
"""

from __future__ import annotations

import tempfile
import threading
import time
from collections import defaultdict
from pathlib import Path
from urllib.parse import urlencode

import httpx
import numpy as np

from bench import certificate_benchmark, import_benchmark
from bench.harness import Row, Server
from bench.seed import Seeded

TECHNICIANS = 8
PREVIEWS = 5
SET_BODY = {
    "orientation": "W",
    "unit": "div",
    "readings": {"N": 14.40, "W": 10.35, "S": 6.05, "E": 10.40},
}
PREVIEW = urlencode(
    {"kind": "measuring", "orientation": "W", "unit": "div", "mode": "single",
     "value_N": "14.40", "value_W": "10.35", "value_S": "6.05", "value_E": "10.40"}
)  # fmt: skip
GOAL_RATIO = 2.0
GOAL_PREVIEW_MEDIAN_MS = 15.0


class _Timings:
    def __init__(self) -> None:
        self.ms: dict[str, list[float]] = defaultdict(list)
        self.errors: dict[str, int] = defaultdict(int)
        self.lock = threading.Lock()

    def call(
        self, kind: str, client: httpx.Client, method: str, url: str, **kw: object
    ) -> httpx.Response:
        started = time.perf_counter()
        response = client.request(method, url, **kw)  # type: ignore[arg-type]
        took = (time.perf_counter() - started) * 1e3
        with self.lock:
            self.ms[kind].append(took)
            self.errors[kind] += response.status_code >= 400
        return response


def _technician(server: Server, seeded: Seeded, timings: _Timings, stop: threading.Event) -> None:
    headers = {"Authorization": f"Bearer {seeded.token}"}
    with httpx.Client(base_url=server.url, headers=headers, timeout=120) as client:
        while not stop.is_set():
            timings.call("page: new session", client, "GET", "/sessions/new")
            created = timings.call(
                "API: create a session", client, "POST", "/api/v1/sessions",
                json={"camera_id": seeded.camera_id, "method": "superposition",
                      "instrument_id": seeded.instrument_id,
                      "specification_id": seeded.specification_id},
            )  # fmt: skip
            if created.status_code >= 400:
                continue
            session = created.json()["id"]
            timings.call("page: new set", client, "GET", f"/sessions/{session}/sets/new")
            for _ in range(PREVIEWS):
                timings.call(
                    "page: live preview", client, "GET",
                    f"/sessions/{session}/sets/preview?{PREVIEW}",
                    headers={"HX-Request": "true"},
                )  # fmt: skip
            timings.call(
                "API: save a set", client, "POST", f"/api/v1/sessions/{session}/reading-sets",
                json=SET_BODY,
            )  # fmt: skip
            timings.call("API: submit", client, "POST", f"/api/v1/sessions/{session}/submit")


def _bare(server: Server, timings: _Timings, stop: threading.Event) -> None:
    with httpx.Client(base_url=server.url, timeout=120) as client:
        while not stop.is_set():
            timings.call("bare", client, "GET", "/bench/bare")


def felt_latency(server: Server, seeded: Seeded, exposures: int, seconds: float) -> list[Row]:
    """The wizard under load for ``seconds`` (at least as long as the import), on
    ``server``, which must be able to issue (a signing key)."""
    timings = _Timings()
    stop = threading.Event()
    headers = {"Authorization": f"Bearer {seeded.token}"}
    client = httpx.Client(base_url=server.url, headers=headers, timeout=600)
    import_benchmark.register(client, seeded.camera_id)
    with tempfile.TemporaryDirectory(prefix="camcal-bench-felt-") as tmp:
        path = import_benchmark.write_flight_file(exposures, Path(tmp))
        workers = [
            threading.Thread(target=_technician, args=(server, seeded, timings, stop))
            for _ in range(TECHNICIANS)
        ] + [threading.Thread(target=_bare, args=(server, timings, stop))]
        for worker in workers:
            worker.start()
        started = time.perf_counter()
        with path.open("rb") as source:
            response = client.post(
                f"/api/v1/cameras/{seeded.camera_id}/horizon-flights",
                files={"file": (path.name, source, "text/csv")},
                data={"flown_on": "2026-05-01", "label": "felt latency"},
            )
        response.raise_for_status()
        certificate_benchmark.issue_one(server, seeded)
        job = import_benchmark.wait(client, response.headers["location"])
        time.sleep(max(0.0, seconds - (time.perf_counter() - started)))
        stop.set()
        for worker in workers:
            worker.join()
    client.close()
    bare_p99 = float(np.percentile(timings.ms["bare"], 99))
    rows = []
    for kind in sorted(k for k in timings.ms if k != "bare"):
        p99 = float(np.percentile(timings.ms[kind], 99))
        median = float(np.median(timings.ms[kind]))
        ratio = p99 / bare_p99
        preview = kind == "page: live preview"
        met = ratio <= GOAL_RATIO and timings.errors[kind] == 0
        if preview:
            met = met and median <= GOAL_PREVIEW_MEDIAN_MS
        rows.append(
            Row(
                f"felt latency, {TECHNICIANS} technicians during an import ({job['status']}) "
                f"and an issue: {kind}, p99",
                f"{p99:.0f} ms (median {median:.1f} ms, {len(timings.ms[kind])} requests, "
                f"{timings.errors[kind]} errors)",
                f"{bare_p99:.0f} ms bare, same run",
                ratio,
                f"≤ {GOAL_RATIO:.0f}× bare"
                + (f", median ≤ {GOAL_PREVIEW_MEDIAN_MS:.0f} ms" if preview else ""),
                met,
            )
        )
    return rows
