"""Writing a reduced flight: the flight, its exposures and points, the reduction with the
mounts it used, and every result, by bulk inserts (app.horizon.service.store_rows).

An import is whole or absent without holding the write lock for its length (on SQLite one
long write transaction would stop every other writer of the lab): the flight is staged
unpublished, chunk by chunk in short transactions (``begin_staging``, ``stage_chunk``),
then published in one short transaction (``publish``). Readers see published flights
only; a failed or abandoned import's staging is deleted (app.horizon.service.staging). A stored
flight reduced again stages its new result set alike (``begin_result_set``,
``stage_results``; app.horizon.service.reducer publishes it).
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass

from sqlalchemy.orm import Session

from app.audit.service import record_event, snapshot
from app.auth.principal import Principal
from app.horizon.flight_csv import FlightFile
from app.horizon.models.cameras import HorizonCamera
from app.horizon.models.flights import (
    HorizonFlight,
    HorizonReduction,
    HorizonReductionCamera,
)
from app.horizon.service.store_rows import insert_exposures, insert_points, insert_result_rows
from app.records import flush_or_conflict
from app.reductions import horizon


@dataclass(frozen=True)
class FlightDetails:
    """What the person importing said about the flight, and where it came from."""

    camera_id: int
    label: str
    flown_on: dt.date
    film_orientation: str
    point_u_mm: float
    estimate_dip: bool
    source_filename: str
    source_sha256: str
    notes: str = ""
    refraction_k_u: float | None = None


def reduction_inputs_sha256(
    details: FlightDetails, cameras: Sequence[HorizonCamera], thresholds: dict[str, float]
) -> str:
    """Two reductions with the same digest had the same file, mounts and settings."""
    canonical = json.dumps(
        {
            "algorithm_version": horizon.ALGORITHM_VERSION,
            "source_sha256": details.source_sha256,
            "film_orientation": details.film_orientation,
            "point_u_mm": details.point_u_mm,
            "estimate_dip": details.estimate_dip,
            "thresholds": thresholds,
            "refraction_k_u": details.refraction_k_u,
            "cameras": [
                [
                    c.label,
                    c.focal_length_mm,
                    c.mount_azimuth_deg,
                    c.mount_elevation_deg,
                    c.mount_roll_deg,
                    c.mount_azimuth_u_arcsec,
                    c.mount_elevation_u_arcsec,
                    c.mount_roll_u_arcsec,
                ]
                for c in cameras
            ],
        },
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(canonical.encode()).hexdigest()


@dataclass
class Staging:
    """A flight being written in chunks, unpublished: its rows are invisible to readers
    (they reach exposures and results only through a published flight) and are deleted
    should the import fail. ``exposures`` counts what is stored so far."""

    flight_id: int
    reduction_id: int
    used: list[tuple[int, str]]
    exposures: int = 0


def begin_staging(
    db: Session,
    actor: Principal,
    details: FlightDetails,
    first: FlightFile,
    cameras: Sequence[HorizonCamera],
    result: horizon.HorizonBatchResult,
) -> Staging:
    """The unpublished flight and its first result set, without exposures yet; ``first``
    (the first chunk, whose header every chunk shares) gives the altitude unit and the
    extra columns, ``result`` (it reduced) the reduction's settings, the same for every
    chunk."""
    flight = HorizonFlight(
        camera_id=details.camera_id,
        label=details.label,
        flown_on=details.flown_on,
        film_orientation=details.film_orientation,
        altitude_unit=first.altitude_unit,
        exposure_count=0,
        source_filename=details.source_filename,
        source_sha256=details.source_sha256,
        notes=details.notes,
        extra_columns=first.extra_columns or None,
        created_by_id=actor.user_id,
        published=False,
    )
    db.add(flight)
    db.flush()
    reduction, used = _new_reduction(db, actor, flight.id, 1, details, cameras, result)
    return Staging(flight.id, reduction.id, [(u.id, u.label) for u in used])


def stage_chunk(
    db: Session,
    staging: Staging,
    parsed: FlightFile,
    cameras: Sequence[HorizonCamera],
    result: horizon.HorizonBatchResult,
) -> None:
    """The next exposures of a staged flight, with their points and results, in the
    caller's (short) transaction; ``result`` is ``parsed`` reduced."""
    exposure_ids = insert_exposures(db, staging.flight_id, parsed, staging.exposures)
    insert_points(db, parsed, cameras, exposure_ids)
    insert_result_rows(db, staging.reduction_id, staging.used, exposure_ids, result)
    staging.exposures += len(exposure_ids)


