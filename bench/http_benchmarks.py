"""HTTP benchmarks: the real server under wrk, each against the bare typed endpoint run on
the same server in the same run."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from urllib.parse import urlencode

import httpx

from app.auth.passwords import hash_password
from app.calculations.fiducial_schemas import PAPER_CONTROL_SET, PAPER_REQUEST
from bench.harness import LUA, Load, Row, Server, run_wrk
from bench.seed import Seeded, seed_lab

SECONDS = 8


def _body_file(body: object) -> Path:
    path = Path(tempfile.mkstemp(suffix=".json")[1])
    path.write_text(json.dumps(body))
    return path


def _best(loads: list[Load]) -> Load:
    # The quietest of the repeats: interference from the rest of the machine only ever
    # slows a run down, so the fastest is the best estimate of each side.
    return max(loads, key=lambda load: load.requests_per_s)


def _bare(server: Server, connections: int, threads: int) -> Load:
    return run_wrk(
        f"{server.url}/bench/bare", connections=connections, threads=threads, seconds=SECONDS
    )


def seed(database_url: str) -> Seeded:
    return seed_lab(database_url, hash_password("bench password, not secret"))


def fiducial_endpoint(server: Server, seeded: Seeded, rounds: int = 2) -> list[Row]:
    body = _body_file(PAPER_REQUEST)
    env = {"BENCH_BODY_FILE": str(body), "BENCH_TOKEN": seeded.token}
    bare, reduced = [], []
    for _ in range(rounds):
        bare.append(_bare(server, 32, 2))
        reduced.append(
            run_wrk(
                f"{server.url}/api/v1/reductions/fiducial",
                connections=32,
                threads=2,
                seconds=SECONDS,
                script=LUA / "post_json.lua",
                env=env,
            )
        )
    b, r = _best(bare), _best(reduced)
    throughput = r.requests_per_s / b.requests_per_s
    latency = r.p99_ms / b.p99_ms
    return [
        Row(
            "stateless fiducial, 32 connections: throughput",
            f"{r.requests_per_s:.0f} req/s ({r.errors} errors)",
            f"{b.requests_per_s:.0f} req/s",
            throughput,
            "≥ 0.3 (a floor)",
            throughput >= 0.3 and r.errors == 0,
        ),
        Row(
            "stateless fiducial, 32 connections: p99",
            f"{r.p99_ms:.1f} ms",
            f"{b.p99_ms:.1f} ms",
            latency,
            "≤ 2.0",
            latency <= 2.0,
        ),
    ]


def persisted_submit(server: Server, seeded: Seeded, label: str) -> list[Row]:
    env = {
        "BENCH_TOKEN": seeded.token,
        "BENCH_CAMERA": str(seeded.camera_id),
        "BENCH_INSTRUMENT": str(seeded.instrument_id),
        "BENCH_SPEC": str(seeded.specification_id),
    }
    b = _bare(server, 16, 16)
    flow = run_wrk(
        f"{server.url}/api/v1/sessions",
        connections=16,
        threads=16,
        seconds=SECONDS,
        script=LUA / "submit_flow.lua",
        env=env,
    )
    ratio = flow.requests_per_s / b.requests_per_s
    return [
        Row(
            f"persisted submit on {label}, 16 clients (create, add set, submit)",
            f"{flow.requests_per_s:.0f} req/s = {flow.requests_per_s / 3:.0f} submissions/s, "
            f"{flow.errors} errors",
            f"{b.requests_per_s:.0f} req/s",
            ratio,
            "≥ 60 submissions/s (a floor), no error",
            flow.requests_per_s / 3 >= 60 and flow.errors == 0,
        ),
    ]


def live_preview(server: Server, seeded: Seeded) -> list[Row]:
    """The wizard's preview as the page asks for it while a technician types."""
    headers = {"Authorization": f"Bearer {seeded.token}"}
    with httpx.Client(base_url=server.url, headers=headers, timeout=30) as client:
        session = client.post(
            "/api/v1/sessions",
            json={
                "camera_id": seeded.camera_id,
                "method": "superposition",
                "instrument_id": seeded.instrument_id,
                "specification_id": seeded.specification_id,
            },
        ).json()
        client.post(
            f"/api/v1/sessions/{session['id']}/reading-sets", json=PAPER_CONTROL_SET
        ).raise_for_status()
    query = urlencode(
        {"kind": "measuring", "orientation": "W", "unit": "div", "mode": "single",
         "value_N": "14.40", "value_W": "10.35", "value_S": "6.05", "value_E": "10.40"}
    )  # fmt: skip
    b = _bare(server, 8, 2)
    load = run_wrk(
        f"{server.url}/sessions/{session['id']}/sets/preview?{query}", connections=8,
        threads=2, seconds=SECONDS, script=LUA / "get_htmx.lua", env={"BENCH_TOKEN": seeded.token},
    )  # fmt: skip
    return [
        Row("live preview in the wizard, 8 users: p99 round trip",
            f"{load.p99_ms:.1f} ms (median {load.p50_ms:.1f} ms, {load.errors} errors)",
            f"{b.p99_ms:.1f} ms bare", load.p99_ms / b.p99_ms, "p99 ≤ 2× bare, median ≤ 15 ms",
            load.p99_ms <= 2 * b.p99_ms and load.p50_ms <= 15 and load.errors == 0),
    ]  # fmt: skip
