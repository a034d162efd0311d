"""HTML forms for the browser pages: read the posted fields, validate them against the
domain's input schemas, and turn every error into plain words keyed by the form field
it belongs to, so a page can show it next to that field."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Annotated, Any, TypeVar

from fastapi import Depends, Request
from pydantic import BaseModel, ValidationError
from pydantic_core import ErrorDetails
from sqlalchemy.orm import Session

from app.auth.dependencies import CSRF_FIELD
from app.characters import is_identifier, text_problem
from app.errors import DomainError, FieldError, InvalidInput

ModelT = TypeVar("ModelT", bound=BaseModel)

FORM_ERROR = "__form__"
"""The key of errors that belong to the form as a whole, not to one field."""


async def form_fields(request: Request) -> dict[str, str]:
    """The posted fields as stripped strings, without the CSRF token.

    A dependency, so that the route itself can stay a plain ``def``: Starlette caches the
    parsed form, which the CSRF guard has usually read already.
    """
    form = await request.form()
    return clean_fields(
        {
            key: value.strip()
            for key, value in form.items()
            if isinstance(value, str) and key != CSRF_FIELD
        }
    )


FormFields = Annotated[dict[str, str], Depends(form_fields)]


def query_fields(request: Request) -> dict[str, str]:
    """The same shape from a GET form (the live preview sends the form as a query)."""
    return clean_fields({k: v.strip() for k, v in request.query_params.items() if k != CSRF_FIELD})


def clean_fields(fields: dict[str, str]) -> dict[str, str]:
    """``fields``, or InvalidInput naming each one holding a character that no record may
    (app.characters): the same rules as the API's request bodies, for every form."""
    errors = [
        FieldError(name, "characters", problem)
        for name, value in fields.items()
        if (problem := text_problem(value, identifier=is_identifier(name))) is not None
    ]
    if errors:
        raise InvalidInput("; ".join(f"{e.field}: {e.message}" for e in errors), errors=errors)
    return fields


def filled(fields: Mapping[str, str], names: Sequence[str]) -> dict[str, Any]:
    """The named fields that are not blank; a blank optional field takes its default."""
    return {name: fields[name] for name in names if fields.get(name, "") != ""}


def blanks_as_none(fields: Mapping[str, str], names: Sequence[str]) -> dict[str, Any]:
    """Every named field, a blank one as None: an edit form that clears a field means it."""
    return {name: (fields.get(name) or None) for name in names}


def checkbox(fields: Mapping[str, str], name: str) -> bool:
    return fields.get(name, "") not in ("", "0", "false", "off")


def plain_message(error: ErrorDetails) -> str:
    """Pydantic's message, said the way a person at the microscope would want it."""
    kind = error["type"]
    ctx = error.get("ctx") or {}
    if kind == "missing":
        return "This is required."
    if kind in ("float_parsing", "float_type", "finite_number"):
        return "Enter a number, for example 12.35 (use a point for decimals)."
    if kind in ("int_parsing", "int_type", "int_from_float"):
        return "Enter a whole number."
    if kind in ("date_parsing", "date_from_datetime_parsing", "date_type"):
        return "Enter a date as YYYY-MM-DD."
    if kind == "greater_than":
        return f"Must be greater than {ctx.get('gt')}."
    if kind == "greater_than_equal":
        return f"Must be {ctx.get('ge')} or more."
    if kind == "less_than":
        return f"Must be less than {ctx.get('lt')}."
    if kind == "less_than_equal":
        return f"Must be {ctx.get('le')} or less."
    if kind == "string_too_short":
        return (
            "This is required."
            if ctx.get("min_length") == 1
            else (f"Write at least {ctx.get('min_length')} characters.")
        )
    if kind == "string_too_long":
        return f"At most {ctx.get('max_length')} characters."
    if kind in ("enum", "literal_error"):
        return f"Choose one of the offered options ({ctx.get('expected', '')})."
    if kind == "value_error":
        message = str(ctx.get("error", error["msg"]))
        return message[:1].upper() + message[1:] + ("" if message.endswith(".") else ".")
    return str(error["msg"])


def _field_of(loc: tuple[int | str, ...]) -> str:
    return str(loc[0]) if loc else FORM_ERROR


def validate(model: type[ModelT], data: Mapping[str, Any]) -> ModelT:
    """``model`` from form data, or InvalidInput naming each field in plain words."""
    try:
        return model.model_validate(dict(data))
    except ValidationError as exc:
        errors = [
            FieldError(_field_of(e["loc"]), e["type"], plain_message(e)) for e in exc.errors()
        ]
        raise InvalidInput("The form has errors.", errors=errors) from exc


def errors_by_field(
    exc: DomainError, rename: Mapping[str, str] | None = None, *, unplaced: str = FORM_ERROR
) -> dict[str, str]:
    """One message per form field (the first); unknown fields go under FORM_ERROR.

    ``rename`` maps a service's field name to the form's, where they differ. An error that
    names no field (a Conflict, say) goes under ``unplaced``: the field it is about, where
    the page knows it (a duplicate name, an e-mail already taken).
    """
    out: dict[str, str] = {}
    for error in exc.errors or (FieldError(unplaced, "invalid", exc.detail),):
        field = (rename or {}).get(error.field, error.field)
        message = error.message[:1].upper() + error.message[1:]
        out.setdefault(field, message if message.endswith(".") else message + ".")
    return out


def discard_changes(db: Session) -> None:
    """Undo whatever a service flushed before it raised.

    A page that answers a refused form with the form again *returns* normally, so the
    request's transaction would commit; a half-applied change must not go with it.
    """
    db.rollback()
