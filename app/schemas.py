"""Pydantic bases shared by every domain's schemas."""

from __future__ import annotations

import types
from collections.abc import Callable, Mapping, Sequence
from enum import Enum
from typing import Annotated, Any, ClassVar, Literal, Self, TypeVar, Union, get_args, get_origin

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    StringConstraints,
    ValidationInfo,
    field_validator,
)

from app.characters import clean_identifier, clean_text, is_identifier, text_problem

RowT = TypeVar("RowT")

TextCheck = Callable[[object, bool], str | None]


class InputSchema(BaseModel):
    """Request bodies: unknown fields, NaN and infinity are refused by name, and so is
    text holding a character XML forbids, or, in an identifier, a bidirectional control
    (app.characters) — in every ``str``, however deep in lists, tuples and dicts."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, str_strip_whitespace=True)

    # Per field, how to find its text: worked out once per class from the annotations,
    # so that a field of numbers (a flight's film points) is never walked.
    _text_checks: ClassVar[dict[str, TextCheck]] = {}

    @classmethod
    def __pydantic_init_subclass__(cls, **kwargs: Any) -> None:
        super().__pydantic_init_subclass__(**kwargs)
        checks = {name: _text_walker(field.annotation) for name, field in cls.model_fields.items()}
        cls._text_checks = {name: check for name, check in checks.items() if check is not None}

    @field_validator("*", mode="after")
    @classmethod
    def _refuse_forbidden_characters(cls, value: object, info: ValidationInfo) -> object:
        check = cls._text_checks.get(info.field_name or "")
        if check is not None:
            problem = check(value, is_identifier(info.field_name or ""))
            if problem is not None:
                raise ValueError(problem)
        return value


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
# Months between calibrations: ten years is longer than any lab would let a camera run.
MAX_INTERVAL_MONTHS = 120
IntervalMonths = Annotated[int, Field(ge=1, le=MAX_INTERVAL_MONTHS)]

# Text from a path or a query string, for route parameters (the same rules as bodies).
Text = Annotated[str, AfterValidator(clean_text)]
IdentifierText = Annotated[str, AfterValidator(clean_identifier)]


def _check_str(value: object, identifier: bool) -> str | None:
    return text_problem(value, identifier=identifier) if isinstance(value, str) else None


def _check_any(value: object, identifier: bool) -> str | None:
    """Every string in ``value``, for a union whose arms are not worth telling apart."""
    if isinstance(value, str):
        return text_problem(value, identifier=identifier)
    if isinstance(value, Mapping):
        items: Sequence[object] = [*value.keys(), *value.values()]
    elif isinstance(value, (list, tuple, set, frozenset)):
        items = list(value)
    else:
        return None
    for item in items:
        problem = _check_any(item, identifier)
        if problem is not None:
            return problem
    return None


def _text_walker(annotation: Any) -> TextCheck | None:
    """A function finding the first bad string in a value of ``annotation``, or None when
    such a value holds no string of its own (numbers, enums, nested InputSchemas, which
    check themselves)."""
    origin = get_origin(annotation)
    args = get_args(annotation)
    if annotation is str:
        return _check_str
    if origin is Annotated:
        return _text_walker(args[0])
    if origin is Literal or (isinstance(annotation, type) and issubclass(annotation, Enum)):
        return None
    if origin in (Union, types.UnionType):
        return _check_any if any(_text_walker(a) is not None for a in args) else None
    if origin in (list, set, frozenset, Sequence) or (
        origin is tuple and len(args) == 2 and args[1] is Ellipsis
    ):
        item = _text_walker(args[0]) if args else None
        return None if item is None else _each(item)
    if origin is tuple:
        return _check_any if any(_text_walker(a) is not None for a in args) else None
    if origin in (dict, Mapping):
        key, value = (_text_walker(a) for a in args) if args else (None, None)
        return None if key is None and value is None else _mapping(key, value)
    return None


def _each(item: TextCheck) -> TextCheck:
    def check(value: object, identifier: bool) -> str | None:
        if not isinstance(value, (list, tuple, set, frozenset)):
            return None
        for element in value:
            problem = item(element, identifier)
            if problem is not None:
                return problem
        return None

    return check


def _mapping(key: TextCheck | None, value: TextCheck | None) -> TextCheck:
    def check(mapping: object, identifier: bool) -> str | None:
        if not isinstance(mapping, Mapping):
            return None
        for k, v in mapping.items():
            problem = (key and key(k, True)) or (value and value(v, identifier))
            if problem:
                return problem
        return None

    return check
