"""Pydantic bases shared by every domain's schemas."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, StringConstraints


class InputSchema(BaseModel):
    """Request bodies: unknown fields, NaN and infinity are refused by name."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, str_strip_whitespace=True)


class ReadSchema(BaseModel):
    model_config = ConfigDict(from_attributes=True)


class PageMeta(BaseModel):
    limit: int
    offset: int
    next_offset: int | None = Field(
        description="Offset of the next page, or null on the last page."
    )


# Deliberately loose: labs run internal mail domains (".local", ".lan") that strict
# validators refuse. The address is an identifier here, not something camcal mails.
Email = Annotated[
    str,
    StringConstraints(
        strip_whitespace=True, to_lower=True, max_length=254, pattern=r"^[^@\s]+@[^@\s]+$"
    ),
]
