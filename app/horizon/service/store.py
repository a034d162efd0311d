"""Writing a reduced flight: the flight, its exposures and points, the reduction with the
mounts it used, and every result, by bulk inserts.

An import is whole or absent without holding the write lock for its length (on SQLite one
long write transaction would stop every other writer of the lab): the flight is staged
unpublished, chunk by chunk in short transactions (``begin_staging``, ``stage_chunk``),
then published in one short transaction (``publish``). Readers see published flights
only; a failed or abandoned import's staging is deleted (app.horizon.staging). A stored
flight reduced again stages its new result set alike (``begin_result_set``,
``stage_results``; app.horizon.reducer publishes it).
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sqlalchemy import Table
from sqlalchemy.orm import Session

from app.audit.service import record_event, snapshot
from app.auth.principal import Principal
from app.db import Base
from app.horizon.flight_csv import FlightFile
from app.horizon.models.cameras import HorizonCamera
from app.horizon.models.flights import (
    HorizonCameraResult,
    HorizonExposure,
    HorizonFlight,
    HorizonPoint,
    HorizonReduction,
    HorizonReductionCamera,
    HorizonResult,
    HorizonResultWarning,
)
from app.horizon.service.bulk import allocate_ids, insert_rows
from app.records import flush_or_conflict
from app.reductions import horizon

FloatArray = NDArray[np.float64]
CAMERA_RESULT_COLUMNS = (
    "omega_exact_deg",
    "kappa_exact_deg",
    "omega_paper_deg",
    "kappa_paper_deg",
    "roll_deg",
    "pitch_deg",
    "residual_rms_arcsec",
    "consistency_chi2",
)
BUDGET_SOURCES = ("film", "mount", "focal_length", "height", "refraction")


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


def _nullable(values: FloatArray) -> list[float | None]:
    """NaN (not computed, not given) as NULL; vectorised, these are long columns."""
    out: list[float | None] = values.tolist()
    if np.isnan(values).any():
        out = [None if v is None or math.isnan(v) else v for v in out]
    return out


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
    exposure_ids = _insert_exposures(db, staging.flight_id, parsed, staging.exposures)
    _insert_points(db, parsed, cameras, exposure_ids)
    _insert_result_rows(db, staging.reduction_id, staging.used, exposure_ids, result)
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
    _insert_result_rows(db, reduction_id, used, exposure_ids, result)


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


def _insert_result_rows(
    db: Session,
    reduction_id: int,
    used: Sequence[tuple[int, str]],
    exposure_ids: list[int],
    result: horizon.HorizonBatchResult,
) -> None:
    result_ids = _insert_results(db, reduction_id, exposure_ids, result)
    _insert_camera_results(db, result_ids, used, result)
    _insert_warnings(db, result_ids, result)


def _table(model: type[Base]) -> Table:
    table = model.__table__
    assert isinstance(table, Table)
    return table


def _insert_columns(
    db: Session,
    model: type[Base],
    columns: Mapping[str, Sequence[Any]],
    ids: Sequence[int] | None = None,
) -> None:
    """Insert the rows whose columns are given as equally long sequences; with ``ids``
    as their primary keys, else numbered by the database."""
    if ids is None:
        insert_rows(db, _table(model), list(columns), zip(*columns.values(), strict=True))
        return
    names = ["id", *columns]
    insert_rows(db, _table(model), names, zip(ids, *columns.values(), strict=True))


def _insert_exposures(
    db: Session, flight_id: int, parsed: FlightFile, before: int = 0
) -> list[int]:
    """``parsed``'s exposures, numbered on from the ``before`` already stored."""
    n = len(parsed)
    ids = allocate_ids(db, _table(HorizonExposure), n)
    columns: dict[str, Sequence[Any]] = {
        "flight_id": [flight_id] * n,
        "sequence": range(before + 1, before + n + 1),
        "frame_id": parsed.frames,
        "source_line": parsed.lines,
        "altitude": _nullable(parsed.altitude),
        "heading_deg": _nullable(parsed.heading_deg),
        "asp_kappa_deg": _nullable(parsed.asp_kappa_deg),
        "altitude_u": _nullable(parsed.altitude_u),
        # Through the driver, so as JSON text (the ORM reads it back as a dict).
        "extra": [json.dumps(e, ensure_ascii=False) for e in parsed.extra]
        if parsed.extra_columns
        else [None] * n,
    }
    _insert_columns(db, HorizonExposure, columns, ids)
    return ids


