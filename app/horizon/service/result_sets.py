"""A flight's result sets: reducing a stored flight again, choosing a set, and saying
what has changed since a set was made.

Reducing again reads the stored exposures and points in a read transaction and reduces
them there; only storing the new set takes the write transaction (app.horizon.store, the
import's own bulk path), so a long reduction never holds the database's write lock, and
a failure leaves no partial set. The set records what it was reduced with: each horizon
camera's revision and mount calibration, the algorithm version, who, when and why.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sqlalchemy import ClauseElement, func, or_, select
from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.principal import Principal
from app.calculations.horizon_checks import invalid_input
from app.db import Database
from app.errors import Conflict, NotFound
from app.horizon.models.cameras import HorizonCamera, HorizonCameraRevision
from app.horizon.models.flights import (
    HorizonExposure,
    HorizonFlight,
    HorizonPoint,
    HorizonReduction,
    HorizonReductionCamera,
)
from app.horizon.queries.flights import get_flight
from app.horizon.schemas.flights import ReductionCreate
from app.horizon.service.cameras import reduction_camera
from app.horizon.service.store import FlightDetails, store_reduction
from app.reductions import horizon


def get_result_set(db: Session, flight_id: int, sequence: int | None) -> HorizonReduction | None:
    """Result set ``sequence`` of the flight, or the newest with None (None if it has
    none); a set the flight does not have is a 404."""
    query = select(HorizonReduction).where(HorizonReduction.flight_id == flight_id)
    if sequence is None:
        return db.scalar(query.order_by(HorizonReduction.sequence.desc()).limit(1))
    found = db.scalar(query.where(HorizonReduction.sequence == sequence))
    if found is None:
        raise NotFound(f"Flight {flight_id} has no result set {sequence}.")
    return found


def list_result_sets(db: Session, flight_id: int) -> list[HorizonReduction]:
    """The flight's result sets, newest first."""
    get_flight(db, flight_id)
    query = select(HorizonReduction).where(HorizonReduction.flight_id == flight_id)
    return list(db.scalars(query.order_by(HorizonReduction.sequence.desc())))


def newest_sequence(db: Session, flight_id: int) -> int | None:
    query = select(func.max(HorizonReduction.sequence))
    return db.scalar(query.where(HorizonReduction.flight_id == flight_id))


@dataclass(frozen=True)
class ComputedSet:
    """A flight reduced again, not yet stored."""

    flight: HorizonFlight
    details: FlightDetails
    cameras: list[HorizonCamera]
    exposure_ids: list[int]
    result: horizon.HorizonBatchResult


def _flight_cameras(
    db: Session, flight: HorizonFlight, previous: HorizonReduction | None
) -> list[HorizonCamera]:
    """The horizon cameras the flight has points of, as they are now, in the order the
    last set used them (the order of the sums; retired cameras too: they took the film)."""
    ids = set(
        db.scalars(
            select(HorizonPoint.horizon_camera_id)
            .join(HorizonExposure, HorizonExposure.id == HorizonPoint.exposure_id)
            .where(HorizonExposure.flight_id == flight.id)
            .distinct()
        )
    )
    order = [c.horizon_camera_id for c in previous.cameras] if previous is not None else []
    order += sorted(ids - set(order))
    found = {c.id: c for c in db.scalars(select(HorizonCamera).where(HorizonCamera.id.in_(ids)))}
    cameras = [found[i] for i in order if i in found]
    labels = [c.label for c in cameras]
    clash = sorted({label for label in labels if labels.count(label) > 1})
    if clash:
        raise Conflict(
            f"Horizon cameras of this flight now share the label {clash[0]!r}: correct one "
            "of them before reducing the flight again."
        )
    return cameras


def _columns(db: Session, statement: ClauseElement, width: int) -> list[tuple[Any, ...]]:
    """The statement's result as columns, read by the driver itself in the session's
    transaction: a flight is millions of points, and building the ORM's row objects
    costs several times the read (as app.horizon.bulk writes through the driver)."""
    connection = db.connection()
    sql = str(statement.compile(dialect=connection.dialect, compile_kwargs={"literal_binds": True}))
    driver = connection.connection.driver_connection
    assert driver is not None
    cursor = driver.cursor()
    try:
        cursor.execute(sql)
        rows: Sequence[Sequence[Any]] = cursor.fetchall()
    finally:
        cursor.close()
    if not rows:
        return [() for _ in range(width)]
    return list(zip(*rows, strict=True))


