"""The horizon reduction's request and response, as spec/api.md gives them to other lab
systems. The persistent flow (flights, mount calibrations) reuses these shapes."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, Field, StringConstraints

from app.reductions.horizon import FilmOrientation
from app.reductions.limits import (
    MAX_ALTITUDE_FT,
    MAX_ALTITUDE_M,
    MAX_EXPOSURES,
    MAX_FILM_MM,
    MIN_FOCAL_LENGTH_MM,
    MIN_POINT_U_MM,
)
from app.schemas import InputSchema

# Labels become CSV column names (``forward.x1_mm``) and JSON keys: keep them plain.
CameraLabel = Annotated[
    str, StringConstraints(min_length=1, max_length=40, pattern=r"^[A-Za-z0-9_-]+$")
]
ExposureId = Annotated[str, StringConstraints(min_length=1, max_length=40)]
# Film coordinates beyond MAX_FILM_MM are not a horizon camera's: a unit slip (µm for mm).
FilmMm = Annotated[float, Field(ge=-MAX_FILM_MM, le=MAX_FILM_MM)]
FilmPoint = tuple[FilmMm, FilmMm]
MAX_POINTS_PER_CAMERA = 50
MAX_CAMERAS = 16


class MountDeg(InputSchema):
    """The mount in degrees: azimuth α from the mapping camera's +y (left) towards +x
    (forward), elevation ω above its xy-plane, roll κ clockwise seen from behind."""

    azimuth: float = Field(ge=-360.0, le=360.0)
    elevation: float = Field(ge=-90.0, le=90.0)
    roll: float = Field(ge=-360.0, le=360.0)


class MountUArcsec(InputSchema):
    """Standard uncertainties of the mount angles, arcsec; one left out is "not stated"."""

    azimuth: float | None = Field(default=None, ge=0.0, le=36000.0)
    elevation: float | None = Field(default=None, ge=0.0, le=36000.0)
    roll: float | None = Field(default=None, ge=0.0, le=36000.0)


class HorizonCameraIn(InputSchema):
    label: CameraLabel
    focal_length_mm: float = Field(ge=MIN_FOCAL_LENGTH_MM, lt=1000.0)
    mount_deg: MountDeg
    mount_u_arcsec: MountUArcsec | None = Field(
        default=None, description="For the uncertainty budget; left out: not stated."
    )
    focal_length_u_mm: float | None = Field(
        default=None, ge=0.0, lt=10.0, description="For the budget; left out: not stated."
    )


class ExposureIn(InputSchema):
    id: ExposureId
    altitude_ft: float | None = Field(default=None, ge=0.0, le=MAX_ALTITUDE_FT)
    altitude_m: float | None = Field(default=None, ge=0.0, le=MAX_ALTITUDE_M)
    heading_deg: float | None = Field(default=None, ge=-360.0, le=720.0)
    asp_kappa_deg: float | None = Field(default=None, ge=-360.0, le=360.0)
    altitude_u_ft: float | None = Field(default=None, ge=0.0, le=MAX_ALTITUDE_FT)
    altitude_u_m: float | None = Field(default=None, ge=0.0, le=MAX_ALTITUDE_M)
    points_mm: dict[
        CameraLabel, Annotated[list[FilmPoint], Field(max_length=MAX_POINTS_PER_CAMERA)]
    ]


T4_REQUEST: dict[str, Any] = {
    "film_orientation": "negative",
    "horizon_cameras": [
        {
            "label": "forward",
            "focal_length_mm": 100.0,
            "mount_deg": {"azimuth": 90.3, "elevation": 0.5, "roll": -0.4},
        }
    ],
    "exposures": [
        {
            "id": "0421",
            "altitude_ft": 10000,
            "heading_deg": 37.0,
            "points_mm": {"forward": [[-25.0, 1.039217], [25.0, 0.091212]]},
        }
    ],
}


class HorizonReductionRequest(InputSchema):
    model_config = InputSchema.model_config | {"json_schema_extra": {"examples": [T4_REQUEST]}}

    film_orientation: FilmOrientation = Field(
        default=FilmOrientation.NEGATIVE,
        description="negative: the paper's frame (x left, y sky); right_reading: x right.",
    )
    horizon_cameras: list[HorizonCameraIn] = Field(min_length=1, max_length=MAX_CAMERAS)
    exposures: list[ExposureIn] = Field(min_length=1, max_length=MAX_EXPOSURES)
    point_u_mm: float = Field(default=0.002, ge=MIN_POINT_U_MM, lt=1.0)
    estimate_dip: bool = False
    max_tilt_deg: float = Field(default=20.0, gt=0.0, le=90.0)
    min_point_span_deg: float = Field(default=10.0, gt=0.0, lt=180.0)
    residual_factor: float = Field(default=3.0, gt=0.0, lt=1000.0)
    refraction_k_u: float | None = Field(
        default=None,
        ge=0.0,
        lt=1.0,
        description="Standard uncertainty of the refraction coefficient k (the dip formula "
        "assumes k = 0.15); left out: not stated.",
    )


class PerCameraOut(BaseModel):
    n_points: int
    omega_exact_deg: float | None
    kappa_exact_deg: float | None
    omega_paper_deg: float | None = Field(
        description="The paper's flat-line approximation (eq. 1.8), for comparison only."
    )
    kappa_paper_deg: float | None
    roll_deg: float | None
    pitch_deg: float | None
    residual_rms_arcsec: float | None
    up: list[float] | None = Field(
        default=None, description="The up direction in the horizon camera's frame H."
    )
    consistency_chi2: float | None = Field(
        default=None,
        description="The largest χ² (2 degrees of freedom) of this camera's own roll and "
        "pitch against another camera's; null with no other camera to compare.",
    )


class BudgetLineOut(BaseModel):
    source: str = Field(description="film, mount, focal_length, height or refraction.")
    stated: bool | None = Field(
        description="Whether the source's uncertainty was stated; null where no attitude."
    )
    roll_arcsec: float | None = Field(description="|c·u| of this source for roll.")
    pitch_arcsec: float | None


class UncertaintyOut(BaseModel):
    """The exposure's uncertainty budget; roll_u_arcsec and pitch_u_arcsec combine its
    stated lines."""

    coverage_factor: float
    roll_expanded_arcsec: float | None = Field(description="U = k·u(roll).")
    pitch_expanded_arcsec: float | None
    roll_dominant: str | None = Field(description="The source of the largest line.")
    pitch_dominant: str | None
    lines: list[BudgetLineOut]


class HorizonWarningOut(BaseModel):
    code: str
    message: str
    camera: str | None = None


class ExposureResultOut(BaseModel):
    id: str
    roll_deg: float | None = Field(description="Right wing down positive.")
    pitch_deg: float | None = Field(description="Nose up positive.")
    tilt_deg: float | None
    vertical: list[float] | None = Field(description="Up, [x, y, z] in the mapping camera.")
    roll_u_arcsec: float | None
    pitch_u_arcsec: float | None
    asp_omega_deg: float | None = Field(description="Only when a heading or ASP κ was given.")
    asp_phi_deg: float | None
    asp_kappa_deg: float | None
    disagreement_deg: float | None
    residual_rms_arcsec: float | None
    dip_arcsec: float | None
    dip_u_arcsec: float | None
    dip_estimated: bool
    per_camera: dict[str, PerCameraOut]
    warnings: list[HorizonWarningOut]
    uncertainty: UncertaintyOut | None = None


class HorizonReductionResponse(BaseModel):
    algorithm_version: str
    film_orientation: FilmOrientation
    point_u_mm: float
    thresholds: dict[str, float]
    coverage_factor: float | None = None
    refraction_k_u: float | None = None
    uncertainty_not_stated: list[str] = Field(
        default_factory=list, description="The inputs whose uncertainty was not stated."
    )
    exposures: list[ExposureResultOut]