def _insert_points(
    db: Session, parsed: FlightFile, cameras: Sequence[HorizonCamera], exposure_ids: list[int]
) -> None:
    by_label = {c.label: c.id for c in cameras}
    ids = np.asarray(exposure_ids)
    exposure_col: list[int] = []
    camera_col: list[int] = []
    index_col: list[int] = []
    x_col: list[float] = []
    y_col: list[float] = []
    for label, points in parsed.points_mm.items():
        exposure, index = np.nonzero(~np.isnan(points[:, :, 0]))
        exposure_col += ids[exposure].tolist()
        camera_col += [by_label[label]] * len(exposure)
        index_col += index.tolist()
        x_col += points[exposure, index, 0].tolist()
        y_col += points[exposure, index, 1].tolist()
    columns: dict[str, Sequence[Any]] = {
        "exposure_id": exposure_col,
        "horizon_camera_id": camera_col,
        "point_index": index_col,
        "x_mm": x_col,
        "y_mm": y_col,
    }
    _insert_columns(db, HorizonPoint, columns)


def _insert_results(
    db: Session, reduction_id: int, exposure_ids: list[int], result: horizon.HorizonBatchResult
) -> list[int]:
    n = len(exposure_ids)
    ids = allocate_ids(db, _table(HorizonResult), n)
    columns: dict[str, Sequence[Any]] = {
        "reduction_id": [reduction_id] * n,
        "exposure_id": exposure_ids,
        "roll_deg": _nullable(result.roll_deg),
        "pitch_deg": _nullable(result.pitch_deg),
        "tilt_deg": _nullable(result.tilt_deg),
        "vertical_x": _nullable(result.vertical[:, 0]),
        "vertical_y": _nullable(result.vertical[:, 1]),
        "vertical_z": _nullable(result.vertical[:, 2]),
        "roll_u_arcsec": _nullable(result.roll_u_arcsec),
        "pitch_u_arcsec": _nullable(result.pitch_u_arcsec),
        "asp_omega_deg": _nullable(result.asp_omega_deg),
        "asp_phi_deg": _nullable(result.asp_phi_deg),
        "asp_kappa_deg": _nullable(result.asp_kappa_deg),
        "disagreement_deg": _nullable(result.disagreement_deg),
        "residual_rms_arcsec": _nullable(result.residual_rms_arcsec),
        "dip_arcsec": _nullable(result.dip_arcsec),
        "dip_u_arcsec": _nullable(result.dip_u_arcsec),
        "dip_estimated": [bool(v) for v in result.dip_estimated.tolist()],
        "n_points": result.n_points.tolist(),
    }
    for source in BUDGET_SOURCES:
        columns[f"roll_u_{source}_arcsec"] = _nullable(result.budget_roll_arcsec[source])
        columns[f"pitch_u_{source}_arcsec"] = _nullable(result.budget_pitch_arcsec[source])
    _insert_columns(db, HorizonResult, columns, ids)
    return ids


def _insert_camera_results(
    db: Session,
    result_ids: list[int],
    used: Sequence[tuple[int, str]],
    result: horizon.HorizonBatchResult,
) -> None:
    columns: dict[str, list[Any]] = {
        name: []
        for name in (
            "result_id",
            "reduction_camera_id",
            "n_points",
            *CAMERA_RESULT_COLUMNS,
            "up_x",
            "up_y",
            "up_z",
        )
    }
    ids = np.asarray(result_ids)
    for camera_id, label in used:
        own = result.per_camera[label]
        present = np.flatnonzero(own.n_points > 0)
        columns["result_id"] += ids[present].tolist()
        columns["reduction_camera_id"] += [camera_id] * len(present)
        columns["n_points"] += own.n_points[present].tolist()
        for name in CAMERA_RESULT_COLUMNS:
            columns[name] += _nullable(getattr(own, name)[present])
        for k, axis in enumerate("xyz"):
            columns[f"up_{axis}"] += _nullable(own.up[present, k])
    _insert_columns(db, HorizonCameraResult, columns)


def _insert_warnings(
    db: Session, result_ids: list[int], result: horizon.HorizonBatchResult
) -> None:
    found = [
        (result_ids[i], str(w.code), w.camera, w.message)
        for i, warnings in enumerate(result.warnings)
        for w in warnings
    ]
    columns: dict[str, Sequence[Any]] = {
        "result_id": [f[0] for f in found],
        "code": [f[1] for f in found],
        "camera_label": [f[2] for f in found],
        "message": [f[3] for f in found],
    }
    _insert_columns(db, HorizonResultWarning, columns)
