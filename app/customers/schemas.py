from __future__ import annotations

import datetime as dt

from pydantic import Field

from app.schemas import Email, InputSchema, PageMeta, ReadSchema

COUNTRY = r"^([A-Z]{2})?$"


class CustomerCreate(InputSchema):
    name: str = Field(min_length=1, max_length=200)
    address: str = Field(default="", max_length=2000, description="Postal address, as printed.")
    country: str = Field(default="", pattern=COUNTRY, description="ISO 3166-1 alpha-2 code.")
    contact_name: str = Field(default="", max_length=200)
    contact_email: Email | None = None
    contact_phone: str = Field(default="", max_length=50)


class CustomerUpdate(InputSchema):
    name: str | None = Field(default=None, min_length=1, max_length=200)
    address: str | None = Field(default=None, max_length=2000)
    country: str | None = Field(default=None, pattern=COUNTRY)
    contact_name: str | None = Field(default=None, max_length=200)
    contact_email: Email | None = None
    contact_phone: str | None = Field(default=None, max_length=50)
    active: bool | None = Field(
        default=None, description="False deactivates: no longer offered for new cameras."
    )


class CustomerRead(ReadSchema):
    id: int
    name: str
    address: str
    country: str
    contact_name: str
    contact_email: str | None
    contact_phone: str
    active: bool
    created_at: dt.datetime
    updated_at: dt.datetime


class CustomerPage(PageMeta):
    items: list[CustomerRead]
