"""The horizon reduction's results as JSON records: one dict per exposure in the field names
the REST API answers and a stored flight shows, None where the reduction gives NaN. The
API's response (app.calculations.horizon_service) and the stored flights
(app.horizon.queries.flights) are made from these, so both give one shape."""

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
    consistency_chi2: float | None


class BudgetLineRecord(TypedDict):
    source: str
    stated: bool | None
    roll_arcsec: float | None
    pitch_arcsec: float | None


class UncertaintyRecord(TypedDict):
    coverage_factor: float
    roll_expanded_arcsec: float | None
    pitch_expanded_arcsec: float | None
    roll_dominant: str | None
    pitch_dominant: str | None
    lines: list[BudgetLineRecord]


# The budget's sources in the order they are shown; their stored columns are
# ``roll_u_<source>_arcsec`` and ``pitch_u_<source>_arcsec``.
BUDGET_SOURCES = ("film", "mount", "focal_length", "height", "refraction")


def _dominant(lines: list[tuple[str, float | None]]) -> str | None:
    known = [(value, source) for source, value in lines if value is not None]
    return max(known)[1] if known else None


def uncertainty_record(
    roll_u: float | None,
    pitch_u: float | None,
    lines: dict[str, tuple[float | None, float | None]],
    coverage_factor: float,
) -> UncertaintyRecord:
    """One exposure's budget as JSON values, the same from a reduction and from stored
    columns (so the stateless answer and the stored one agree to the bit)."""
    computed = roll_u is not None
    return {
        "coverage_factor": coverage_factor,
        "roll_expanded_arcsec": None if roll_u is None else coverage_factor * roll_u,
        "pitch_expanded_arcsec": None if pitch_u is None else coverage_factor * pitch_u,
        "roll_dominant": _dominant([(k, v[0]) for k, v in lines.items()]),
        "pitch_dominant": _dominant([(k, v[1]) for k, v in lines.items()]),
        "lines": [
            {
                "source": source,
                "stated": (lines[source][0] is not None) if computed else None,
                "roll_arcsec": lines[source][0],
                "pitch_arcsec": lines[source][1],
            }
            for source in BUDGET_SOURCES
        ],
    }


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
    uncertainty: UncertaintyRecord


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
            column(cam.consistency_chi2),
        )
        for label, cam in result.per_camera.items()
    }
    budget = {
        source: (
            column(result.budget_roll_arcsec[source]),
            column(result.budget_pitch_arcsec[source]),
        )
        for source in BUDGET_SOURCES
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
                "consistency_chi2": c[8][i],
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
                "uncertainty": uncertainty_record(
                    roll_u[i],
                    pitch_u[i],
                    {source: (b[0][i], b[1][i]) for source, b in budget.items()},
                    result.coverage_factor,
                ),
            }
        )
    return records