def _floats(column: tuple[Any, ...]) -> NDArray[np.float64]:
    """Floats, NULL as NaN (not given)."""
    return np.asarray(column, dtype=np.float64)


def _batch(
    db: Session, flight: HorizonFlight, cameras: list[HorizonCamera]
) -> tuple[list[int], horizon.ExposureBatch]:
    """The stored exposures as the import reduced them: arrays over exposures in flight
    order, each camera's points at their column (NaN-padded)."""
    exposures = (
        select(
            HorizonExposure.id,
            HorizonExposure.frame_id,
            HorizonExposure.altitude,
            HorizonExposure.heading_deg,
            HorizonExposure.asp_kappa_deg,
            HorizonExposure.altitude_u,
        )
        .where(HorizonExposure.flight_id == flight.id)
        .order_by(HorizonExposure.sequence)
    )
    ids_col, frames, altitude, heading, kappa, altitude_u = _columns(db, exposures, 6)
    n = len(ids_col)
    exposure_ids = [int(i) for i in ids_col]
    points = (
        select(
            HorizonPoint.exposure_id,
            HorizonPoint.horizon_camera_id,
            HorizonPoint.point_index,
            HorizonPoint.x_mm,
            HorizonPoint.y_mm,
        )
        .join(HorizonExposure, HorizonExposure.id == HorizonPoint.exposure_id)
        .where(HorizonExposure.flight_id == flight.id)
    )
    exposure_of, camera_of, index_of, x_mm, y_mm = _columns(db, points, 5)
    ids = np.asarray(exposure_ids, dtype=np.int64)
    order = np.argsort(ids)
    row_of = order[np.searchsorted(ids[order], np.asarray(exposure_of, dtype=np.int64))]
    camera_ids = np.asarray(camera_of, dtype=np.int64)
    index = np.asarray(index_of, dtype=np.int64)
    xy = np.column_stack([np.asarray(x_mm, dtype=np.float64), np.asarray(y_mm, dtype=np.float64)])
    points_mm: dict[str, np.ndarray] = {}
    for camera in cameras:
        mine = camera_ids == camera.id
        width = int(index[mine].max()) + 1 if mine.any() else 0
        if width == 0:
            continue
        array = np.full((n, width, 2), np.nan)
        array[row_of[mine], index[mine]] = xy[mine]
        points_mm[camera.label] = array
    scale = horizon.METRES_PER_FOOT if flight.altitude_unit == "ft" else 1.0
    batch = horizon.ExposureBatch(
        ids=tuple(frames),
        altitude_m=_floats(altitude) * scale,
        heading_deg=_floats(heading),
        asp_kappa_deg=_floats(kappa),
        points_mm=points_mm,
        altitude_u_m=_floats(altitude_u) * scale if n else None,
    )
    return exposure_ids, batch


def compute_again(database: Database, flight_id: int, data: ReductionCreate) -> ComputedSet:
    """Reduce the stored flight with the horizon cameras in force now, in a read
    transaction of its own. Settings not given are the newest set's."""
    with database.transaction(write=False) as db:
        flight = get_flight(db, flight_id)
        previous = get_result_set(db, flight_id, None)
        cameras = _flight_cameras(db, flight, previous)
        exposure_ids, batch = _batch(db, flight, cameras)
    used = [c for c in cameras if c.label in batch.points_mm]
    point_u_mm = data.point_u_mm
    if point_u_mm is None:
        point_u_mm = previous.point_u_mm if previous is not None else 0.002
    estimate_dip = data.estimate_dip
    if estimate_dip is None:
        estimate_dip = previous.estimate_dip if previous is not None else False
    refraction_k_u = data.refraction_k_u
    if refraction_k_u is None and previous is not None:
        refraction_k_u = previous.refraction_k_u
    try:
        result = horizon.reduce_batch(
            [reduction_camera(c) for c in used],
            batch,
            flight.film_orientation,
            point_u_mm=point_u_mm,
            estimate_dip=estimate_dip,
            refraction_u=refraction_k_u,
        )
    except horizon.HorizonInputError as exc:
        raise invalid_input(exc) from exc
    details = FlightDetails(
        camera_id=flight.camera_id,
        label=flight.label,
        flown_on=flight.flown_on,
        film_orientation=flight.film_orientation,
        point_u_mm=point_u_mm,
        estimate_dip=estimate_dip,
        source_filename=flight.source_filename,
        source_sha256=flight.source_sha256,
        notes=flight.notes,
        refraction_k_u=refraction_k_u,
    )
    return ComputedSet(flight, details, used, exposure_ids, result)


