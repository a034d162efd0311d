"""The horizon pages' forms: their fields, labels and the conversion to the domain's
input schemas, with every error keyed by the form field it belongs to."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pydantic import ValidationError

from app.errors import FieldError, InvalidInput, field_path
from app.forms import FORM_ERROR, checkbox, filled, plain_message, validate
from app.horizon.flight_csv import FlightFileError, Problem
from app.horizon.models.cameras import HorizonCamera
from app.horizon.mount_csv import StandFile, parse_stand
from app.horizon.schemas.cameras import (
    HorizonCameraCreate,
    HorizonCameraUpdate,
    MountCalibrationCreate,
)
from app.horizon.schemas.imports import ImportCreate
from app.reductions.horizon import FilmOrientation
from app.schemas import InputSchema

CAMERA_FIELDS = (
    "label",
    "serial",
    "focal_length_mm",
    "focal_length_u_mm",
    "mount_azimuth_deg",
    "mount_elevation_deg",
    "mount_roll_deg",
    "mount_azimuth_u_arcsec",
    "mount_elevation_u_arcsec",
    "mount_roll_u_arcsec",
    "mount_determined_on",
    "notes",
)
CAMERA_LABELS = {
    "label": "Label",
    "serial": "Serial number",
    "focal_length_mm": "Focal length",
    "focal_length_u_mm": "u(focal length)",
    "mount_azimuth_deg": "Mount azimuth α",
    "mount_elevation_deg": "Mount elevation ω",
    "mount_roll_deg": "Mount roll κ",
    "mount_azimuth_u_arcsec": "u(α)",
    "mount_elevation_u_arcsec": "u(ω)",
    "mount_roll_u_arcsec": "u(κ)",
    "mount_determined_on": "Mount determined on",
    "notes": "Notes",
    "reason": "Reason for the correction",
}
IMPORT_FIELDS = ("flown_on", "label", "film_orientation", "point_u_mm", "refraction_k_u", "notes")
IMPORT_LABELS = {
    "file": "Flight file (CSV)",
    "flown_on": "Flown on",
    "label": "Name of the flight",
    "film_orientation": "How the film was read",
    "point_u_mm": "Uncertainty of one film point",
    "refraction_k_u": "Uncertainty of the refraction coefficient k",
    "estimate_dip": "Estimate the dip from opposite cameras",
    "allow_duplicate": "Import it even if this file was imported for this camera before",
    "notes": "Notes",
}
ORIENTATIONS = [
    (
        FilmOrientation.NEGATIVE.value,
        "The negative, emulsion side towards you, sky up: +x to the left (the paper's frame)",
    ),
    (
        FilmOrientation.RIGHT_READING.value,
        "A print, diapositive or scan, right-reading: +x to the right",
    ),
]
WARNING_ADVICE = {
    "altitude_missing": "Give the flying height, or estimate the dip with opposite cameras.",
    "camera_upside_down": "The mount's κ may be off by 180°, or the film read upside down.",
    "camera_implausible": "Check that camera's mount, the film orientation and its points.",
    "tilt_implausible": "Check the mounts, the film orientation and the points.",
    "points_too_close": "Measure points further apart: κ* is poorly determined.",
    "single_point": "Used in the fit; that camera gives no result of its own.",
    "residuals_high": "A misread point, a wrong mount or film orientation, or a point "
    "uncertainty stated too small.",
    "dip_poorly_determined": "The altitude's dip was used where given.",
    "dip_disagrees": "Check the altitude.",
    "heading_kappa_mismatch": "Check the heading and ASP κ; κ was used.",
    "undetermined": "More or better-spread points are needed.",
}


class HorizonCameraForm(InputSchema):
    """The register form's flat fields, so each error lands next to its own field."""

    label: str
    serial: str | None = None
    focal_length_mm: float
    focal_length_u_mm: float | None = None
    mount_azimuth_deg: float
    mount_elevation_deg: float
    mount_roll_deg: float
    mount_azimuth_u_arcsec: float | None = None
    mount_elevation_u_arcsec: float | None = None
    mount_roll_u_arcsec: float | None = None
    mount_determined_on: str | None = None
    notes: str = ""

    def create(self) -> HorizonCameraCreate:
        u = (self.mount_azimuth_u_arcsec, self.mount_elevation_u_arcsec, self.mount_roll_u_arcsec)
        if any(v is not None for v in u) and not all(v is not None for v in u):
            raise InvalidInput.on(
                "mount_azimuth_u_arcsec", "all_or_none", "give all three uncertainties, or none"
            )
        data: dict[str, Any] = {
            "label": self.label,
            "serial": self.serial,
            "focal_length_mm": self.focal_length_mm,
            "focal_length_u_mm": self.focal_length_u_mm,
            "mount_deg": {
                "azimuth": self.mount_azimuth_deg,
                "elevation": self.mount_elevation_deg,
                "roll": self.mount_roll_deg,
            },
            "mount_u_arcsec": None
            if u[0] is None
            else {"azimuth": u[0], "elevation": u[1], "roll": u[2]},
            "mount_determined_on": self.mount_determined_on,
            "notes": self.notes,
        }
        try:
            return HorizonCameraCreate.model_validate(data)
        except ValidationError as exc:
            errors = [
                FieldError(_form_name(e["loc"]), e["type"], plain_message(e)) for e in exc.errors()
            ]
            raise InvalidInput("The form has errors.", errors=errors) from exc


