"""Request and response shapes of flight reports and of mount calibrations' acceptance."""

from __future__ import annotations

import datetime as dt
from typing import Annotated

from pydantic import BaseModel, Field

from app.horizon.flight_series import DEFAULT_TILT_TOLERANCE_DEG
from app.horizon.schemas.cameras import Notes, Reason
from app.schemas import InputSchema, ReadSchema

Comment = Annotated[str, Field(max_length=2000)]


class MountAcceptanceCreate(InputSchema):
    """Accept a mount calibration someone else made: it becomes the camera's mount."""

    comment: Comment = ""


class MountReinstate(InputSchema):
    """Make an earlier accepted calibration the camera's mount again."""

    reason: Reason = Field(description="Why the earlier calibration is made current again.")


class FlightReportCreate(InputSchema):
    """Prepare a report of one result set of a flight (a draft until approved)."""

    set: int | None = Field(
        default=None, ge=1, description="The result set reported; the newest if left out."
    )
    tilt_tolerance_deg: float = Field(
        default=DEFAULT_TILT_TOLERANCE_DEG,
        gt=0.0,
        le=45.0,
        description="The largest tilt the customer's specification allows, in degrees.",
    )
    notes: Notes = ""


class FlightReportApprove(InputSchema):
    comment: Comment = ""


class FlightReportRead(ReadSchema):
    id: int
    reference: str
    flight_id: int
    sequence: int
    reduction_id: int
    set: int = Field(description="The result set reported.")
    tilt_tolerance_deg: float
    status: str = Field(description="draft, or approved by a second person.")
    notes: str
    created_by_id: int
    created_at: dt.datetime
    approved_by_id: int | None
    approved_at: dt.datetime | None
    approval_comment: str | None
    pdf: str
    csv: str


class FlightReportList(BaseModel):
    items: list[FlightReportRead]