def store_again(
    db: Session, actor: Principal, computed: ComputedSet, reason: str
) -> HorizonReduction:
    """Store the computed set as the flight's next one, audited (the caller's write)."""
    flight_id = computed.flight.id
    sequence = (newest_sequence(db, flight_id) or 0) + 1
    reduction = store_reduction(
        db,
        actor,
        flight_id,
        sequence,
        computed.details,
        computed.cameras,
        computed.exposure_ids,
        computed.result,
        reason=reason,
    )
    record_event(
        db,
        actor,
        "reduce",
        "horizon_flight",
        flight_id,
        after={
            "reduction_id": reduction.id,
            "set": sequence,
            "reason": reason,
            "algorithm_version": reduction.algorithm_version,
            "inputs_sha256": reduction.inputs_sha256,
            "cameras": [
                {
                    "horizon_camera_id": c.id,
                    "label": c.label,
                    "revision": c.revision,
                    "mount_calibration_id": c.mount_calibration_id,
                }
                for c in computed.cameras
            ],
        },
    )
    return reduction


def _used_differs(used: HorizonReductionCamera, now: HorizonCamera, with_u: bool) -> bool:
    """Whether what the reduction takes of the camera has changed (a retirement or a
    corrected serial number or note changes no result)."""
    return (
        used.label,
        used.focal_length_mm,
        used.azimuth_deg,
        used.elevation_deg,
        used.roll_deg,
    ) != (
        now.label,
        now.focal_length_mm,
        now.mount_azimuth_deg,
        now.mount_elevation_deg,
        now.mount_roll_deg,
    ) or (
        # Sets before the budget kept no uncertainties: only a change of value counts.
        with_u
        and (used.azimuth_u_arcsec, used.elevation_u_arcsec, used.roll_u_arcsec)
        != (now.mount_azimuth_u_arcsec, now.mount_elevation_u_arcsec, now.mount_roll_u_arcsec)
    )


def _focal_u_used(db: Session, reduction: HorizonReduction) -> dict[int, float | None]:
    """Each camera's u(focal length) in the revision the set used: the set's own camera
    rows do not keep it, the revision it names does."""
    named = [
        (c.horizon_camera_id, c.camera_revision)
        for c in reduction.cameras
        if c.camera_revision is not None
    ]
    if not named:
        return {}
    rows = db.execute(
        select(
            HorizonCameraRevision.horizon_camera_id, HorizonCameraRevision.focal_length_u_mm
        ).where(
            or_(
                *(
                    (HorizonCameraRevision.horizon_camera_id == i)
                    & (HorizonCameraRevision.revision == r)
                    for i, r in named
                )
            )
        )
    )
    return {i: u for i, u in rows}


def changed_since(db: Session, reduction: HorizonReduction) -> list[str]:
    """What is in force now that the set was not reduced with: a newer mount calibration,
    a corrected camera, a newer algorithm (empty when nothing has changed)."""
    ids = [c.horizon_camera_id for c in reduction.cameras]
    now = {c.id: c for c in db.scalars(select(HorizonCamera).where(HorizonCamera.id.in_(ids)))}
    focal_u = _focal_u_used(db, reduction)
    out: list[str] = []
    for used in reduction.cameras:
        camera = now[used.horizon_camera_id]
        if camera.mount_calibration_id not in (None, used.mount_calibration_id):
            then = (
                f"calibration {used.mount_calibration_id}"
                if used.mount_calibration_id is not None
                else "the entered mount"
            )
            out.append(
                f"{used.label}: mount calibration {camera.mount_calibration_id} is newer "
                f"than this set's ({then})"
            )
        elif _used_differs(used, camera, reduction.coverage_factor is not None) or (
            used.camera_revision is not None
            and focal_u.get(used.horizon_camera_id) != camera.focal_length_u_mm
        ):
            out.append(
                f"{used.label}: corrected since (now revision {camera.revision}, this set "
                f"used {used.camera_revision or 'the values before revisions'})"
            )
    if reduction.algorithm_version != horizon.ALGORITHM_VERSION:
        out.append(
            f"the reduction is now {horizon.ALGORITHM_VERSION} "
            f"(this set: {reduction.algorithm_version})"
        )
    return out
