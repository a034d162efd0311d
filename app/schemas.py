"""Pydantic bases shared by every domain's schemas."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Annotated, Self, TypeVar

from pydantic import BaseModel, ConfigDict, Field, StringConstraints, field_validator

RowT = TypeVar("RowT")


class InputSchema(BaseModel):
    """Request bodies: unknown fields, NaN, infinity and NUL characters are refused by name."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, str_strip_whitespace=True)

    @field_validator("*", mode="after")
    @classmethod
    def _refuse_nul(cls, value: object) -> object:
        return _no_nul(value)


class ReadSchema(BaseModel):
    model_config = ConfigDict(from_attributes=True)


class PageMeta(BaseModel):
    limit: int
    offset: int
    next_offset: int | None = Field(
        description="Offset of the next page, or null on the last page."
    )

    @classmethod
    def of(
        cls, rows: Sequence[RowT], limit: int, offset: int, convert: Callable[[RowT], object]
    ) -> Self:
        """A page from ``limit + 1`` fetched rows: the extra row only says a next page exists."""
        items = [convert(row) for row in rows[:limit]]
        next_offset = offset + limit if len(rows) > limit else None
        return cls.model_validate(
            {"items": items, "limit": limit, "offset": offset, "next_offset": next_offset}
        )


# Deliberately loose: labs run internal mail domains (".local", ".lan") that strict
# validators refuse. The address is an identifier here, not something camcal mails.
Email = Annotated[
    str,
    StringConstraints(
        strip_whitespace=True, to_lower=True, max_length=254, pattern=r"^[^@\s]+@[^@\s]+$"
    ),
]


# Ids are 32-bit on every backend we support; a larger number can name no record, and
# would overflow SQLite's integer binding before it could be looked up.
MAX_ID = 2**31 - 1
RecordId = Annotated[int, Field(ge=1, le=MAX_ID)]


def _no_nul(value: object) -> object:
    # PostgreSQL refuses NUL in text; refuse it here, by name, for every backend.
    if isinstance(value, str) and "\x00" in value:
        raise ValueError("must not contain NUL characters")
    return value
