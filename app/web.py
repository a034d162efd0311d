"""The one Jinja2 environment, and full-page-or-fragment rendering for htmx."""

from __future__ import annotations

import secrets
from collections.abc import Mapping, Sequence
from typing import Any

from fastapi import Request
from fastapi.responses import HTMLResponse, Response
from jinja2_fragments.fastapi import Jinja2Blocks

from app import __version__, resources
from app.auth.dependencies import csrf_token_for
from app.auth.principal import Principal
from app.deps import SESSION_COOKIE, request_transaction
from app.errors import FieldError
from app.laboratory.service import effective_laboratory
from app.request_ids import request_id_of

TEMPLATES_DIR = resources.TEMPLATES_DIR
STATIC_DIR = resources.STATIC_DIR
LOGIN_CSRF_COOKIE = "camcal_login_csrf"

# static/ too: the certificate's stylesheet (static/css/certificate.css) is linked by the
# browser pages and rendered by name into the PDF.
templates = Jinja2Blocks(directory=[str(TEMPLATES_DIR), str(STATIC_DIR)])
# The templates ship with the code and change only with a new release (and a restart):
# no need to stat every template file on every render to see whether it changed.
templates.env.auto_reload = False
templates.env.globals["camcal_version"] = __version__


def is_htmx(request: Request) -> bool:
    return request.headers.get("HX-Request") == "true"


def csrf_token(request: Request) -> str | None:
    cookie = request.cookies.get(SESSION_COOKIE)
    if cookie is None:
        return None
    return csrf_token_for(request.app.state.signing_secret, cookie)


def chrome_lab_name(request: Request) -> str:
    """The laboratory's name for page titles and footers, "camcal" while it is unset.
    Read in the request's own transaction when it has one still open (an error page
    rendered after a rollback falls back to the environment's default)."""
    settings = request.app.state.settings
    transaction = request_transaction(request)
    if transaction is not None and not transaction.finished:
        name = effective_laboratory(transaction.session, settings).name
    else:
        name = settings.lab_name
    return str(name or "camcal")


def render(
    request: Request,
    template: str,
    context: Mapping[str, Any],
    *,
    principal: Principal | None = None,
    block: str | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    """The whole page, or for an htmx request only the named block of it."""
    full_context = {
        "request": request,
        "principal": principal,
        "csrf_token": csrf_token(request),
        "lab_name": chrome_lab_name(request),
        **context,
    }
    response = templates.TemplateResponse(
        request,
        template,
        full_context,
        status_code=status_code,
        block_name=block if block and is_htmx(request) else None,
    )
    response.headers["Vary"] = "HX-Request"
    assert isinstance(response, HTMLResponse)
    return response


def new_login_csrf() -> str:
    return secrets.token_urlsafe(24)


def render_error_page(
    request: Request,
    status_code: int,
    title: str,
    detail: str,
    errors: Sequence[FieldError],
    principal: Principal | None = None,
) -> Response:
    """The error page; with ``principal``, inside the signed-in person's bar, so that a
    404 or a refusal is not a dead end."""
    return render(
        request,
        "error.html",
        {
            "status_code": status_code,
            "title": title,
            "detail": detail,
            "errors": errors,
            "request_id": request_id_of(request),
        },
        principal=principal,
        status_code=status_code,
    )
