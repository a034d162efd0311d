"""Records at the scale of the lab's goal, written fast: sessions with their reading sets,
readings and results, and horizon flights with their exposures and results.

One real session is made through the service layer (create, add a set, submit) and its
stored rows are the template every bulk session copies, so the lists show rows as the app
stores them. Flights, exposures and results are written as an import stores them (one
reduction a flight, two horizon cameras, each camera's own result, a few warnings).

SQLite gets SQLAlchemy Core ``executemany`` in large batches with the journal off;
PostgreSQL gets ``COPY … FROM STDIN`` through psycopg's copy API, then ``VACUUM ANALYZE``
(which autovacuum would do on a live server).
"""

from __future__ import annotations

import datetime as dt
import json
import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import islice
from typing import Any

import numpy as np
from sqlalchemy import Connection, create_engine, select, text

from app.auth.principal import Principal
from app.auth.roles import Role
from app.calculations.fiducial_schemas import PAPER_REQUEST
from app.cameras.models import CameraBody
from app.customers.models import Customer
from app.db import Database, is_sqlite
from app.horizon.models.cameras import HorizonCamera, HorizonCameraRevision
from app.horizon.models.flights import HorizonFlight, HorizonReduction, HorizonReductionCamera
from app.instruments.calibrations import first_calibration
from app.instruments.models import Instrument
from app.models import Base
from app.sessions.schemas import ReadingSetCreate, SessionCreate
from app.sessions.service import drafts, reading_sets, submission
from bench.seed import Seeded

BATCH = 100_000
EXPOSURES_PER_FLIGHT = 1000
CAMERA_BODIES = 500
FLIGHT_BODIES = 100
INSTRUMENTS = 300
# One session in ten, and one flight in FLIGHT_BODIES, is the seeded camera's.
SEEDED_SHARE = 10
WARNED_EVERY = 50
WARNING = "residuals_high"
# The flights whose points are stored too (the ones the benchmark opens), see ScaleFill.
FLIGHTS_WITH_POINTS = 3
ALGORITHM = "horizon-bench"


@dataclass(frozen=True)
class ScaleFill:
    sessions: int
    flights: int
    exposures: int
    # Exposures whose horizon points are stored: those of the flights the benchmark opens.
    exposures_with_points: int
    camera_id: int
    flight_id: int
    frame_id: str
    customer: str
    seconds: float


def _raw(value: Any, sqlite: bool) -> Any:
    """A value as the driver takes it in a bulk write."""
    if isinstance(value, dict | list):
        return json.dumps(value)
    if sqlite and isinstance(value, dt.datetime):
        return value.astimezone(dt.UTC).strftime("%Y-%m-%d %H:%M:%S.%f")
    if sqlite and isinstance(value, dt.date):
        return value.isoformat()
    if sqlite and isinstance(value, bool):
        return int(value)
    return value


