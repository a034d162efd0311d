"""Reading flights back: the flight, its reduction, and its exposures with their results.

Results are read as plain columns by ranges of the exposure sequence (a flight is
thousands of exposures: no ORM entities per row, no long IN lists).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.errors import NotFound
from app.horizon.flight_dialect import time_column
from app.horizon.models.flights import (
    HorizonCameraResult,
    HorizonExposure,
    HorizonFlight,
    HorizonPoint,
    HorizonReduction,
    HorizonResult,
    HorizonResultWarning,
)
from app.horizon.schemas.flights import FlightRead, ReductionRead
from app.horizon.service.cameras import camera_body
from app.records import get_or_404
from app.reductions.horizon_records import BUDGET_SOURCES, uncertainty_record

RESULT_COLUMNS = (
    "roll_deg",
    "pitch_deg",
    "tilt_deg",
    "roll_u_arcsec",
    "pitch_u_arcsec",
    "asp_omega_deg",
    "asp_phi_deg",
    "asp_kappa_deg",
    "disagreement_deg",
    "residual_rms_arcsec",
    "dip_arcsec",
    "dip_u_arcsec",
)
CAMERA_COLUMNS = (
    "omega_exact_deg",
    "kappa_exact_deg",
    "omega_paper_deg",
    "kappa_paper_deg",
    "roll_deg",
    "pitch_deg",
    "residual_rms_arcsec",
    "consistency_chi2",
)
BUDGET_COLUMNS = tuple(
    f"{angle}_u_{source}_arcsec" for source in BUDGET_SOURCES for angle in ("roll", "pitch")
)


def get_flight(db: Session, flight_id: int) -> HorizonFlight:
    """A published flight: one an import is still staging does not exist yet."""
    flight = get_or_404(db, HorizonFlight, flight_id, "flight")
    if not flight.published:
        raise NotFound(f"There is no flight with id {flight_id}.")
    return flight


def list_flights(db: Session, camera_id: int, *, limit: int, offset: int) -> list[HorizonFlight]:
    camera_body(db, camera_id)
    query = (
        select(HorizonFlight)
        .where(HorizonFlight.camera_id == camera_id, HorizonFlight.published)
        .order_by(HorizonFlight.flown_on.desc(), HorizonFlight.id.desc())
    )
    return list(db.scalars(query.limit(limit).offset(offset)))


def latest_reduction(db: Session, flight_id: int) -> HorizonReduction | None:
    query = (
        select(HorizonReduction)
        .where(HorizonReduction.flight_id == flight_id, HorizonReduction.published)
        .order_by(HorizonReduction.sequence.desc())
        .limit(1)
    )
    return db.scalar(query)


def latest_reductions(db: Session, flight_ids: Sequence[int]) -> dict[int, HorizonReduction]:
    """Each flight's newest published result set, in one query for a page of flights
    (not one a flight); a flight without one is absent."""
    if not flight_ids:
        return {}
    newest = (
        select(HorizonReduction.flight_id, func.max(HorizonReduction.sequence).label("top"))
        .where(HorizonReduction.flight_id.in_(flight_ids), HorizonReduction.published)
        .group_by(HorizonReduction.flight_id)
        .subquery()
    )
    query = select(HorizonReduction).join(
        newest,
        (HorizonReduction.flight_id == newest.c.flight_id)
        & (HorizonReduction.sequence == newest.c.top),
    )
    return {r.flight_id: r for r in db.scalars(query)}


def read_flight(flight: HorizonFlight, reduction: HorizonReduction | None) -> FlightRead:
    return FlightRead(
        id=flight.id,
        reference=flight.reference,
        camera_id=flight.camera_id,
        label=flight.label,
        flown_on=flight.flown_on,
        film_orientation=flight.film_orientation,
        altitude_unit=flight.altitude_unit,
        exposure_count=flight.exposure_count,
        source_filename=flight.source_filename,
        source_sha256=flight.source_sha256,
        notes=flight.notes,
        extra_columns=flight.extra_columns or [],
        time_column=time_column(flight.extra_columns or []),
        created_by_id=flight.created_by_id,
        created_at=flight.created_at,
        reduction=None if reduction is None else ReductionRead.model_validate(reduction),
    )


def _in_range(first: int, last: int) -> Any:
    return HorizonExposure.sequence.between(first, last)


def exposures(
    db: Session,
    flight: HorizonFlight,
    reduction: HorizonReduction | None,
    first: int,
    last: int,
) -> list[dict[str, Any]]:
    """Exposures ``first`` … ``last`` (sequence numbers, inclusive) with their results, as
    plain values in FlightExposureOut's shape: models per row would cost more than the
    queries (a page is up to thousands of exposures)."""
    base = HorizonExposure.flight_id == flight.id
    rows = db.execute(
        select(
            HorizonExposure.id,
            HorizonExposure.sequence,
            HorizonExposure.frame_id,
            HorizonExposure.source_line,
            HorizonExposure.altitude,
            HorizonExposure.heading_deg,
            HorizonExposure.asp_kappa_deg,
            HorizonExposure.altitude_u,
            HorizonExposure.extra,
        )
        .where(base, _in_range(first, last))
        .order_by(HorizonExposure.sequence)
    ).all()
    labels: dict[int, str] = {}
    if reduction is not None:
        labels = {c.horizon_camera_id: c.label for c in reduction.cameras}
    points: dict[int, dict[str, list[list[float]]]] = defaultdict(dict)
    for exposure_id, camera_id, x, y in db.execute(
        select(
            HorizonPoint.exposure_id,
            HorizonPoint.horizon_camera_id,
            HorizonPoint.x_mm,
            HorizonPoint.y_mm,
        )
        .join(HorizonExposure, HorizonExposure.id == HorizonPoint.exposure_id)
        .where(base, _in_range(first, last))
        .order_by(
            HorizonPoint.exposure_id, HorizonPoint.horizon_camera_id, HorizonPoint.point_index
        )
    ):
        label = labels.get(camera_id, str(camera_id))
        points[exposure_id].setdefault(label, []).append([x, y])
    results = _results(db, reduction, base, first, last) if reduction is not None else {}
    unit = flight.altitude_unit
    return [
        {
            "sequence": sequence,
            "id": frame,
            "source_line": line,
            "altitude_ft": altitude if unit == "ft" else None,
            "altitude_m": altitude if unit == "m" else None,
            "heading_deg": heading,
            "asp_kappa_deg": kappa,
            "altitude_u_ft": altitude_u if unit == "ft" else None,
            "altitude_u_m": altitude_u if unit == "m" else None,
            "extra": extra or {},
            "points_mm": points.get(exposure_id, {}),
            "result": results.get(exposure_id),
        }
        for exposure_id, sequence, frame, line, altitude, heading, kappa, altitude_u, extra in rows
    ]


def _results(
    db: Session, reduction: HorizonReduction, base: Any, first: int, last: int
) -> dict[int, dict[str, Any]]:
    columns = [getattr(HorizonResult, name) for name in RESULT_COLUMNS]
    result_rows = db.execute(
        select(
            HorizonResult.id,
            HorizonResult.exposure_id,
            HorizonExposure.frame_id,
            HorizonResult.vertical_x,
            HorizonResult.vertical_y,
            HorizonResult.vertical_z,
            HorizonResult.dip_estimated,
            *columns,
            *(getattr(HorizonResult, name) for name in BUDGET_COLUMNS),
        )
        .join(HorizonExposure, HorizonExposure.id == HorizonResult.exposure_id)
        .where(HorizonResult.reduction_id == reduction.id, base, _in_range(first, last))
    ).all()
    labels = {c.id: c.label for c in reduction.cameras}
    per_camera: dict[int, dict[str, dict[str, Any]]] = defaultdict(dict)
    camera_columns = [getattr(HorizonCameraResult, name) for name in CAMERA_COLUMNS]
    for row in db.execute(
        select(
            HorizonCameraResult.result_id,
            HorizonCameraResult.reduction_camera_id,
            HorizonCameraResult.n_points,
            HorizonCameraResult.up_x,
            HorizonCameraResult.up_y,
            HorizonCameraResult.up_z,
            *camera_columns,
        )
        .join(HorizonResult, HorizonResult.id == HorizonCameraResult.result_id)
        .join(HorizonExposure, HorizonExposure.id == HorizonResult.exposure_id)
        .where(HorizonResult.reduction_id == reduction.id, base, _in_range(first, last))
    ):
        own: dict[str, Any] = dict(zip(CAMERA_COLUMNS, row[6:], strict=True))
        own["n_points"] = row[2]
        own["up"] = None if row[3] is None else [row[3], row[4], row[5]]
        per_camera[row[0]][labels[row[1]]] = own
    warnings: dict[int, list[dict[str, Any]]] = defaultdict(list)
    for result_id, code, camera, message in db.execute(
        select(
            HorizonResultWarning.result_id,
            HorizonResultWarning.code,
            HorizonResultWarning.camera_label,
            HorizonResultWarning.message,
        )
        .join(HorizonResult, HorizonResult.id == HorizonResultWarning.result_id)
        .join(HorizonExposure, HorizonExposure.id == HorizonResult.exposure_id)
        .where(HorizonResult.reduction_id == reduction.id, base, _in_range(first, last))
        .order_by(HorizonResultWarning.id)
    ):
        warnings[result_id].append({"code": code, "message": message, "camera": camera})
    out: dict[int, dict[str, Any]] = {}
    for row in result_rows:
        result_id, exposure_id, frame, vx, vy, vz, estimated = row[:7]
        width = 7 + len(RESULT_COLUMNS)
        result: dict[str, Any] = dict(zip(RESULT_COLUMNS, row[7:width], strict=True))
        budget = dict(zip(BUDGET_COLUMNS, row[width:], strict=True))
        result |= {
            "id": frame,
            "vertical": None if vx is None else [vx, vy, vz],
            "dip_estimated": estimated,
            "per_camera": per_camera.get(result_id, {}),
            "warnings": warnings.get(result_id, []),
            # Sets reduced before budgets have none (their coverage factor is unknown).
            "uncertainty": None
            if reduction.coverage_factor is None
            else uncertainty_record(
                result["roll_u_arcsec"],
                result["pitch_u_arcsec"],
                {
                    source: (
                        budget[f"roll_u_{source}_arcsec"],
                        budget[f"pitch_u_{source}_arcsec"],
                    )
                    for source in BUDGET_SOURCES
                },
                reduction.coverage_factor,
            ),
        }
        out[exposure_id] = result
    return out


@dataclass(frozen=True)
class Series:
    """Roll and pitch along the flight, for the plot (None where not computed)."""

    sequence: list[int]
    frames: list[str]
    roll_deg: list[float | None]
    pitch_deg: list[float | None]
    disagreement_deg: list[float | None]


def series(db: Session, reduction: HorizonReduction) -> Series:
    rows = db.execute(
        select(
            HorizonExposure.sequence,
            HorizonExposure.frame_id,
            HorizonResult.roll_deg,
            HorizonResult.pitch_deg,
            HorizonResult.disagreement_deg,
        )
        .join(HorizonExposure, HorizonExposure.id == HorizonResult.exposure_id)
        .where(HorizonResult.reduction_id == reduction.id)
        .order_by(HorizonExposure.sequence)
    ).all()
    return Series(
        sequence=[r[0] for r in rows],
        frames=[r[1] for r in rows],
        roll_deg=[r[2] for r in rows],
        pitch_deg=[r[3] for r in rows],
        disagreement_deg=[r[4] for r in rows],
    )


@dataclass(frozen=True)
class WarningCount:
    code: str
    camera: str | None
    exposures: int
    first_frame: str


def warning_counts(db: Session, reduction: HorizonReduction) -> list[WarningCount]:
    rows = db.execute(
        select(
            HorizonResultWarning.code,
            HorizonResultWarning.camera_label,
            func.count(),
            func.min(HorizonExposure.sequence),
        )
        .join(HorizonResult, HorizonResult.id == HorizonResultWarning.result_id)
        .join(HorizonExposure, HorizonExposure.id == HorizonResult.exposure_id)
        .where(HorizonResult.reduction_id == reduction.id)
        .group_by(HorizonResultWarning.code, HorizonResultWarning.camera_label)
        .order_by(func.count().desc())
    ).all()
    first = {r[3] for r in rows}
    frames = dict(
        db.execute(
            select(HorizonExposure.sequence, HorizonExposure.frame_id).where(
                HorizonExposure.flight_id == reduction.flight_id,
                HorizonExposure.sequence.in_(first),
            )
        ).all()
    )
    return [WarningCount(r[0], r[1], int(r[2]), frames.get(r[3], "")) for r in rows]


def per_camera_summary(db: Session, reduction: HorizonReduction) -> dict[str, dict[str, Any]]:
    """Per camera: exposures with a result of its own, and the rms difference between its
    roll and pitch and the combined ones."""
    out: dict[str, dict[str, Any]] = {}
    for camera in reduction.cameras:
        row = db.execute(
            select(
                func.count(HorizonCameraResult.roll_deg),
                func.avg(
                    (HorizonCameraResult.roll_deg - HorizonResult.roll_deg)
                    * (HorizonCameraResult.roll_deg - HorizonResult.roll_deg)
                ),
                func.avg(
                    (HorizonCameraResult.pitch_deg - HorizonResult.pitch_deg)
                    * (HorizonCameraResult.pitch_deg - HorizonResult.pitch_deg)
                ),
            )
            .join(HorizonResult, HorizonResult.id == HorizonCameraResult.result_id)
            .where(HorizonCameraResult.reduction_camera_id == camera.id)
        ).one()
        out[camera.label] = {
            "exposures": int(row[0]),
            "roll_rms_deg": None if row[1] is None else math.sqrt(float(row[1])),
            "pitch_rms_deg": None if row[2] is None else math.sqrt(float(row[2])),
        }
    return out


@dataclass(frozen=True)
class UncertaintySummary:
    """The set's uncertainty over the flight: the largest expanded uncertainties (k as
    stored), the mean of each budget line, and what was not stated."""

    coverage_factor: float
    roll_expanded_max_arcsec: float | None
    pitch_expanded_max_arcsec: float | None
    lines: list[tuple[str, float | None, float | None]]
    roll_dominant: str | None
    pitch_dominant: str | None
    not_stated: list[str]


def uncertainty_summary(db: Session, reduction: HorizonReduction) -> UncertaintySummary | None:
    """None for a set reduced before budgets."""
    if reduction.coverage_factor is None:
        return None
    k = reduction.coverage_factor
    columns: list[Any] = [
        func.max(HorizonResult.roll_u_arcsec),
        func.max(HorizonResult.pitch_u_arcsec),
    ]
    columns += [func.avg(getattr(HorizonResult, name)) for name in BUDGET_COLUMNS]
    row = db.execute(select(*columns).where(HorizonResult.reduction_id == reduction.id)).one()
    means = [None if v is None else float(v) for v in row[2:]]
    lines = [(source, means[2 * i], means[2 * i + 1]) for i, source in enumerate(BUDGET_SOURCES)]

    def dominant(index: int) -> str | None:
        known = [(line[index], line[0]) for line in lines if line[index] is not None]
        return max(known)[1] if known else None

    return UncertaintySummary(
        coverage_factor=k,
        roll_expanded_max_arcsec=None if row[0] is None else k * float(row[0]),
        pitch_expanded_max_arcsec=None if row[1] is None else k * float(row[1]),
        lines=lines,
        roll_dominant=dominant(1),
        pitch_dominant=dominant(2),
        not_stated=list(reduction.not_stated or []),
    )


def exposure_times(db: Session, flight: HorizonFlight) -> list[str | None] | None:
    """Each exposure's time as the file wrote it (its time column), in flight order, for
    a plot against time; None when the file had no time column."""
    column = time_column(flight.extra_columns or [])
    if column is None:
        return None
    rows = db.execute(
        select(HorizonExposure.extra)
        .where(HorizonExposure.flight_id == flight.id)
        .order_by(HorizonExposure.sequence)
    ).scalars()
    return [None if extra is None else extra.get(column) for extra in rows]
