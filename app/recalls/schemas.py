from __future__ import annotations

import datetime as dt

from pydantic import Field

from app.recalls.service import IntervalSource
from app.schemas import ReadSchema


class RecallRead(ReadSchema):
    camera_id: int
    camera_serial: str
    camera_make: str
    camera_model: str
    customer_id: int | None = Field(description="None for a camera of the lab's own.")
    customer_name: str | None
    contact_name: str
    contact_email: str | None
    contact_phone: str
    certificate_number: str = Field(description="The last valid certificate.")
    calibrated_on: dt.date = Field(description="Its calibration date, where the interval starts.")
    interval_months: int
    interval_source: IntervalSource
    due_on: dt.date
    days_left: int = Field(description="Negative when overdue.")
    overdue: bool


class RecallList(ReadSchema):
    on: dt.date = Field(description="The day the list was drawn up (UTC).")
    within_days: int
    items: list[RecallRead] = Field(description="Overdue first, then the soonest due.")
