"""Domain errors: what services raise when they refuse. Nothing here knows HTTP; how each
reaches a client (problem details, the error page, the sign-in page) is app.problems.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class FieldError:
    """One bad field: where it is (a path like ``sets[0].readings.N``) and the rule broken."""

    field: str
    rule: str
    message: str

    def as_dict(self) -> dict[str, str]:
        return {"field": self.field, "rule": self.rule, "message": self.message}


class DomainError(Exception):
    status = 400
    slug = "bad-request"
    title = "Bad request"

    def __init__(
        self,
        detail: str,
        *,
        errors: Sequence[FieldError] = (),
        extensions: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(detail)
        self.detail = detail
        self.errors = tuple(errors)
        # RFC 9457 extension members a client can act on (e.g. the missing settings).
        self.extensions = dict(extensions or {})


class InvalidInput(DomainError):
    status = 422
    slug = "validation-error"
    title = "The request is not valid"

    @classmethod
    def on(cls, field: str, rule: str, message: str) -> InvalidInput:
        return cls(f"{field}: {message}", errors=[FieldError(field, rule, message)])


class NotAuthenticated(DomainError):
    status = 401
    slug = "not-authenticated"
    title = "Sign in or send an API token"


class PermissionDenied(DomainError):
    status = 403
    slug = "forbidden"
    title = "Your role does not allow this"


class NotFound(DomainError):
    status = 404
    slug = "not-found"
    title = "No such record"


class Conflict(DomainError):
    status = 409
    slug = "conflict"
    title = "The record's state does not allow this"


class TooManyRequests(DomainError):
    status = 429
    slug = "too-many-requests"
    title = "Too many attempts"


def field_path(loc: Sequence[str | int]) -> str:
    """``("body", "sets", 0, "readings", "N")`` -> ``sets[0].readings.N``."""
    parts = list(loc)
    if parts and parts[0] in ("body", "query", "path", "header", "cookie"):
        parts = parts[1:]
    out = ""
    for part in parts:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "body"
