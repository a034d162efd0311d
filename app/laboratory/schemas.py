from __future__ import annotations

import datetime as dt
from urllib.parse import urlsplit

from pydantic import Field, field_validator

from app.schemas import InputSchema, ReadSchema

SETTINGS_FIELDS = (
    "name",
    "address",
    "country",
    "public_base_url",
    "accreditation_body",
    "accreditation_number",
)


def base_url_problem(value: str) -> str | None:
    """Why ``value`` cannot be the address certificates point to, or None."""
    parts = urlsplit(value)
    if parts.scheme not in ("http", "https") or not parts.hostname:
        return "must be an http:// or https:// address with a host, e.g. https://cal.example.org"
    if parts.query or parts.fragment or parts.username or parts.password:
        return "must be a plain base address: no user, query or fragment"
    try:
        parts.port  # noqa: B018  (urlsplit checks the port only when asked)
    except ValueError:
        return "has a port that is not a number from 0 to 65535"
    return None


class LaboratoryUpdate(InputSchema):
    """The laboratory's settings as a whole (PUT): a field left out, null or blank falls
    back to its environment default (``CAMCAL_LAB_NAME`` and so on)."""

    name: str | None = Field(default=None, max_length=200)
    address: str | None = Field(default=None, max_length=1000)
    country: str | None = Field(
        default=None, description="ISO 3166-1 alpha-2, e.g. DE", pattern=r"^([A-Z]{2})?$"
    )
    public_base_url: str | None = Field(
        default=None,
        max_length=500,
        description="Where the certificates' QR codes and verify links point.",
    )
    accreditation_body: str | None = Field(default=None, max_length=200)
    accreditation_number: str | None = Field(default=None, max_length=100)
    loopback_confirmed: bool = Field(
        default=False,
        description="This lab serves certificates from this machine only: allows issuing "
        "with a public base URL on a loopback address (127.0.0.0/8, ::1, localhost).",
    )

    @field_validator("country", mode="before")
    @classmethod
    def _upper(cls, value: object) -> object:
        return value.strip().upper() if isinstance(value, str) else value

    @field_validator("public_base_url")
    @classmethod
    def _base_url(cls, value: str | None) -> str | None:
        if not value:
            return value
        problem = base_url_problem(value)
        if problem:
            raise ValueError(problem)
        return value.rstrip("/")


class LaboratoryRead(ReadSchema):
    """The settings in effect: each from the Laboratory page, else from the environment."""

    name: str
    address: str
    country: str
    public_base_url: str
    accreditation_body: str
    accreditation_number: str
    loopback_confirmed: bool
    has_logo: bool
    sources: dict[str, str] = Field(
        description="Per setting: 'laboratory' (set on the page or API), 'environment' "
        "(the CAMCAL_ default) or 'unset'."
    )
    missing_for_issuing: list[str] = Field(
        description="What must be set (or confirmed) before a certificate can be issued."
    )
    updated_at: dt.datetime | None
