"""Scale of the records: the lists, a camera's history, the flights and a flight's page
with 10⁶ sessions and 10⁷ stored exposures (at BENCH_SCALE=1), each page and API call's
p99 under wrk against the bare endpoint's p99 in the same run, and the database's size a
session and an exposure."""

from __future__ import annotations

import datetime as dt
from urllib.parse import urlencode

from bench import scale_seed
from bench.harness import LUA, Load, Row, Server, run_wrk
from bench.http_benchmarks import _best
from bench.scale_seed import ScaleFill
from bench.seed import Seeded

SECONDS = 5
CONNECTIONS = 8
TARGET = 2.0

SESSION_TABLES = ("calibration_session", "reading_set", "reading", "result")
EXPOSURE_TABLES = (
    "horizon_exposure",
    "horizon_result",
    "horizon_camera_result",
    "horizon_result_warning",
)


def _get(server: Server, seeded: Seeded, path: str, seconds: int = SECONDS) -> Load:
    return run_wrk(
        f"{server.url}{path}",
        connections=CONNECTIONS,
        threads=2,
        seconds=seconds,
        script=LUA / "get_auth.lua",
        env={"BENCH_TOKEN": seeded.token},
    )


def paths(filled: ScaleFill, seeded: Seeded) -> list[tuple[str, str]]:
    flight = filled.flight_id
    camera = filled.camera_id
    today = dt.date.today()
    search = urlencode(
        {
            "camera": "RC10",
            "customer": filled.customer,
            "flown_from": (today - dt.timedelta(days=3650)).isoformat(),
            "flown_to": today.isoformat(),
        }
    )
    deep = max(0, filled.sessions // 2 // 50 * 50)
    frame = filled.frame_id
    sessions = "/api/v1/sessions?limit=50"
    warned = f"/horizon/flights/{flight}?warning={scale_seed.WARNING}"
    return [
        ("page: session list", "/sessions"),
        ("page: a camera's sessions", "/sessions?camera=RC10-LOAD"),
        ("API: session list, first page", sessions),
        (f"API: session list, deep page (offset {deep:,})", f"{sessions}&offset={deep}"),
        ("API: a camera's history, first page", f"/api/v1/sessions?camera_id={camera}&limit=50"),
        ("page: flights", "/horizon/flights"),
        ("page: flights found by camera, customer and dates", f"/horizon/flights?{search}"),
        ("page: a flight", f"/horizon/flights/{flight}"),
        ("page: a flight's exposures with a warning", warned),
        ("page: a flight's exposures, jump to a frame", f"/horizon/flights/{flight}?frame={frame}"),
        ("API: a camera's flights", f"/api/v1/cameras/{camera}/horizon-flights?limit=50"),
        ("API: a flight", f"/api/v1/horizon-flights/{flight}"),
        ("API: a flight's exposures, 100", f"/api/v1/horizon-flights/{flight}/results?limit=100"),
        ("page: dashboard", "/"),
        ("page: recalls", "/recalls"),
        ("API: recalls", "/api/v1/recalls"),
        ("page: new session (wizard)", "/sessions/new"),
    ]  # fmt: skip


def scale_lists(
    server: Server, seeded: Seeded, filled: ScaleFill, label: str, quick: bool
) -> list[Row]:
    seconds = 3 if quick else SECONDS
    bare = [_get(server, seeded, "/bench/bare", seconds)]
    measured = [(name, _get(server, seeded, path, seconds)) for name, path in paths(filled, seeded)]
    bare.append(_get(server, seeded, "/bench/bare", seconds))
    b = _best(bare)
    size = f"{filled.sessions:,} sessions, {filled.exposures:,} exposures"
    rows = [
        Row(
            f"{label}: {name}, {size}, {CONNECTIONS} connections: p99",
            f"{load.p99_ms:.1f} ms ({load.requests_per_s:.0f} req/s, {load.errors} errors)",
            f"{b.p99_ms:.1f} ms bare",
            load.p99_ms / b.p99_ms,
            f"≤ {TARGET:g}× bare",
            # No request answered at all (all timed out) is not a p99 of 0.
            load.requests_per_s > 0 and load.p99_ms <= TARGET * b.p99_ms and load.errors == 0,
        )
        for name, load in measured
    ]
    rows += sizes(server.database_url, filled, label)
    for row in rows:  # at once: the other database's run is long
        print(f"  {row.benchmark}: {row.measured} vs {row.baseline} -> {row.ratio:.2f}", flush=True)
    return rows


def sizes(database_url: str, filled: ScaleFill, label: str) -> list[Row]:
    total = scale_seed.database_bytes(database_url)
    per_session = scale_seed.table_bytes(database_url, SESSION_TABLES) / filled.sessions
    per_exposure = scale_seed.table_bytes(database_url, EXPOSURE_TABLES) / filled.exposures
    points = scale_seed.table_bytes(database_url, ("horizon_point",))
    per_points = points / max(1, filled.exposures_with_points)
    return [
        Row(
            f"{label}: seeding {filled.sessions:,} sessions and {filled.exposures:,} exposures "
            f"({filled.flights:,} flights), database size",
            f"{filled.seconds:.0f} s, {total / 2**30:.2f} GiB",
            "—",
            0.0,
            "reported",
            True,
        ),
        Row(
            f"{label}: database size a session (the session, its 2 reading sets, 8 readings "
            "and its result, with indexes)",
            f"{per_session:.0f} bytes",
            "—",
            0.0,
            "reported",
            True,
        ),
        Row(
            f"{label}: database size an exposure (the exposure, its result, 2 cameras' "
            "results, its warnings, with indexes; and its 2 × 2 horizon points, measured on "
            f"the {filled.exposures_with_points:,} exposures that have them)",
            f"{per_exposure:.0f} bytes + {per_points:.0f} bytes of points",
            "—",
            0.0,
            "reported",
            True,
        ),
    ]
