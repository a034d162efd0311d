"""A result set read along the flight (app.horizon.flight_series): what the plot draws
and the report states, from one read so the two cannot disagree.

Read as plain columns (a flight is tens of thousands of exposures), in flight order.
"""

from __future__ import annotations

import math

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.horizon.flight_dialect import time_column
from app.horizon.flight_series import FlightSeries, FloatArray, seconds_along
from app.horizon.models.flights import (
    HorizonCameraResult,
    HorizonExposure,
    HorizonFlight,
    HorizonReduction,
    HorizonResult,
    HorizonResultWarning,
)


def _floats(values: list[float | None]) -> FloatArray:
    return np.asarray([math.nan if v is None else v for v in values], dtype=np.float64)


def load_series(
    db: Session,
    reduction: HorizonReduction,
    *,
    per_camera: bool = False,
    time_s: FloatArray | None = None,
) -> FlightSeries:
    """The set's figures along the flight; each camera's own roll and pitch on request.
    Along time when ``time_s`` is given or the flight's file had a time column that reads
    as times throughout (:func:`seconds_along`), else along the frames."""
    rows = db.execute(
        select(
            HorizonExposure.sequence,
            HorizonExposure.frame_id,
            HorizonResult.id,
            HorizonResult.tilt_deg,
            HorizonResult.roll_deg,
            HorizonResult.pitch_deg,
            HorizonResult.disagreement_deg,
            HorizonResult.roll_u_arcsec,
            HorizonResult.pitch_u_arcsec,
            HorizonExposure.extra,
        )
        .join(HorizonExposure, HorizonExposure.id == HorizonResult.exposure_id)
        .where(HorizonResult.reduction_id == reduction.id)
        .order_by(HorizonExposure.sequence)
    ).all()
    columns = list(zip(*rows, strict=True)) if rows else [()] * 10
    flight = db.get(HorizonFlight, reduction.flight_id)
    column = time_column((flight.extra_columns if flight else None) or [])
    if time_s is None and column is not None:
        time_s = seconds_along([None if e is None else e.get(column) for e in columns[9]])
    result_ids = list(columns[2])
    warned_ids = set(
        db.scalars(
            select(HorizonResultWarning.result_id)
            .join(HorizonResult, HorizonResult.id == HorizonResultWarning.result_id)
            .where(HorizonResult.reduction_id == reduction.id)
            .distinct()
        )
    )
    cameras: dict[str, tuple[FloatArray, FloatArray]] = {}
    if per_camera:
        position = {rid: k for k, rid in enumerate(result_ids)}
        for camera in reduction.cameras:
            roll = np.full(len(rows), np.nan)
            pitch = np.full(len(rows), np.nan)
            for rid, r, p in db.execute(
                select(
                    HorizonCameraResult.result_id,
                    HorizonCameraResult.roll_deg,
                    HorizonCameraResult.pitch_deg,
                ).where(HorizonCameraResult.reduction_camera_id == camera.id)
            ):
                k = position.get(rid)
                if k is not None:
                    roll[k] = math.nan if r is None else r
                    pitch[k] = math.nan if p is None else p
            cameras[camera.label] = (roll, pitch)
    return FlightSeries(
        sequence=np.asarray(columns[0], dtype=np.int64),
        frames=[str(f) for f in columns[1]],
        tilt_deg=_floats(list(columns[3])),
        roll_deg=_floats(list(columns[4])),
        pitch_deg=_floats(list(columns[5])),
        disagreement_deg=_floats(list(columns[6])),
        roll_u_arcsec=_floats(list(columns[7])),
        pitch_u_arcsec=_floats(list(columns[8])),
        warned=np.asarray([rid in warned_ids for rid in result_ids], dtype=np.bool_),
        time_s=time_s,
        per_camera=cameras,
    )
