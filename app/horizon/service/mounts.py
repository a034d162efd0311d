"""Mount calibration: solve a horizon camera's mount from exposures of known vertical,
store it with its residuals; a second person's acceptance makes it the camera's mount
(app.horizon.service.mount_reviews)."""

from __future__ import annotations

import hashlib
import json
import math
import re

import numpy as np
from numpy.typing import NDArray
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.audit.service import record_event, snapshot
from app.auth.principal import Principal
from app.calculations.horizon_checks import invalid_input
from app.errors import Conflict, FieldError, InvalidInput, NotFound
from app.horizon.models.cameras import (
    HorizonCamera,
    HorizonMountCalibration,
    HorizonMountExposure,
    HorizonMountPoint,
)
from app.horizon.models.reviews import HorizonMountAcceptance
from app.horizon.schemas.cameras import (
    MountCalibrationCreate,
    MountCalibrationRead,
    MountExposureOut,
    MountOut,
)
from app.horizon.service.cameras import get_horizon_camera
from app.reductions import horizon

FloatArray = NDArray[np.float64]

_POINTS_FIELD = re.compile(r"^(exposures\[\d+\]\.points_mm)\.[^\[]+")
_PAIR_FIELD = re.compile(r"^(vertical_in_mapping_c|up_in_camera_h)\[(\d+)\]$")


def _nan_to_none(value: float) -> float | None:
    return None if math.isnan(value) else value


def measured_up_vectors(camera: HorizonCamera, data: MountCalibrationCreate) -> FloatArray:
    """u_k in H for every exposure, from its points, in one reduction over all of them.

    u does not depend on the mount, so a neutral one is used (α = 90°, ω = κ = 0, which
    puts H's up on C's up): the fit then works near the level, whatever the camera's
    present mount, which may be a rough nominal one.
    """
    n = len(data.exposures)
    width = max(len(e.points_mm) for e in data.exposures)
    points = np.full((n, width, 2), np.nan)
    altitude_m = np.empty(n)
    for i, exposure in enumerate(data.exposures):
        points[i, : len(exposure.points_mm)] = exposure.points_mm
        altitude_m[i] = (
            exposure.altitude_m
            if exposure.altitude_m is not None
            else float(exposure.altitude_ft or 0.0) * horizon.METRES_PER_FOOT
        )
    label = camera.label
    batch = horizon.ExposureBatch(
        ids=tuple(e.id for e in data.exposures),
        altitude_m=altitude_m,
        heading_deg=np.full(n, np.nan),
        asp_kappa_deg=np.full(n, np.nan),
        points_mm={label: points},
    )
    neutral = horizon.HorizonCamera(label, camera.focal_length_mm, 90.0, 0.0, 0.0)
    try:
        result = horizon.reduce_batch([neutral], batch, data.film_orientation)
    except horizon.HorizonInputError as exc:
        raise _renamed(exc) from exc
    up: FloatArray = result.per_camera[label].up
    bad = np.flatnonzero(~np.all(np.isfinite(up), axis=1))
    if bad.size:
        raise InvalidInput(
            "some exposures give no horizon",
            errors=[
                FieldError(
                    f"exposures[{i}].points_mm",
                    "determined",
                    "these points do not determine the horizon (coincident points?)",
                )
                for i in bad[:50].tolist()
            ],
        )
    return up


def _renamed(exc: horizon.HorizonInputError) -> InvalidInput:
    """The reduction names points per camera label; this body has one list per exposure."""
    renamed = horizon.HorizonInputError(
        exc.field,
        exc.message,
        errors=[(_POINTS_FIELD.sub(r"\1", f), m) for f, m in exc.errors],
    )
    return invalid_input(renamed)


def known_verticals(data: MountCalibrationCreate) -> FloatArray:
    rows: list[list[float]] = []
    for exposure in data.exposures:
        if exposure.vertical is not None:
            rows.append(list(exposure.vertical))
        else:
            # The schema admits an exposure only with both angles or the vertical.
            assert exposure.roll_deg is not None and exposure.pitch_deg is not None
            v = horizon.vertical_from_roll_pitch(exposure.roll_deg, exposure.pitch_deg)
            rows.append([float(c) for c in np.asarray(v).reshape(3)])
    return np.asarray(rows, dtype=np.float64)


def _solve(up: FloatArray, vertical: FloatArray) -> horizon.MountCalibration:
    try:
        return horizon.calibrate_mount(up, vertical)
    except horizon.HorizonInputError as exc:
        errors = []
        for field, message in exc.errors:
            match = _PAIR_FIELD.match(field)
            if match is None:
                errors.append(FieldError("exposures", "spread", message))
            elif match[1] == "vertical_in_mapping_c":
                errors.append(FieldError(f"exposures[{match[2]}].vertical", "vertical", message))
            else:
                errors.append(FieldError(f"exposures[{match[2]}].points_mm", "up", message))
        raise InvalidInput("; ".join(e.message for e in errors), errors=errors) from exc


