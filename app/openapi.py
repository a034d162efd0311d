"""The OpenAPI document, made true from what each route declares.

FastAPI writes the paths and schemas; this adds what it cannot know: the two ways to
authenticate (securitySchemes), each operation's ``security`` from its access rule, the
``Idempotency-Key`` header where the idempotency layer honours it, and the error
responses an operation can really give, worked out from its access rule, path
parameters, method and dependencies rather than listed by hand per route.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from fastapi import FastAPI
from fastapi.dependencies.models import Dependant
from fastapi.openapi.utils import get_openapi
from fastapi.routing import APIRoute, iter_route_contexts

from app.auth.roles import Role
from app.deps import SESSION_COOKIE, get_db
from app.idempotency.service import HEADER as IDEMPOTENCY_HEADER
from app.idempotency.service import MAX_KEY_LENGTH
from app.problems import Problem
from app.route_facts import ACCESS_KEY, is_read_only, keeps_idempotency_keys

BEARER = "bearerToken"
COOKIE = "sessionCookie"
PROBLEM_SCHEMA = {"$ref": "#/components/schemas/Problem"}
LOWEST_ROLE = min(Role, key=lambda role: role.rank).value
UNSAFE = frozenset({"POST", "PUT", "PATCH", "DELETE"})

SECURITY_SCHEMES: dict[str, Any] = {
    BEARER: {
        "type": "http",
        "scheme": "bearer",
        "description": (
            "An API token: `camcal create-token EMAIL` on the server, or the account page's "
            "tokens (`POST /api/v1/tokens`). Send `Authorization: Bearer TOKEN`. A token's "
            "role never exceeds its owner's current role. No CSRF token is needed."
        ),
    },
    COOKIE: {
        "type": "apiKey",
        "in": "cookie",
        "name": SESSION_COOKIE,
        "description": (
            "The browser's signed session cookie, set by signing in at `/login`. Every "
            "unsafe request (POST, PATCH, DELETE) with it must echo the page's CSRF token, "
            "as the `X-CSRF-Token` header or the `csrf_token` form field; without it the "
            "answer is 403."
        ),
    },
}

# Why each status can happen; which operations get it is decided by RULES below.
DESCRIPTIONS: dict[int, str] = {
    400: "The body could not be read (malformed JSON, a broken form)",
    401: "Not signed in, or the API token is not valid",
    403: "The role does not allow this, or the CSRF token is missing",
    404: "No such record",
    409: "The record's state does not allow this, or a concurrent write or Idempotency-Key",
    413: "The request body is larger than this operation accepts (CONVENTIONS.md, Limits)",
    422: "The request is not valid: every bad field is named",
    503: "The database is not reachable: retry",
}


@dataclass(frozen=True)
class Operation:
    """What decides an operation's possible answers."""

    method: str
    path: str
    access: str
    uses_database: bool
    writes: bool
    honours_key: bool
    has_input: bool
    has_body: bool

    @property
    def authenticated(self) -> bool:
        return not self.access.startswith("public")

    @property
    def has_path_ids(self) -> bool:
        return "{" in self.path

    @property
    def can_be_forbidden(self) -> bool:
        """A role above the lowest is needed, or a cookie's CSRF token is checked."""
        minimum = self.access.split(",")[0]
        return self.authenticated and (minimum != LOWEST_ROLE or self.method in UNSAFE)


RULES: dict[int, Callable[[Operation], bool]] = {
    400: lambda op: op.has_body,
    401: lambda op: op.authenticated,
    403: lambda op: op.can_be_forbidden,
    # Public lookups (certificate verification) answer an unknown number in their body.
    404: lambda op: op.has_path_ids and op.authenticated,
    409: lambda op: op.writes or op.honours_key,
    413: lambda op: op.method in UNSAFE,
    422: lambda op: op.has_input or op.honours_key,
    # The credential lookup reads the database too.
    503: lambda op: op.uses_database or op.authenticated,
}


