"""The first-start page behind the setup link: create the first admin, then sign in and
set the laboratory."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated

from fastapi import Form, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from pydantic import SecretStr

from app.auth.dependencies import Public, client_address
from app.auth.passwords import password_problem
from app.auth.roles import Role
from app.auth.schemas import UserCreate
from app.deps import Db
from app.errors import Conflict, InvalidInput
from app.forms import discard_changes, errors_by_field, validate
from app.routing import api_router
from app.setup import service
from app.web import render

router = api_router(prefix="/setup", include_in_schema=False)

LABELS = {
    "name": "Your name",
    "email": "E-mail",
    "password": "Password",
    "password_again": "Password again",
}


def _page(
    request: Request,
    token: str,
    values: Mapping[str, str],
    errors: Mapping[str, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    response = render(
        request,
        "setup/first_admin.html",
        {"token": token, "values": values, "errors": errors or {}, "labels": LABELS},
        status_code=status_code,
    )
    # The token is in the address: keep it out of caches and of other sites' logs.
    response.headers["Cache-Control"] = "no-store"
    response.headers["Referrer-Policy"] = "no-referrer"
    return response


@router.get("/{token}", dependencies=[Public])
def setup_page(request: Request, db: Db, token: str) -> HTMLResponse:
    service.valid_setup_token(db, token)
    return _page(request, token, {})


@router.post("/{token}", dependencies=[Public])
def create_first_admin(
    request: Request,
    db: Db,
    token: str,
    name: Annotated[str, Form(max_length=200)] = "",
    email: Annotated[str, Form(max_length=254)] = "",
    password: Annotated[str, Form(max_length=1000)] = "",
    password_again: Annotated[str, Form(max_length=1000)] = "",
) -> Response:
    service.valid_setup_token(db, token)
    values = {"name": name.strip(), "email": email.strip()}
    try:
        problem = password_problem(password)
        if problem:
            raise InvalidInput.on("password", "password_strength", problem)
        if password != password_again:
            raise InvalidInput.on("password_again", "same", "the two passwords differ")
        data = validate(
            UserCreate,
            {**values, "role": Role.ADMIN.value, "password": SecretStr(password)},
        )
        service.create_first_admin(db, token, data, client_address(request))
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        errors = errors_by_field(exc, unplaced="email")
        return _page(request, token, values, errors, status_code=422)
    return RedirectResponse("/login?next=/laboratory", status_code=303)