def publish(db: Session, actor: Principal, staging: Staging) -> HorizonFlight:
    """Make the staged flight visible, whole, in one short write; audited."""
    flight = db.get(HorizonFlight, staging.flight_id)
    reduction = db.get(HorizonReduction, staging.reduction_id)
    assert flight is not None and reduction is not None and not flight.published
    flight.exposure_count = staging.exposures
    flight.published = True
    db.flush()
    record_event(
        db,
        actor,
        "create",
        "horizon_flight",
        flight.id,
        after={
            **snapshot(flight),
            "reduction_id": reduction.id,
            "algorithm_version": reduction.algorithm_version,
            "inputs_sha256": reduction.inputs_sha256,
        },
    )
    return flight


def store_flight(
    db: Session,
    actor: Principal,
    details: FlightDetails,
    parsed: FlightFile,
    cameras: Sequence[HorizonCamera],
    result: horizon.HorizonBatchResult,
) -> HorizonFlight:
    """A whole flight in the caller's one transaction (small flights, tests)."""
    staging = begin_staging(db, actor, details, parsed, cameras, result)
    stage_chunk(db, staging, parsed, cameras, result)
    return publish(db, actor, staging)


def begin_result_set(
    db: Session,
    actor: Principal,
    flight_id: int,
    placeholder: int,
    details: FlightDetails,
    cameras: Sequence[HorizonCamera],
    result: horizon.HorizonBatchResult,
    *,
    reason: str,
) -> tuple[int, list[tuple[int, str]]]:
    """A stored flight's next result set, unpublished and without results yet, numbered
    ``placeholder`` until it is published; its id and its cameras' (id, label), in the
    order given. ``result`` (a first chunk reduced) gives the settings, every chunk's."""
    reduction, used = _new_reduction(
        db, actor, flight_id, placeholder, details, cameras, result, reason=reason, published=False
    )
    return reduction.id, [(u.id, u.label) for u in used]


def stage_results(
    db: Session,
    reduction_id: int,
    used: Sequence[tuple[int, str]],
    exposure_ids: list[int],
    result: horizon.HorizonBatchResult,
) -> None:
    """The results of ``exposure_ids`` (``result``, in their order) into a staged set;
    ``used``: the set's cameras (id, label) that ``result`` has."""
    insert_result_rows(db, reduction_id, used, exposure_ids, result)


def _new_reduction(
    db: Session,
    actor: Principal,
    flight_id: int,
    sequence: int,
    details: FlightDetails,
    cameras: Sequence[HorizonCamera],
    result: horizon.HorizonBatchResult,
    *,
    reason: str | None = None,
    published: bool = True,
) -> tuple[HorizonReduction, list[HorizonReductionCamera]]:
    thresholds = {k: float(v) for k, v in result.thresholds.items()}
    reduction = HorizonReduction(
        flight_id=flight_id,
        sequence=sequence,
        algorithm_version=result.algorithm_version,
        inputs_sha256=reduction_inputs_sha256(details, cameras, thresholds),
        point_u_mm=result.point_u_mm,
        estimate_dip=details.estimate_dip,
        thresholds=thresholds,
        refraction_k_u=result.refraction_u,
        coverage_factor=result.coverage_factor,
        not_stated=list(result.not_stated),
        reason=reason,
        created_by_id=actor.user_id,
        published=published,
    )
    db.add(reduction)
    flush_or_conflict(db, f"The flight got result set {sequence} meanwhile: retry.")
    used = [
        HorizonReductionCamera(
            reduction_id=reduction.id,
            horizon_camera_id=c.id,
            position=k,
            label=c.label,
            focal_length_mm=c.focal_length_mm,
            azimuth_deg=c.mount_azimuth_deg,
            elevation_deg=c.mount_elevation_deg,
            roll_deg=c.mount_roll_deg,
            azimuth_u_arcsec=c.mount_azimuth_u_arcsec,
            elevation_u_arcsec=c.mount_elevation_u_arcsec,
            roll_u_arcsec=c.mount_roll_u_arcsec,
            focal_length_u_mm=c.focal_length_u_mm,
            mount_calibration_id=c.mount_calibration_id,
            camera_revision=c.revision,
        )
        for k, c in enumerate(cameras)
    ]
    db.add_all(used)
    db.flush()
    return reduction, used