def error_statuses(op: Operation) -> list[int]:
    return [status for status, applies in RULES.items() if applies(op)]


def _uses(dependant: Dependant, call: object) -> bool:
    return any(d.call is call or _uses(d, call) for d in dependant.dependencies)


def operations(app: FastAPI, spec: dict[str, Any]) -> dict[tuple[str, str], Operation]:
    found: dict[tuple[str, str], Operation] = {}
    for context in iter_route_contexts(app.routes):
        route, path = context.original_route, context.path_format
        if not isinstance(route, APIRoute) or path is None or path not in spec["paths"]:
            continue
        uses_database = _uses(route.dependant, get_db)
        for method in route.methods or ():
            operation = spec["paths"][path].get(method.lower())
            if operation is None:
                continue
            found[(method, path)] = Operation(
                method=method,
                path=path,
                access=str(operation.get(ACCESS_KEY, "")),
                uses_database=uses_database,
                writes=method in UNSAFE and uses_database and not is_read_only(route.endpoint),
                honours_key=method == "POST" and uses_database and keeps_idempotency_keys(route),
                has_input=bool(operation.get("parameters") or operation.get("requestBody")),
                has_body="requestBody" in operation,
            )
    return found


# A route that answers an error the rules cannot see (a 404 without a path id, say)
# names it in ``openapi_extra={EXTRA_ERRORS: [404]}``.
EXTRA_ERRORS = "x-camcal-errors"


def _responses(
    op: Operation, declared: dict[str, Any], extra: list[int] | None = None
) -> dict[str, Any]:
    # FastAPI's own 422 (HTTPValidationError) is not what camcal answers: replaced.
    responses = {code: r for code, r in declared.items() if not code.startswith(("4", "5"))}
    for status in sorted(set(error_statuses(op)) | set(extra or ())):
        responses[str(status)] = {
            "description": DESCRIPTIONS[status],
            "content": {"application/problem+json": {"schema": PROBLEM_SCHEMA}},
        }
    return responses


IDEMPOTENCY_PARAMETER: dict[str, Any] = {
    "name": IDEMPOTENCY_HEADER,
    "in": "header",
    "required": False,
    "description": (
        "A key of the client's choosing: a retry with the same key and the same body gets "
        "the first answer again (header `Idempotent-Replayed: true`) instead of a second "
        "write; the same key with a different body is refused with 422."
    ),
    "schema": {"type": "string", "minLength": 1, "maxLength": MAX_KEY_LENGTH},
}


def security_of(op: Operation) -> list[dict[str, list[str]]]:
    if not op.authenticated:
        return []
    signed_in: list[dict[str, list[str]]] = [{BEARER: []}, {COOKIE: []}]
    # "viewer, or public when CAMCAL_OPEN_REDUCTIONS": {} is OpenAPI's "or no credential".
    return [*signed_in, {}] if "or public" in op.access else signed_in


def describe(app: FastAPI) -> dict[str, Any]:
    spec = get_openapi(
        title=app.title,
        version=app.version,
        summary=app.summary,
        description=app.description,
        routes=app.routes,
    )
    components = spec.setdefault("components", {})
    components["securitySchemes"] = SECURITY_SCHEMES
    schemas = components.setdefault("schemas", {})
    schemas["Problem"] = Problem.model_json_schema(ref_template="#/components/schemas/{model}")
    schemas.update(schemas["Problem"].pop("$defs", {}))
    for (method, path), op in operations(app, spec).items():
        operation = spec["paths"][path][method.lower()]
        operation["security"] = security_of(op)
        if op.honours_key:
            operation.setdefault("parameters", []).append(IDEMPOTENCY_PARAMETER)
        extra = operation.pop(EXTRA_ERRORS, None)
        operation["responses"] = _responses(op, operation.get("responses", {}), extra)
    for unused in ("HTTPValidationError", "ValidationError"):
        schemas.pop(unused, None)
    return spec


def install_openapi(app: FastAPI) -> None:
    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = describe(app)
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