def inputs_sha256(data: MountCalibrationCreate, focal_length_mm: float) -> str:
    canonical = json.dumps(
        {
            "algorithm_version": horizon.ALGORITHM_VERSION,
            "focal_length_mm": focal_length_mm,
            "inputs": data.model_dump(mode="json"),
        },
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return hashlib.sha256(canonical.encode()).hexdigest()


def create_mount_calibration(
    db: Session,
    actor: Principal,
    camera_id: int,
    horizon_camera_id: int,
    data: MountCalibrationCreate,
) -> HorizonMountCalibration:
    """Solve the mount and store the calibration with every exposure (audited). It
    becomes the camera's mount when a second person accepts it
    (app.horizon.service.mount_reviews)."""
    camera = get_horizon_camera(db, camera_id, horizon_camera_id, for_update=True)
    if camera.retired_at is not None:
        raise Conflict(f"Horizon camera {camera.label!r} is retired: it takes no calibration.")
    up = measured_up_vectors(camera, data)
    vertical = known_verticals(data)
    fit = _solve(up, vertical)
    unit_vertical = vertical / np.linalg.norm(vertical, axis=1)[:, None]
    record = HorizonMountCalibration(
        horizon_camera_id=camera.id,
        calibrated_on=data.calibrated_on,
        method=data.method,
        film_orientation=data.film_orientation.value,
        focal_length_mm=camera.focal_length_mm,
        azimuth_deg=fit.azimuth_deg,
        elevation_deg=fit.elevation_deg,
        roll_deg=fit.roll_deg,
        azimuth_u_arcsec=_nan_to_none(fit.azimuth_u_arcsec),
        elevation_u_arcsec=_nan_to_none(fit.elevation_u_arcsec),
        roll_u_arcsec=_nan_to_none(fit.roll_u_arcsec),
        residual_rms_arcsec=fit.rms_arcsec,
        spread_deg=fit.spread_deg,
        warnings=list(fit.warnings),
        algorithm_version=horizon.ALGORITHM_VERSION,
        inputs_sha256=inputs_sha256(data, camera.focal_length_mm),
        notes=data.notes,
        created_by_id=actor.user_id,
    )
    for k, exposure in enumerate(data.exposures):
        record.exposures.append(
            HorizonMountExposure(
                sequence=k + 1,
                frame_id=exposure.id,
                altitude_ft=exposure.altitude_ft,
                altitude_m=exposure.altitude_m,
                roll_deg=exposure.roll_deg,
                pitch_deg=exposure.pitch_deg,
                vertical_x=float(unit_vertical[k, 0]),
                vertical_y=float(unit_vertical[k, 1]),
                vertical_z=float(unit_vertical[k, 2]),
                up_x=float(up[k, 0]),
                up_y=float(up[k, 1]),
                up_z=float(up[k, 2]),
                residual_arcsec=float(fit.residuals_arcsec[k]),
                points=[
                    HorizonMountPoint(point_index=j, x_mm=x, y_mm=y)
                    for j, (x, y) in enumerate(exposure.points_mm)
                ],
            )
        )
    db.add(record)
    db.flush()
    record_event(
        db,
        actor,
        "create",
        "horizon_mount_calibration",
        record.id,
        after={**snapshot(record), "exposure_count": len(data.exposures)},
    )
    return record


def list_mount_calibrations(
    db: Session, camera_id: int, horizon_camera_id: int
) -> list[HorizonMountCalibration]:
    get_horizon_camera(db, camera_id, horizon_camera_id)
    query = (
        select(HorizonMountCalibration)
        .where(HorizonMountCalibration.horizon_camera_id == horizon_camera_id)
        .order_by(HorizonMountCalibration.calibrated_on.desc(), HorizonMountCalibration.id.desc())
    )
    return list(db.scalars(query))


def get_mount_calibration(
    db: Session, camera_id: int, horizon_camera_id: int, calibration_id: int
) -> HorizonMountCalibration:
    get_horizon_camera(db, camera_id, horizon_camera_id)
    found = db.scalar(
        select(HorizonMountCalibration).where(
            HorizonMountCalibration.id == calibration_id,
            HorizonMountCalibration.horizon_camera_id == horizon_camera_id,
        )
    )
    if found is None:
        raise NotFound(
            f"Horizon camera {horizon_camera_id} has no mount calibration {calibration_id}."
        )
    return found


def read_mount_calibration(
    record: HorizonMountCalibration,
    current_id: int | None,
    acceptance: HorizonMountAcceptance | None = None,
) -> MountCalibrationRead:
    return MountCalibrationRead(
        id=record.id,
        horizon_camera_id=record.horizon_camera_id,
        calibrated_on=record.calibrated_on,
        method=record.method,
        film_orientation=record.film_orientation,
        focal_length_mm=record.focal_length_mm,
        mount_deg=MountOut(
            azimuth=record.azimuth_deg, elevation=record.elevation_deg, roll=record.roll_deg
        ),
        mount_u_arcsec=MountOut(
            azimuth=record.azimuth_u_arcsec,
            elevation=record.elevation_u_arcsec,
            roll=record.roll_u_arcsec,
        ),
        residual_rms_arcsec=record.residual_rms_arcsec,
        spread_deg=record.spread_deg,
        warnings=record.warnings,
        algorithm_version=record.algorithm_version,
        inputs_sha256=record.inputs_sha256,
        notes=record.notes,
        created_by_id=record.created_by_id,
        created_at=record.created_at,
        current=record.id == current_id,
        accepted=acceptance is not None,
        accepted_by_id=None if acceptance is None else acceptance.accepted_by_id,
        accepted_at=None if acceptance is None else acceptance.created_at,
        exposures=[
            MountExposureOut(
                id=e.frame_id,
                altitude_ft=e.altitude_ft,
                altitude_m=e.altitude_m,
                roll_deg=e.roll_deg,
                pitch_deg=e.pitch_deg,
                vertical=[e.vertical_x, e.vertical_y, e.vertical_z],
                up=[e.up_x, e.up_y, e.up_z],
                residual_arcsec=e.residual_arcsec,
                points_mm=[[p.x_mm, p.y_mm] for p in e.points],
            )
            for e in record.exposures
        ],
    )