class _Writer:
    def __init__(self, connection: Connection, sqlite: bool) -> None:
        self.connection = connection
        self.sqlite = sqlite

    def rows(self, table: str, columns: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
        names = ", ".join(columns)
        if self.sqlite:
            sql = f"INSERT INTO {table} ({names}) VALUES ({', '.join('?' * len(columns))})"
            iterator = iter(rows)
            while batch := list(islice(iterator, BATCH)):
                self.connection.exec_driver_sql(sql, batch)
            return
        raw = self.connection.connection.driver_connection
        with (
            raw.cursor() as cursor,  # type: ignore[union-attr]
            cursor.copy(f"COPY {table} ({names}) FROM STDIN") as copy,
        ):
            for row in rows:
                copy.write_row(row)


def _max_id(connection: Connection, table: str) -> int:
    return int(connection.exec_driver_sql(f"SELECT COALESCE(MAX(id), 0) FROM {table}").scalar_one())


def _template_session(database_url: str, seeded: Seeded) -> int:
    """One session made as the app makes them: created, a set added, submitted."""
    database = Database(database_url)
    actor = Principal(seeded.user_id, "bench@lab.test", "Bench", Role.TECHNICIAN, "cli")
    try:
        with database.transaction() as db:
            session = drafts.create_session(
                db,
                actor,
                SessionCreate.model_validate(
                    {
                        "camera_id": seeded.camera_id,
                        "method": "superposition",
                        "instrument_id": seeded.instrument_id,
                        "specification_id": seeded.specification_id,
                    }
                ),
            )
            session_id = session.id
        for reading_set in PAPER_REQUEST["sets"]:
            with database.transaction() as db:
                reading_sets.add_reading_set(
                    db, actor, session_id, ReadingSetCreate.model_validate(reading_set)
                )
        with database.transaction() as db:
            submission.submit_session(db, actor, session_id)
        return session_id
    finally:
        database.dispose()


def _records(database_url: str, seeded: Seeded, flights: int) -> tuple[list[int], dict[str, Any]]:
    """Customers, camera bodies, instruments and horizon cameras, through the ORM (a few
    hundred rows). Returns the bodies that fly and the flights' fixed parts."""
    database = Database(database_url)
    today = dt.date.today()
    try:
        with database.transaction() as db:
            customers = [Customer(name=f"Survey company {i:03d}") for i in range(50)]
            db.add_all(customers)
            db.flush()
            bodies = [
                CameraBody(
                    make="Wild" if i % 2 else "Zeiss",
                    model="RC10" if i % 2 else "RMK A",
                    serial=f"S{i:05d}",
                    format_width_mm=230.0,
                    format_height_mm=230.0,
                    fiducial_layout="side",
                    fiducial_distance_mm=226.0,
                    customer_id=customers[i % len(customers)].id,
                )
                for i in range(CAMERA_BODIES - 1)
            ]
            instruments = [
                Instrument(
                    kind="microscope" if i % 3 else "right_angle_master",
                    name=f"Instrument {i:03d}",
                    serial=f"I{i:05d}",
                    certificate_number=f"C-{i}",
                    calibrated_on=today - dt.timedelta(days=10 + i),
                    due_on=today + dt.timedelta(days=300 - 2 * i),
                    division_mm=0.0454,
                    division_u_mm=0.00005,
                    reading_u_div=0.05,
                )
                for i in range(INSTRUMENTS - 1)
            ]
            db.add_all([*bodies, *instruments])
            db.flush()
            db.add_all([first_calibration(i) for i in instruments])
            seeded_body = db.get(CameraBody, seeded.camera_id)
            assert seeded_body is not None
            seeded_body.customer_id = customers[0].id
            flying = [seeded.camera_id] + [b.id for b in bodies[: FLIGHT_BODIES - 1]]
            horizon: dict[int, list[HorizonCamera]] = {}
            for body_id in flying:
                pair = [
                    HorizonCamera(
                        camera_id=body_id,
                        label=label,
                        focal_length_mm=100.0,
                        mount_azimuth_deg=azimuth,
                        mount_elevation_deg=0.5,
                        mount_roll_deg=-0.4,
                        notes="",
                    )
                    for label, azimuth in (("forward", 90.3), ("aft", 270.2))
                ]
                db.add_all(pair)
                horizon[body_id] = pair
            db.flush()
            for pair in horizon.values():
                db.add_all(
                    HorizonCameraRevision(
                        horizon_camera_id=c.id,
                        revision=1,
                        label=c.label,
                        focal_length_mm=100.0,
                        mount_azimuth_deg=c.mount_azimuth_deg,
                        mount_elevation_deg=0.5,
                        mount_roll_deg=-0.4,
                        reason="registered",
                        created_by_id=seeded.user_id,
                    )
                    for c in pair
                )
            flight_rows = []
            for f in range(flights):
                body_id = flying[f % len(flying)]
                flight_rows.append(
                    HorizonFlight(
                        camera_id=body_id,
                        label=f"Block {f:05d}",
                        flown_on=today - dt.timedelta(days=flights - f),
                        film_orientation="negative",
                        altitude_unit="m",
                        exposure_count=EXPOSURES_PER_FLIGHT,
                        source_filename=f"flight-{f:05d}.csv",
                        source_sha256=f"{f:064x}",
                        created_by_id=seeded.user_id,
                        published=True,
                    )
                )
            db.add_all(flight_rows)
            db.flush()
            reductions = [
                HorizonReduction(
                    flight_id=flight.id,
                    sequence=1,
                    algorithm_version=ALGORITHM,
                    inputs_sha256=flight.source_sha256,
                    point_u_mm=0.002,
                    estimate_dip=False,
                    thresholds={"max_tilt_deg": 5.0},
                    coverage_factor=2.0,
                    not_stated=[],
                    created_by_id=seeded.user_id,
                )
                for flight in flight_rows
            ]
            db.add_all(reductions)
            db.flush()
            reduction_cameras = []
            for flight, reduction in zip(flight_rows, reductions, strict=True):
                pair = horizon[flight.camera_id]
                reduction_cameras.append(
                    [
                        HorizonReductionCamera(
                            reduction_id=reduction.id,
                            horizon_camera_id=c.id,
                            position=p,
                            label=c.label,
                            focal_length_mm=100.0,
                            azimuth_deg=c.mount_azimuth_deg,
                            elevation_deg=0.5,
                            roll_deg=-0.4,
                            camera_revision=1,
                        )
                        for p, c in enumerate(pair)
                    ]
                )
                db.add_all(reduction_cameras[-1])
            db.flush()
            plan = {
                "flights": [f.id for f in flight_rows],
                "reductions": [r.id for r in reductions],
                "reduction_cameras": [[c.id for c in pair] for pair in reduction_cameras],
                "horizon_cameras": [[c.id for c in horizon[f.camera_id]] for f in flight_rows],
                "customer": customers[0].name,
            }
            return flying, plan
    finally:
        database.dispose()


_SESSION_SKIP = {"id", "created_at", "updated_at", "submitted_at", "performed_on", "status"}
# Rows written from Python before the rest is copied inside the database.
SESSION_BLOCK = 10_000
FLIGHT_BLOCK = 50
OPEN_SESSIONS = 500


def _columns(table: str) -> list[str]:
    return [c.name for c in Base.metadata.tables[table].columns]


def _shift_sql(column: str, minutes: int, sqlite: bool) -> str:
    if sqlite:
        # SQLAlchemy's text form, 'YYYY-MM-DD HH:MM:SS.ffffff': the seconds shifted, the
        # fraction kept.
        return (
            f"strftime('%Y-%m-%d %H:%M:%S', {column}, '+{minutes} minutes') || substr({column}, 20)"
        )
    return f"{column} + interval '{minutes} minutes'"


def _copy_rows(
    writer: _Writer,
    table: str,
    key: str,
    lo: int,
    hi: int,
    offsets: dict[str, int],
    minutes: int = 0,
    times: Sequence[str] = (),
    dates: dict[str, str] | None = None,
) -> None:
    """The template block's rows whose ``key`` is in [lo, hi) again, their ids (and the
    ids they name) moved by ``offsets`` and their timestamps by ``minutes``: copied inside
    the database, from the temporary copy ``_template`` made (no table is read while it is
    written, which would make SQLite buffer the whole read first)."""
    expressions = []
    for column in _columns(table):
        if column in offsets:
            expressions.append(f"{column} + {int(offsets[column])}")
        elif column in times:
            expressions.append(_shift_sql(column, minutes, writer.sqlite))
        elif dates and column in dates:
            shifted = _shift_sql(dates[column], minutes, writer.sqlite)
            expressions.append(f"date({shifted})" if writer.sqlite else f"({shifted})::date")
        else:
            expressions.append(column)
    writer.connection.exec_driver_sql(
        f"INSERT INTO {table} ({', '.join(_columns(table))}) SELECT {', '.join(expressions)} "
        f"FROM tpl_{table} WHERE {key} >= {int(lo)} AND {key} < {int(hi)}"
    )


def _template(writer: _Writer, table: str, key: str, lo: int, hi: int) -> None:
    writer.connection.exec_driver_sql(
        f"CREATE TEMPORARY TABLE tpl_{table} AS SELECT * FROM {table} "
        f"WHERE {key} >= {int(lo)} AND {key} < {int(hi)}"
    )


class _SessionTemplate:
    def __init__(self, writer: _Writer, template_id: int) -> None:
        c = writer.connection
        sqlite = writer.sqlite
        session_row = c.execute(
            text("SELECT * FROM calibration_session WHERE id = :id"), {"id": template_id}
        ).mappings().one()  # fmt: skip
        set_rows = c.execute(
            text("SELECT * FROM reading_set WHERE session_id = :id ORDER BY set_number"),
            {"id": template_id},
        ).mappings().all()  # fmt: skip
        reading_rows = [
            c.execute(
                text("SELECT * FROM reading WHERE reading_set_id = :id ORDER BY position"),
                {"id": row["id"]},
            ).mappings().all()
            for row in set_rows
        ]  # fmt: skip
        result_row = c.execute(
            text("SELECT * FROM result WHERE session_id = :id"), {"id": template_id}
        ).mappings().one()  # fmt: skip

        def fixed(row: Any, skip: set[str]) -> tuple[list[str], list[Any]]:
            names = [k for k in row if k not in skip]
            return names, [_raw(row[k], sqlite) for k in names]

        self.s_names, self.s_values = fixed(session_row, _SESSION_SKIP | {"camera_id"})
        self.rs_names, _ = fixed(set_rows[0], {"id", "session_id", "created_at"})
        self.sets = [[_raw(r[k], sqlite) for k in self.rs_names] for r in set_rows]
        self.r_names, _ = fixed(reading_rows[0][0], {"id", "reading_set_id"})
        self.readings = [
            [[_raw(r[k], sqlite) for k in self.r_names] for r in rows] for rows in reading_rows
        ]
        self.res_names, self.res_values = fixed(result_row, {"id", "session_id", "created_at"})


def _write_sessions(
    writer: _Writer,
    t: _SessionTemplate,
    lo: int,
    hi: int,
    base: dict[str, int],
    start: dt.datetime,
    status: Any,
    camera: Any,
) -> None:
    """Sessions i in [lo, hi) from Python: session ``base[...] + i`` and its rows."""
    sqlite = writer.sqlite

    def when(i: int) -> Any:
        return _raw(start + dt.timedelta(minutes=i), sqlite)

    writer.rows(
        "calibration_session",
        ["id", "camera_id", *t.s_names, "created_at", "updated_at", "submitted_at",
         "performed_on", "status"],
        (
            (base["session"] + i, camera(i), *t.s_values, when(i), when(i),
             when(i) if status(i) != "draft" else None,
             _raw((start + dt.timedelta(minutes=i)).date(), sqlite), status(i))
            for i in range(lo, hi)
        ),
    )  # fmt: skip
    n_sets, per = len(t.sets), len(t.readings[0])
    writer.rows(
        "reading_set",
        ["id", "session_id", *t.rs_names, "created_at"],
        (
            (base["set"] + i * n_sets + j, base["session"] + i, *t.sets[j], when(i))
            for i in range(lo, hi)
            for j in range(n_sets)
        ),
    )
    writer.rows(
        "reading",
        ["id", "reading_set_id", *t.r_names],
        (
            (base["reading"] + (i * n_sets + j) * per + k, base["set"] + i * n_sets + j,
             *t.readings[j][k])
            for i in range(lo, hi)
            for j in range(n_sets)
            for k in range(per)
        ),
    )  # fmt: skip
    results = [i for i in range(lo, hi) if status(i) != "draft"]
    first_result = _max_id(writer.connection, "result") + 1
    writer.rows(
        "result",
        ["id", "session_id", *t.res_names, "created_at"],
        (
            (first_result + k, base["session"] + i, *t.res_values, when(i))
            for k, i in enumerate(results)
        ),
    )


def _fill_sessions(
    writer: _Writer, template_id: int, seeded: Seeded, count: int, cameras: list[int]
) -> None:
    """``count`` sessions: a block from Python, copied inside the database (doubling)
    until all but the newest OPEN_SESSIONS are there (approved, each with its result),
    then those from Python (drafts without a result, submitted, returned)."""
    c = writer.connection
    t = _SessionTemplate(writer, template_id)
    n_sets, per = len(t.sets), len(t.readings[0])
    base = {
        "session": _max_id(c, "calibration_session") + 1,
        "set": _max_id(c, "reading_set") + 1,
        "reading": _max_id(c, "reading") + 1,
    }
    first_result = _max_id(c, "result") + 1
    start = dt.datetime.now(dt.UTC) - dt.timedelta(minutes=count + 10)
    main = max(0, count - OPEN_SESSIONS)
    open_statuses = ("draft", "submitted", "returned")

    def status(i: int) -> str:
        return "approved" if i < main else open_statuses[i % 3]

    def camera(i: int) -> int:
        return seeded.camera_id if i % SEEDED_SHARE == 0 else cameras[i % len(cameras)]

    block = min(SESSION_BLOCK, main)
    _write_sessions(writer, t, 0, block, base, start, status, camera)
    done = block
    times = ("created_at", "updated_at", "submitted_at")
    s0, set0 = base["session"], base["set"]
    if block:
        _template(writer, "calibration_session", "id", s0, s0 + block)
        _template(writer, "reading_set", "session_id", s0, s0 + block)
        _template(writer, "reading", "reading_set_id", set0, set0 + block * n_sets)
        _template(writer, "result", "id", first_result, first_result + block)
    while done < main:
        m = min(block, main - done)
        _copy_rows(writer, "calibration_session", "id", s0, s0 + m, {"id": done}, done,
                   times, {"performed_on": "created_at"})  # fmt: skip
        _copy_rows(writer, "reading_set", "session_id", s0, s0 + m,
                   {"id": done * n_sets, "session_id": done}, done, ("created_at",))  # fmt: skip
        _copy_rows(writer, "reading", "reading_set_id", set0, set0 + m * n_sets,
                   {"id": done * n_sets * per, "reading_set_id": done * n_sets})  # fmt: skip
        _copy_rows(writer, "result", "id", first_result, first_result + m,
                   {"id": done, "session_id": done}, done, ("created_at",))  # fmt: skip
        done += m
    _write_sessions(writer, t, main, count, base, start, status, camera)


_EXPOSURE = ("id", "flight_id", "sequence", "frame_id", "source_line", "altitude",
             "heading_deg", "asp_kappa_deg", "altitude_u")  # fmt: skip
_BUDGET = tuple(
    f"{axis}_u_{source}_arcsec"
    for source in ("film", "mount", "focal_length", "height", "refraction")
    for axis in ("roll", "pitch")
)
_RESULT = ("id", "reduction_id", "exposure_id", "roll_deg", "pitch_deg", "tilt_deg",
           "vertical_x", "vertical_y", "vertical_z", "roll_u_arcsec", "pitch_u_arcsec",
           "asp_omega_deg", "asp_phi_deg", "asp_kappa_deg", "disagreement_deg",
           "residual_rms_arcsec", "dip_arcsec", "dip_u_arcsec", "dip_estimated", "n_points",
           *_BUDGET)  # fmt: skip
_CAMERA_RESULT = ("id", "result_id", "reduction_camera_id", "n_points", "omega_exact_deg",
                  "kappa_exact_deg", "omega_paper_deg", "kappa_paper_deg", "roll_deg",
                  "pitch_deg", "residual_rms_arcsec", "up_x", "up_y", "up_z",
                  "consistency_chi2")  # fmt: skip
_POINT = ("id", "exposure_id", "horizon_camera_id", "point_index", "x_mm", "y_mm")
_WARNING = ("id", "result_id", "code", "camera_label", "message")


def _write_flight(
    writer: _Writer, plan: dict[str, Any], f: int, first: dict[str, int], rng: Any
) -> None:
    """Flight f's exposures, results, camera results and warnings, from Python."""
    n = EXPOSURES_PER_FLIGHT
    sequence = list(range(1, n + 1))
    e0 = first["horizon_exposure"] + f * n
    r0 = first["horizon_result"] + f * n
    altitude = (3000 + 500 * rng.standard_normal(n)).tolist()
    heading = rng.uniform(0, 360, n).tolist()
    roll = rng.normal(0, 1, n).tolist()
    pitch = rng.normal(0, 1, n).tolist()
    small = rng.normal(0, 0.01, n).tolist()
    exposure_ids = range(e0, e0 + n)
    writer.rows(
        "horizon_exposure",
        _EXPOSURE,
        zip(exposure_ids, [plan["flights"][f]] * n, sequence, [f"{s:05d}" for s in sequence],
            [s + 1 for s in sequence], altitude, heading, heading, [5.0] * n, strict=True),
    )  # fmt: skip
    budget = [[3.1 + 0.01 * k] * n for k in range(len(_BUDGET))]
    writer.rows(
        "horizon_result",
        _RESULT,
        zip(range(r0, r0 + n), [plan["reductions"][f]] * n, exposure_ids, roll, pitch,
            [math.hypot(a, b) for a, b in zip(roll, pitch, strict=True)], small, small,
            [1.0] * n, [20.5] * n, [21.5] * n, roll, pitch, heading, small, [4.2] * n,
            [-3600.0] * n, [12.0] * n, [_raw(False, writer.sqlite)] * n, [4] * n, *budget,
            strict=True),
    )  # fmt: skip
    cams = plan["reduction_cameras"][f]
    cr0 = first["horizon_camera_result"] + 2 * f * n
    writer.rows(
        "horizon_camera_result",
        _CAMERA_RESULT,
        (
            (cr0 + 2 * i + k, r0 + i, cams[k], 2, roll[i], heading[i], roll[i], heading[i],
             roll[i] + small[i], pitch[i] - small[i], 3.9, 0.01, 0.02, 0.99, 0.4)
            for i in range(n)
            for k in range(2)
        ),
    )  # fmt: skip
    warned = list(range(7, n, WARNED_EVERY))
    w0 = first["horizon_result_warning"] + f * len(warned)
    writer.rows(
        "horizon_result_warning",
        _WARNING,
        (
            (w0 + j, r0 + i, WARNING, None,
             "the horizon points fit worse than their stated uncertainty explains")
            for j, i in enumerate(warned)
        ),
    )  # fmt: skip


def _consecutive(ids: Sequence[int]) -> None:
    if list(ids) != list(range(ids[0], ids[0] + len(ids))):
        raise RuntimeError("the bulk copy needs consecutive ids")


def _fill_exposures(writer: _Writer, plan: dict[str, Any]) -> int:
    """Every flight's exposures, results, camera results and warnings (a block of flights
    from Python, copied inside the database, doubling); the horizon points of the first
    FLIGHTS_WITH_POINTS flights of the seeded camera. Returns exposures with points."""
    c = writer.connection
    n = EXPOSURES_PER_FLIGHT
    flights = plan["flights"]
    cams = [i for pair in plan["reduction_cameras"] for i in pair]
    for ids in (flights, plan["reductions"], cams):
        _consecutive(ids)
    first = {t: _max_id(c, t) + 1 for t in ("horizon_exposure", "horizon_result",
             "horizon_camera_result", "horizon_result_warning", "horizon_point")}  # fmt: skip
    rng = np.random.default_rng(7)
    block = min(FLIGHT_BLOCK, len(flights))
    for f in range(block):
        _write_flight(writer, plan, f, first, rng)
    warned = len(range(7, n, WARNED_EVERY))
    done = block
    f0, red0, rc0 = flights[0], plan["reductions"][0], cams[0]
    w0 = first["horizon_result_warning"]
    _template(writer, "horizon_exposure", "flight_id", f0, f0 + block)
    _template(writer, "horizon_result", "reduction_id", red0, red0 + block)
    _template(writer, "horizon_camera_result", "reduction_camera_id", rc0, rc0 + 2 * block)
    _template(writer, "horizon_result_warning", "id", w0, w0 + block * warned)
    while done < len(flights):
        m = min(block, len(flights) - done)
        _copy_rows(writer, "horizon_exposure", "flight_id", f0, f0 + m,
                   {"id": done * n, "flight_id": done})  # fmt: skip
        _copy_rows(writer, "horizon_result", "reduction_id", red0, red0 + m,
                   {"id": done * n, "reduction_id": done, "exposure_id": done * n})  # fmt: skip
        _copy_rows(writer, "horizon_camera_result", "reduction_camera_id", rc0, rc0 + 2 * m,
                   {"id": 2 * done * n, "result_id": done * n,
                    "reduction_camera_id": 2 * done})  # fmt: skip
        _copy_rows(writer, "horizon_result_warning", "id", w0, w0 + m * warned,
                   {"id": done * warned, "result_id": done * n})  # fmt: skip
        done += m
    # The seeded camera is flying[0]: its flights are every FLIGHT_BODIES-th, from 0.
    with_points = range(0, min(len(flights), FLIGHT_BODIES * FLIGHTS_WITH_POINTS), FLIGHT_BODIES)
    p0 = first["horizon_point"]
    for count, f in enumerate(with_points):
        hc = plan["horizon_cameras"][f]
        ex0 = first["horizon_exposure"] + f * n
        base = p0 + count * 4 * n
        writer.rows(
            "horizon_point",
            _POINT,
            (
                (base + 4 * i + 2 * k + j, ex0 + i, hc[k], j, -25.0 + 50 * j, 3.0 + 0.001 * i)
                for i in range(n)
                for k in range(2)
                for j in range(2)
            ),
        )  # fmt: skip
    return len(with_points) * n


def _fix_sequences(connection: Connection, tables: Iterable[str]) -> None:
    for table in tables:
        connection.exec_driver_sql(
            f"SELECT setval(pg_get_serial_sequence('{table}', 'id'), "
            f"(SELECT COALESCE(MAX(id), 1) FROM {table}))"
        )


def fill(database_url: str, seeded: Seeded, sessions: int, exposures: int) -> ScaleFill:
    started = time.perf_counter()
    sqlite = is_sqlite(database_url)
    flights = max(1, exposures // EXPOSURES_PER_FLIGHT)
    template = _template_session(database_url, seeded)
    flying, plan = _records(database_url, seeded, flights)
    engine = create_engine(database_url)
    try:
        with engine.connect() as connection:
            if sqlite:
                connection.exec_driver_sql("PRAGMA journal_mode=OFF")
                connection.exec_driver_sql("PRAGMA synchronous=OFF")
                connection.exec_driver_sql("PRAGMA cache_size=-200000")
                connection.exec_driver_sql("PRAGMA temp_store=MEMORY")
            else:
                # The rows are consistent by construction: no foreign-key trigger is run
                # for each of them (the bench's server is a superuser's, local).
                connection.exec_driver_sql("SET session_replication_role = replica")
            cameras = list(
                connection.scalars(select(CameraBody.id).where(CameraBody.id != seeded.camera_id))
            )
            writer = _Writer(connection, sqlite)
            print(f"  seed: records {time.perf_counter() - started:.1f} s", flush=True)
            _fill_sessions(writer, template, seeded, sessions - 1, cameras)
            connection.commit()
            print(f"  seed: sessions {time.perf_counter() - started:.1f} s", flush=True)
            with_points = _fill_exposures(writer, plan)
            connection.commit()
            print(f"  seed: exposures {time.perf_counter() - started:.1f} s", flush=True)
            if sqlite:
                connection.exec_driver_sql("PRAGMA journal_mode=WAL")
            else:
                _fix_sequences(
                    connection,
                    ("calibration_session", "reading_set", "reading", "result",
                     "horizon_exposure", "horizon_result", "horizon_camera_result",
                     "horizon_result_warning", "horizon_point"),
                )  # fmt: skip
                connection.commit()
        if not sqlite:
            with engine.connect().execution_options(isolation_level="AUTOCOMMIT") as c:
                c.exec_driver_sql("VACUUM ANALYZE")
    finally:
        engine.dispose()
    seeded_flight = plan["flights"][0]
    return ScaleFill(
        sessions=sessions,
        flights=flights,
        exposures=flights * EXPOSURES_PER_FLIGHT,
        exposures_with_points=with_points,
        camera_id=flying[0],
        flight_id=seeded_flight,
        frame_id=f"{EXPOSURES_PER_FLIGHT * 3 // 4:05d}",
        customer=plan["customer"],
        seconds=time.perf_counter() - started,
    )


def database_bytes(database_url: str) -> int:
    engine = create_engine(database_url)
    try:
        with engine.connect() as c:
            if is_sqlite(database_url):
                pages = c.exec_driver_sql("PRAGMA page_count").scalar_one()
                size = c.exec_driver_sql("PRAGMA page_size").scalar_one()
                return int(pages) * int(size)
            return int(
                c.exec_driver_sql("SELECT pg_database_size(current_database())").scalar_one()
            )
    finally:
        engine.dispose()


def table_bytes(database_url: str, tables: Sequence[str]) -> int:
    """The space of ``tables`` with their indexes (SQLite: dbstat, when compiled in)."""
    engine = create_engine(database_url)
    try:
        with engine.connect() as c:
            if is_sqlite(database_url):
                names = ", ".join(f"'{t}'" for t in tables)
                return int(
                    c.exec_driver_sql(
                        "SELECT SUM(d.pgsize) FROM dbstat d JOIN sqlite_master m "
                        f"ON m.name = d.name WHERE m.tbl_name IN ({names})"
                    ).scalar_one()
                )
            return int(
                sum(
                    c.exec_driver_sql(f"SELECT pg_total_relation_size('{t}')").scalar_one()
                    for t in tables
                )
            )
    finally:
        engine.dispose()
