from __future__ import annotations

import datetime as dt
from enum import StrEnum
from typing import Any, Literal, Self

from pydantic import BaseModel, Field, model_validator

from app.calculations.fiducial_schemas import (
    PAPER_CONTROL_SET,
    PAPER_MEASURING_SET,
    FiducialReductionResponse,
    MarkCoordinates,
    NearFar,
    Readings,
)
from app.reductions.conformity import Verdict
from app.reductions.fiducial import Method, Orientation, ReadingUnit
from app.schemas import InputSchema, PageMeta, ReadSchema, RecordId
from app.sessions.conditions import Condition

_CONDITION_HELP = (
    "When the camera was adjusted during the calibration: as_found (measured before the "
    "adjustment) or as_left (after). Each condition is reduced on its own; the statement "
    "of conformity is made on the as-left result. Leave it out for a session of one "
    "condition (as left); a correction keeps the set's condition unless it gives one."
)


class SessionStatus(StrEnum):
    DRAFT = "draft"
    SUBMITTED = "submitted"
    RETURNED = "returned"
    # A reading set was revised while the session waited for review: what the reviewer
    # may have opened is no longer what would be certified, so it is back with the
    # technician, who checks it and submits again.
    CHANGED = "changed"
    APPROVED = "approved"
    # A certified session reopened to correct its readings (ISO/IEC 17025 §7.8.8): sets
    # are revised, then it is submitted and reviewed again; its approval amends the
    # certificate.
    CORRECTING = "correcting"


EDITABLE_STATUSES = frozenset({SessionStatus.DRAFT, SessionStatus.RETURNED, SessionStatus.CHANGED})
# A correction of a certified session revises its sets and is submitted, but its set-up
# (camera, instruments, plates) and its list of sets stay as they were certified.
SUBMITTABLE_STATUSES = EDITABLE_STATUSES | {SessionStatus.CORRECTING}


class SessionFields(InputSchema):
    negative_plate_id: str | None = Field(default=None, max_length=100)
    positive_plate_id: str | None = Field(default=None, max_length=100)
    temperature_c: float | None = Field(default=None, ge=-40, le=60)
    humidity_pct: float | None = Field(default=None, ge=0, le=100)
    received_on: dt.date | None = None
    recalibration_requested: bool = False
    recalibration_interval_months: int | None = Field(default=None, ge=1, le=120)
    notes: str = Field(default="", max_length=5000)


class SessionCreate(SessionFields):
    camera_id: RecordId
    method: Method
    instrument_id: RecordId = Field(description="The microscope, or the comparator.")
    master_id: RecordId | None = Field(default=None, description="The right-angle master, if used.")
    specification_id: RecordId
    performed_on: dt.date | None = Field(default=None, description="Defaults to today (UTC).")


class SessionUpdate(InputSchema):
    instrument_id: RecordId | None = None
    master_id: RecordId | None = None
    specification_id: RecordId | None = None
    negative_plate_id: str | None = Field(default=None, max_length=100)
    positive_plate_id: str | None = Field(default=None, max_length=100)
    temperature_c: float | None = Field(default=None, ge=-40, le=60)
    humidity_pct: float | None = Field(default=None, ge=0, le=100)
    performed_on: dt.date | None = None
    received_on: dt.date | None = None
    recalibration_requested: bool | None = None
    recalibration_interval_months: int | None = Field(default=None, ge=1, le=120)
    notes: str | None = Field(default=None, max_length=5000)


class ReadingSetCreate(InputSchema):
    """Plate readings (orientation, unit, readings), or comparator coordinates: the
    midside marks, the corners or all eight, of one plate position."""

    model_config = InputSchema.model_config | {
        "json_schema_extra": {"examples": [PAPER_CONTROL_SET, PAPER_MEASURING_SET]}
    }

    orientation: Orientation | None = None
    unit: ReadingUnit = ReadingUnit.DIV
    readings: Readings | None = None
    coordinates_mm: MarkCoordinates | None = None
    position_deg: Literal[0, 90, 180, 270] | None = Field(
        default=None,
        description="Comparator: how far the plate is turned counterclockwise (default 0).",
    )
    condition: Condition | None = Field(default=None, description=_CONDITION_HELP)

    @model_validator(mode="after")
    def _one_kind(self) -> Self:
        if (self.readings is None) == (self.coordinates_mm is None):
            raise ValueError("give either readings (with orientation) or coordinates_mm")
        if self.readings is not None and self.position_deg is not None:
            raise ValueError("position_deg belongs to comparator coordinates")
        if self.readings is not None and self.orientation is None:
            raise ValueError("plate readings need an orientation (N, W, S or E)")
        return self


class ReadingSetRevise(ReadingSetCreate):
    reason: str = Field(min_length=3, max_length=2000, description="Why the correction.")


class ReadingSetRead(BaseModel):
    id: int
    set_number: int
    revision: int
    replaces_id: int | None
    reason: str | None
    orientation: Orientation | None
    unit: ReadingUnit
    readings: dict[str, float | NearFar] | None
    coordinates_mm: dict[str, tuple[float, float]] | None
    position_deg: int | None = None
    condition: Condition | None = Field(default=None, description=_CONDITION_HELP)
    current: bool
    created_by_id: int
    created_at: dt.datetime


class ResultRead(ReadSchema):
    id: int
    session_id: int
    sequence: int
    algorithm_version: str
    inputs_sha256: str
    theta_rad: float
    expanded_uncertainty_rad: float
    coverage_factor: float
    verdict: Verdict
    reason: str
    created_by_id: int
    created_at: dt.datetime
    detail: FiducialReductionResponse
    inputs: dict[str, Any]


class SessionRead(ReadSchema):
    id: int
    reference: str
    camera_id: RecordId
    method: Method
    instrument_id: RecordId
    master_id: int | None
    instrument_calibration_id: int = Field(
        description="The instrument's calibration in force on performed_on, used for good."
    )
    master_calibration_id: int | None
    specification_id: RecordId
    negative_plate_id: str | None
    positive_plate_id: str | None
    temperature_c: float | None
    humidity_pct: float | None
    performed_on: dt.date
    received_on: dt.date | None
    recalibration_requested: bool
    recalibration_interval_months: int | None
    notes: str
    status: SessionStatus
    performed_by_id: int
    created_at: dt.datetime
    updated_at: dt.datetime
    submitted_at: dt.datetime | None


class SessionSummary(ReadSchema):
    id: int
    reference: str
    camera_id: RecordId
    camera_serial: str
    method: Method
    status: SessionStatus
    performed_on: dt.date
    performed_by_id: int
    created_at: dt.datetime


class SessionPage(PageMeta):
    items: list[SessionSummary]


class SubmitRequest(InputSchema):
    note: str = Field(default="", max_length=2000)
