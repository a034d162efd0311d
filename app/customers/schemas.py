from __future__ import annotations

import datetime as dt

from pydantic import Field

from app.schemas import Email, InputSchema, PageMeta, ReadSchema


class CustomerCreate(InputSchema):
    name: str = Field(min_length=1, max_length=200)
    address: str = Field(default="", max_length=2000)
    contact_email: Email | None = None


class CustomerUpdate(InputSchema):
    name: str | None = Field(default=None, min_length=1, max_length=200)
    address: str | None = Field(default=None, max_length=2000)
    contact_email: Email | None = None


class CustomerRead(ReadSchema):
    id: int
    name: str
    address: str
    contact_email: str | None
    created_at: dt.datetime
    updated_at: dt.datetime


class CustomerPage(PageMeta):
    items: list[CustomerRead]
