from __future__ import annotations

import datetime as dt

from pydantic import Field

from app.reductions.conformity import DecisionRule
from app.schemas import InputSchema, IntervalMonths, PageMeta, ReadSchema


class SpecificationCreate(InputSchema):
    name: str = Field(min_length=1, max_length=200)
    tolerance_arcsec: float = Field(gt=0, le=3600, description="Largest |ϑ| that conforms.")
    corner_tolerance_arcsec: float | None = Field(
        default=None, gt=0, le=3600, description="Largest |ϑ| of the corner pair; none if absent."
    )
    centre_tolerance_um: float | None = Field(
        default=None,
        gt=0,
        lt=10_000,
        description="Largest radial offset of the fiducial centre from the principal point.",
    )
    decision_rule: DecisionRule = DecisionRule.SIMPLE
    default_interval_months: IntervalMonths | None = Field(
        default=None,
        description="Months to a camera's next calibration when its contract states none.",
    )
    description: str = Field(default="", max_length=5000)


class SpecificationUpdate(InputSchema):
    name: str | None = Field(default=None, min_length=1, max_length=200)
    tolerance_arcsec: float | None = Field(default=None, gt=0, le=3600)
    corner_tolerance_arcsec: float | None = Field(default=None, gt=0, le=3600)
    centre_tolerance_um: float | None = Field(default=None, gt=0, lt=10_000)
    decision_rule: DecisionRule | None = None
    default_interval_months: IntervalMonths | None = None
    description: str | None = Field(default=None, max_length=5000)
    active: bool | None = None


class SpecificationRead(ReadSchema):
    id: int
    name: str
    tolerance_arcsec: float
    corner_tolerance_arcsec: float | None
    centre_tolerance_um: float | None
    decision_rule: DecisionRule
    default_interval_months: int | None
    description: str
    active: bool
    created_at: dt.datetime
    updated_at: dt.datetime


class SpecificationPage(PageMeta):
    items: list[SpecificationRead]