class HorizonCameraEditForm(HorizonCameraForm):
    """The correction form: the register form's fields, all of them sent, and a reason."""

    reason: str = ""

    def update(self) -> HorizonCameraUpdate:
        errors: list[FieldError] = []
        if not self.reason.strip():
            errors.append(FieldError("reason", "required", "say why the camera is corrected"))
        try:
            created = self.create()
        except InvalidInput as exc:
            raise InvalidInput("The form has errors.", errors=[*exc.errors, *errors]) from exc
        if errors:
            raise InvalidInput("The form has errors.", errors=errors)
        data = created.model_dump(exclude={"mount_u_arcsec"}) | {
            "mount_u_arcsec": created.mount_u_arcsec,
            "reason": self.reason,
        }
        try:
            return HorizonCameraUpdate.model_validate(data)
        except ValidationError as exc:
            errors = [
                FieldError(_form_name(e["loc"]), e["type"], plain_message(e)) for e in exc.errors()
            ]
            raise InvalidInput("The form has errors.", errors=errors) from exc


def camera_values(camera: HorizonCamera) -> dict[str, Any]:
    """The correction form filled with the camera as it is (floats at full precision, so
    that an untouched mount stays the calibrated one)."""
    values = {name: getattr(camera, name) for name in CAMERA_FIELDS}
    return {k: "" if v is None else str(v) for k, v in values.items()}


def _form_name(loc: tuple[int | str, ...]) -> str:
    """``("mount_deg", "azimuth")`` → the form's ``mount_azimuth_deg``."""
    if len(loc) > 1 and loc[0] == "mount_deg":
        return f"mount_{loc[1]}_deg"
    if len(loc) > 1 and loc[0] == "mount_u_arcsec":
        return f"mount_{loc[1]}_u_arcsec"
    return str(loc[0]) if loc else FORM_ERROR


def camera_create(fields: Mapping[str, str]) -> HorizonCameraCreate:
    return validate(HorizonCameraForm, filled(fields, CAMERA_FIELDS)).create()


def camera_update(fields: Mapping[str, str]) -> HorizonCameraUpdate:
    return validate(HorizonCameraEditForm, filled(fields, (*CAMERA_FIELDS, "reason"))).update()


def import_create(fields: Mapping[str, str]) -> ImportCreate:
    checked = {"estimate_dip": checkbox(fields, "estimate_dip")}
    return validate(ImportCreate, filled(fields, IMPORT_FIELDS) | checked)


METHODS = [
    ("stand", "A levelled test stand set to known tilts"),
    ("triangulation", "Attitudes from an aerial triangulation"),
]


class CalibrationRefusal(Exception):
    """Why a mount calibration form was refused: its own fields, and the file's rows."""

    def __init__(self, fields: dict[str, str], problems: list[Problem]) -> None:
        super().__init__("the mount calibration form was refused")
        self.fields = fields
        self.problems = problems


def mount_calibration_create(
    fields: Mapping[str, str], content: bytes
) -> tuple[MountCalibrationCreate, StandFile]:
    """The calibration request from the form and its file, or CalibrationRefusal."""
    if not content:
        raise CalibrationRefusal({"file": "Choose the file of stand exposures."}, [])
    try:
        stand = parse_stand(content)
    except FlightFileError as exc:
        raise CalibrationRefusal({}, list(exc.problems)) from exc
    data = {
        "calibrated_on": fields.get("calibrated_on") or None,
        "method": fields.get("method") or None,
        "film_orientation": fields.get("film_orientation") or FilmOrientation.NEGATIVE.value,
        "notes": fields.get("notes", ""),
        "exposures": stand.exposures,
    }
    try:
        return MountCalibrationCreate.model_validate(data), stand
    except ValidationError as exc:
        own: dict[str, str] = {}
        problems: list[Problem] = []
        for error in exc.errors():
            loc = error["loc"]
            if loc and loc[0] == "exposures" and len(loc) > 1:
                problems.append(stand.locate(field_path(loc), plain_message(error)))
            elif loc and loc[0] == "exposures":
                problems.append(Problem(None, None, None, plain_message(error)))
            else:
                own.setdefault(str(loc[0]) if loc else FORM_ERROR, plain_message(error))
        raise CalibrationRefusal(own, problems) from exc


def calibration_refusal(exc: InvalidInput, stand: StandFile) -> CalibrationRefusal:
    """The calibration's own refusal (parallel verticals, points giving no horizon) placed
    in the file."""
    return CalibrationRefusal({}, [stand.locate(e.field, e.message) for e in exc.errors])
