"""Offset pagination: fetch one row more than asked to know whether a next page exists."""

from __future__ import annotations

from typing import Annotated, TypeVar

from fastapi import Path, Query

from app.schemas import MAX_ID

T = TypeVar("T")

Limit = Annotated[int, Query(ge=1, le=200, description="Rows per page.")]
Offset = Annotated[int, Query(ge=0, le=10_000_000, description="Rows to skip.")]


def page_of(rows: list[T], limit: int, offset: int) -> tuple[list[T], int | None]:
    if len(rows) > limit:
        return rows[:limit], offset + limit
    return rows, None


PathId = Annotated[int, Path(ge=1, le=MAX_ID, description="The record's id.")]
QueryId = Annotated[int, Query(ge=1, le=MAX_ID)]
SearchText = Annotated[str, Query(max_length=200, pattern=r"^[^\x00]*$")]
