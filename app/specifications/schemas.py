from __future__ import annotations

import datetime as dt

from pydantic import Field

from app.reductions.conformity import DecisionRule
from app.schemas import InputSchema, PageMeta, ReadSchema


class SpecificationCreate(InputSchema):
    name: str = Field(min_length=1, max_length=200)
    tolerance_arcsec: float = Field(gt=0, le=3600, description="Largest |ϑ| that conforms.")
    decision_rule: DecisionRule = DecisionRule.SIMPLE
    description: str = Field(default="", max_length=5000)


class SpecificationUpdate(InputSchema):
    name: str | None = Field(default=None, min_length=1, max_length=200)
    tolerance_arcsec: float | None = Field(default=None, gt=0, le=3600)
    decision_rule: DecisionRule | None = None
    description: str | None = Field(default=None, max_length=5000)
    active: bool | None = None


class SpecificationRead(ReadSchema):
    id: int
    name: str
    tolerance_arcsec: float
    decision_rule: DecisionRule
    description: str
    active: bool
    created_at: dt.datetime
    updated_at: dt.datetime


class SpecificationPage(PageMeta):
    items: list[SpecificationRead]
