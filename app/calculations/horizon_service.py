"""Between the API's horizon shapes and app.reductions.horizon.

A request becomes one :class:`ExposureBatch` and one :func:`reduce_batch` call, however
many exposures it holds: the reduction runs on arrays, never in a loop per exposure.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import ValidationError
from pydantic_core import to_json

from app.calculations.horizon_checks import check_finite, invalid_input
from app.calculations.horizon_schemas import HorizonCameraIn, HorizonReductionRequest
from app.errors import FieldError, InvalidInput, field_path
from app.reductions import horizon
from app.reductions.horizon_records import exposure_records


def to_camera(camera: HorizonCameraIn) -> horizon.HorizonCamera:
    return horizon.HorizonCamera(
        label=camera.label,
        focal_length_mm=camera.focal_length_mm,
        azimuth_deg=camera.mount_deg.azimuth,
        elevation_deg=camera.mount_deg.elevation,
        roll_deg=camera.mount_deg.roll,
        mount_u_arcsec=(None, None, None)
        if camera.mount_u_arcsec is None
        else (
            camera.mount_u_arcsec.azimuth,
            camera.mount_u_arcsec.elevation,
            camera.mount_u_arcsec.roll,
        ),
        focal_length_u_mm=camera.focal_length_u_mm,
    )


def to_batch(request: HorizonReductionRequest) -> horizon.ExposureBatch:
    try:
        return horizon.ExposureBatch.from_exposures(
            [
                horizon.Exposure(
                    id=e.id,
                    points_mm=e.points_mm,
                    altitude_ft=e.altitude_ft,
                    altitude_m=e.altitude_m,
                    heading_deg=e.heading_deg,
                    asp_kappa_deg=e.asp_kappa_deg,
                    altitude_u_ft=e.altitude_u_ft,
                    altitude_u_m=e.altitude_u_m,
                )
                for e in request.exposures
            ]
        )
    except horizon.HorizonInputError as exc:
        raise invalid_input(exc) from exc


def _repeated_ids(request: HorizonReductionRequest) -> list[FieldError]:
    seen: set[str] = set()
    errors: list[FieldError] = []
    for i, exposure in enumerate(request.exposures):
        if exposure.id in seen:
            errors.append(
                FieldError(f"exposures[{i}].id", "unique", f"exposure id {exposure.id!r} repeats")
            )
        seen.add(exposure.id)
    return errors


def reduce(
    cameras: Sequence[horizon.HorizonCamera],
    batch: horizon.ExposureBatch,
    film_orientation: horizon.FilmOrientation,
    *,
    point_u_mm: float = 0.002,
    estimate_dip: bool = False,
    max_tilt_deg: float = 20.0,
    min_point_span_deg: float = 10.0,
    residual_factor: float = 3.0,
    refraction_u: float | None = None,
) -> horizon.HorizonBatchResult:
    """:func:`horizon.reduce_batch`, its refusals as InvalidInput, and so a result that
    is infinite (NaN only says "not computed")."""
    try:
        with np.errstate(all="ignore"):
            result = horizon.reduce_batch(
                cameras,
                batch,
                film_orientation,
                point_u_mm=point_u_mm,
                estimate_dip=estimate_dip,
                max_tilt_deg=max_tilt_deg,
                min_point_span_deg=min_point_span_deg,
                residual_factor=residual_factor,
                refraction_u=refraction_u,
            )
    except horizon.HorizonInputError as exc:
        raise invalid_input(exc) from exc
    check_finite(result)
    return result


def response_records(result: horizon.HorizonBatchResult) -> list[dict[str, Any]]:
    """The result's records, each camera's up vector added (clients calibrate mounts
    from it: u does not depend on the mount)."""
    records: list[dict[str, Any]] = [dict(r) for r in exposure_records(result)]
    for label, camera in result.per_camera.items():
        ups = [None if any(math.isnan(c) for c in row) else row for row in camera.up.tolist()]
        for record, up in zip(records, ups, strict=True):
            record["per_camera"][label]["up"] = up
    return records


def reduce_request(request: HorizonReductionRequest) -> dict[str, Any]:
    """The response as plain JSON values, in HorizonReductionResponse's shape."""
    errors = _repeated_ids(request)
    try:
        batch = to_batch(request)
    except InvalidInput as exc:
        errors += exc.errors
    if errors:
        detail = "; ".join(f"{e.field}: {e.message}" for e in errors[:5])
        raise InvalidInput(detail, errors=errors[:50])
    result = reduce(
        [to_camera(c) for c in request.horizon_cameras],
        batch,
        request.film_orientation,
        point_u_mm=request.point_u_mm,
        estimate_dip=request.estimate_dip,
        max_tilt_deg=request.max_tilt_deg,
        min_point_span_deg=request.min_point_span_deg,
        residual_factor=request.residual_factor,
        refraction_u=request.refraction_k_u,
    )
    return {
        "algorithm_version": result.algorithm_version,
        "film_orientation": result.film_orientation.value,
        "point_u_mm": result.point_u_mm,
        "thresholds": dict(result.thresholds),
        "coverage_factor": result.coverage_factor,
        "refraction_k_u": result.refraction_u,
        "uncertainty_not_stated": list(result.not_stated),
        "exposures": response_records(result),
    }


def parse_request(body: bytes) -> HorizonReductionRequest:
    """The request from raw JSON, or InvalidInput naming each bad field as the API does."""
    try:
        return HorizonReductionRequest.model_validate_json(body)
    except ValidationError as exc:
        errors = [
            FieldError(field_path(e["loc"]) if e["loc"] else "body", e["type"], e["msg"])
            for e in exc.errors(include_url=False)
        ]
        detail = "; ".join(f"{e.field}: {e.message}" for e in errors[:5])
        raise InvalidInput(detail, errors=errors[:50]) from exc


def reduce_json(body: bytes) -> bytes:
    """Parse, reduce and serialise in one go: what a worker thread does for a big body.

    The records are JSON-ready already (the reduction's ``records()``, whose field names
    are the response's); validating them again as models would double the time of a
    flight's response (measured: 0.8 s of 2 s for 20 000 exposures). The tests and the
    schema checks hold the two shapes together.
    """
    return to_json(reduce_request(parse_request(body)))
