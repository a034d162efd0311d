"""How a domain error, or any other, reaches a client: RFC 9457 problem details
(``application/problem+json``) on the API, the error page in the browser, or the sign-in
page for a browser that is not signed in. Every answer carries the request's id."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, RedirectResponse, Response
from pydantic import BaseModel
from sqlalchemy.exc import IntegrityError, OperationalError
from starlette.exceptions import HTTPException as StarletteHTTPException

from app.auth.dependencies import KNOWN_PRINCIPAL, authenticate_on_loop
from app.auth.principal import Principal
from app.deps import SESSION_COOKIE
from app.errors import (
    Conflict,
    DomainError,
    FieldError,
    InvalidInput,
    NotAuthenticated,
    field_path,
)
from app.request_ids import request_id_of
from app.web import render_error_page

PROBLEM_JSON = "application/problem+json"
PROBLEM_BASE = "https://camcal.invalid/problems/"
MALFORMED_JSON = "The request body is not valid JSON"
# Titles that say what is wrong, for the errors Starlette and FastAPI raise themselves.
HTTP_TITLES = {
    400: "The request body could not be read",
    404: "Not found",
    405: "Method not allowed",
    413: "The request body is too large",
}


class FieldErrorOut(BaseModel):
    field: str
    rule: str
    message: str


class Problem(BaseModel):
    """RFC 9457 problem details, as every error of the API is reported."""

    type: str
    title: str
    status: int
    detail: str
    errors: list[FieldErrorOut] | None = None
    request_id: str | None = None


def problem(
    status: int,
    title: str,
    detail: str,
    *,
    slug: str,
    errors: Sequence[FieldError] = (),
    extensions: dict[str, Any] | None = None,
    request_id: str | None = None,
) -> JSONResponse:
    body: dict[str, Any] = {
        **(extensions or {}),
        "type": PROBLEM_BASE + slug,
        "title": title,
        "status": status,
        "detail": detail,
    }
    if errors:
        body["errors"] = [e.as_dict() for e in errors]
    if request_id is not None:
        body["request_id"] = request_id
    headers = {"WWW-Authenticate": "Bearer"} if status == 401 else None
    return JSONResponse(body, status_code=status, media_type=PROBLEM_JSON, headers=headers)


def _wants_html(request: Request) -> bool:
    if request.url.path.startswith("/api/"):
        return False
    return "text/html" in request.headers.get("accept", "")


def _known_principal(request: Request) -> Principal | None:
    """The principal the request was already authenticated as, if any."""
    known = request.scope.get("state", {}).get(KNOWN_PRINCIPAL)
    return known if isinstance(known, Principal) else None


async def _chrome_principal(request: Request) -> Principal | None:
    """Who the error page's bar is for. A path no route matched was never authenticated:
    a browser with a session cookie is looked up (one indexed read, as for any page);
    anything wrong with it leaves the page as a stranger sees it."""
    known = _known_principal(request)
    if known is not None:
        return known
    if request.cookies.get(SESSION_COOKIE) is None or "authorization" in request.headers:
        return None
    try:
        return await authenticate_on_loop(request)
    except Exception:  # the error page must render whatever the credential lookup meets
        return None


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(DomainError)
    async def _domain(request: Request, exc: DomainError) -> Response:
        if _wants_html(request):
            if isinstance(exc, NotAuthenticated):
                return RedirectResponse(f"/login?next={request.url.path}", status_code=303)
            principal = await _chrome_principal(request)
            return render_error_page(
                request, exc.status, exc.title, exc.detail, exc.errors, principal
            )
        return problem(
            exc.status,
            exc.title,
            exc.detail,
            slug=exc.slug,
            errors=exc.errors,
            extensions=exc.extensions,
            request_id=request_id_of(request),
        )

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError) -> Response:
        broken = next((e for e in exc.errors() if e.get("type") == "json_invalid"), None)
        if broken is not None:
            # Not a bad field but an unreadable body: say where the JSON breaks.
            reason = str((broken.get("ctx") or {}).get("error", "JSON decode error"))
            at = broken.get("loc", ("body", "?"))[-1]
            return _error(
                request, 400, MALFORMED_JSON, f"{reason} at character {at}", "malformed-json"
            )
        errors = [
            FieldError(field_path(e.get("loc", ())), str(e.get("type", "invalid")), e["msg"])
            for e in exc.errors()
        ]
        detail = "; ".join(f"{e.field}: {e.message}" for e in errors[:5])
        if _wants_html(request):
            principal = await _chrome_principal(request)
            return render_error_page(request, 422, InvalidInput.title, detail, errors, principal)
        return problem(
            422,
            InvalidInput.title,
            detail,
            slug=InvalidInput.slug,
            errors=errors,
            request_id=request_id_of(request),
        )

    @app.exception_handler(IntegrityError)
    async def _integrity(request: Request, exc: IntegrityError) -> Response:
        # Writers lock what they extend, so this is a race the locks did not foresee;
        # the transaction was rolled back whole, and a retry will see the other write.
        return problem(
            409,
            Conflict.title,
            "Someone else changed this record at the same moment; nothing was saved. "
            "Reload and try again.",
            slug=Conflict.slug,
            request_id=request_id_of(request),
        )

    @app.exception_handler(OperationalError)
    async def _database_unavailable(request: Request, exc: OperationalError) -> Response:
        # The database went away (restart, failover, network): nothing was committed, and
        # the pool reconnects on the next checkout, so the client should simply retry.
        response = problem(
            503,
            "The database is not reachable",
            "camcal could not reach its database; nothing was saved. Retry in a moment.",
            slug="database-unavailable",
            request_id=request_id_of(request),
        )
        response.headers["Retry-After"] = "1"
        return response

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> Response:
        status = exc.status_code
        title = HTTP_TITLES.get(status, "The request cannot be answered")
        detail = str(exc.detail)
        principal = None
        if _wants_html(request):
            principal = await _chrome_principal(request)
            if status == 404 and detail == "Not Found":
                # Starlette's own words for a path no route matched: say which.
                detail = f"There is no page at {request.url.path}."
        response = _error(request, status, title, detail, f"http-{status}", principal)
        # What the exception says about itself, such as a 405's ``Allow`` (RFC 9110 §15.5.6).
        response.headers.update(exc.headers or {})
        return response


def _error(
    request: Request,
    status: int,
    title: str,
    detail: str,
    slug: str,
    principal: Principal | None = None,
) -> Response:
    if _wants_html(request):
        return render_error_page(request, status, title, detail, (), principal)
    return problem(status, title, detail, slug=slug, request_id=request_id_of(request))


UNEXPECTED_TITLE = "Something went wrong on our side"
UNEXPECTED_DETAIL = (
    "The error has been logged and nothing was saved. If it happens again, give the "
    "administrator the request id."
)


def unexpected_error_response(request: Request) -> Response:
    """The answer to an exception nothing handled (app.request_ids logs it)."""
    if _wants_html(request):
        try:
            # Only a principal already known: after an unexpected failure the database
            # is not asked again.
            return _error(
                request,
                500,
                UNEXPECTED_TITLE,
                UNEXPECTED_DETAIL,
                "internal-error",
                _known_principal(request),
            )
        except Exception:  # the error page itself failed: the problem body still informs
            pass
    return problem(
        500,
        UNEXPECTED_TITLE,
        UNEXPECTED_DETAIL,
        slug="internal-error",
        request_id=request_id_of(request),
    )
