"""The horizon reduction's results as the REST API's JSON records: one dict per exposure in
the response's field names, None where the reduction gives NaN."""

from __future__ import annotations

import math
from typing import TypedDict

from app.reductions import horizon
from app.reductions.horizon.types import FloatArray


class PerCameraRecord(TypedDict):
    """One camera's results of one exposure in :func:`exposure_records`."""

    n_points: int
    omega_exact_deg: float | None
    kappa_exact_deg: float | None
    omega_paper_deg: float | None
    kappa_paper_deg: float | None
    roll_deg: float | None
    pitch_deg: float | None
    residual_rms_arcsec: float | None


class WarningRecord(TypedDict):
    code: str
    message: str
    camera: str | None


class ExposureRecord(TypedDict):
    """One exposure's results as plain JSON values (None where NaN)."""

    id: str
    roll_deg: float | None
    pitch_deg: float | None
    tilt_deg: float | None
    vertical: list[float] | None
    roll_u_arcsec: float | None
    pitch_u_arcsec: float | None
    asp_omega_deg: float | None
    asp_phi_deg: float | None
    asp_kappa_deg: float | None
    disagreement_deg: float | None
    residual_rms_arcsec: float | None
    dip_arcsec: float | None
    dip_u_arcsec: float | None
    dip_estimated: bool
    per_camera: dict[str, PerCameraRecord]
    warnings: list[WarningRecord]


def exposure_records(result: horizon.HorizonBatchResult) -> list[ExposureRecord]:
    """Per exposure, a JSON-ready dict in the REST response's field names (None for NaN)."""

    def column(values: FloatArray) -> list[float | None]:
        return [None if math.isnan(v) else v for v in values.tolist()]

    def rows(values: FloatArray) -> list[list[float] | None]:
        return [None if any(math.isnan(c) for c in row) else row for row in values.tolist()]

    roll, pitch, tilt = column(result.roll_deg), column(result.pitch_deg), column(result.tilt_deg)
    roll_u, pitch_u = column(result.roll_u_arcsec), column(result.pitch_u_arcsec)
    omega, phi, kappa = (
        column(result.asp_omega_deg),
        column(result.asp_phi_deg),
        column(result.asp_kappa_deg),
    )
    disagreement, rms = column(result.disagreement_deg), column(result.residual_rms_arcsec)
    dip, dip_u = column(result.dip_arcsec), column(result.dip_u_arcsec)
    vertical = rows(result.vertical)
    estimated = result.dip_estimated.tolist()
    cameras = {
        label: (
            cam.n_points.tolist(),
            column(cam.omega_exact_deg),
            column(cam.kappa_exact_deg),
            column(cam.omega_paper_deg),
            column(cam.kappa_paper_deg),
            column(cam.roll_deg),
            column(cam.pitch_deg),
            column(cam.residual_rms_arcsec),
        )
        for label, cam in result.per_camera.items()
    }
    warnings = result.warnings
    records: list[ExposureRecord] = []
    for i, exposure_id in enumerate(result.ids):
        per_camera: dict[str, PerCameraRecord] = {
            label: {
                "n_points": c[0][i],
                "omega_exact_deg": c[1][i],
                "kappa_exact_deg": c[2][i],
                "omega_paper_deg": c[3][i],
                "kappa_paper_deg": c[4][i],
                "roll_deg": c[5][i],
                "pitch_deg": c[6][i],
                "residual_rms_arcsec": c[7][i],
            }
            for label, c in cameras.items()
        }
        records.append(
            {
                "id": exposure_id,
                "roll_deg": roll[i],
                "pitch_deg": pitch[i],
                "tilt_deg": tilt[i],
                "vertical": vertical[i],
                "roll_u_arcsec": roll_u[i],
                "pitch_u_arcsec": pitch_u[i],
                "asp_omega_deg": omega[i],
                "asp_phi_deg": phi[i],
                "asp_kappa_deg": kappa[i],
                "disagreement_deg": disagreement[i],
                "residual_rms_arcsec": rms[i],
                "dip_arcsec": dip[i],
                "dip_u_arcsec": dip_u[i],
                "dip_estimated": bool(estimated[i]),
                "per_camera": per_camera,
                "warnings": [
                    {"code": str(w.code), "message": w.message, "camera": w.camera}
                    for w in warnings[i]
                ],
            }
        )
    return records
