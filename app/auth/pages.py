"""Sign-in, sign-out and password change in the browser."""

from __future__ import annotations

from typing import Annotated

from fastapi import Form, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from itsdangerous import BadSignature

from app.auth import service
from app.auth.dependencies import (
    Public,
    Viewer,
    client_address,
    session_signer,
)
from app.auth.secrets import same
from app.deps import SESSION_COOKIE, Db
from app.errors import InvalidInput
from app.routing import api_router
from app.schemas import Text
from app.web import LOGIN_CSRF_COOKIE, new_login_csrf, render

router = api_router(include_in_schema=False)


def _safe_next(target: str | None) -> str:
    # Only paths on this site: "//host" and "https://host" would make the login page an
    # open redirect.
    if target and target.startswith("/") and not target.startswith("//"):
        return target
    return "/"


def _login_page(
    request: Request, *, next_path: str, error: str | None = None, status_code: int = 200
) -> HTMLResponse:
    login_csrf = request.cookies.get(LOGIN_CSRF_COOKIE) or new_login_csrf()
    response = render(
        request,
        "auth/login.html",
        {"next": next_path, "error": error, "login_csrf": login_csrf},
        status_code=status_code,
    )
    response.set_cookie(
        LOGIN_CSRF_COOKIE,
        login_csrf,
        httponly=True,
        samesite="strict",
        secure=request.app.state.settings.secure_cookies,
    )
    return response


@router.get("/login", dependencies=[Public])
def login_form(request: Request, next: Text | None = None) -> HTMLResponse:
    return _login_page(request, next_path=_safe_next(next))


@router.post("/login", dependencies=[Public])
def login(
    request: Request,
    db: Db,
    email: Annotated[Text, Form(max_length=254)],
    password: Annotated[str, Form(max_length=1000)],
    csrf_token: Annotated[str, Form(max_length=200)],
    next: Annotated[Text, Form(max_length=2000)] = "/",
) -> Response:
    settings = request.app.state.settings
    expected = request.cookies.get(LOGIN_CSRF_COOKIE)
    if not expected or not same(expected, csrf_token):
        return _login_page(
            request,
            next_path=_safe_next(next),
            error="The sign-in form had expired: please try again.",
            status_code=403,
        )
    outcome = service.sign_in(
        db,
        email,
        password,
        client_address(request),
        max_per_account=settings.login_failures_per_account,
        max_per_address=settings.login_failures_per_address,
        window_s=settings.login_window_s,
        session_lifetime_s=settings.session_lifetime_s,
    )
    if outcome.throttled_message:
        return _login_page(
            request, next_path=_safe_next(next), error=outcome.throttled_message, status_code=429
        )
    if not outcome.ok or outcome.session_token is None:
        return _login_page(
            request, next_path=_safe_next(next), error=service.SIGN_IN_FAILED, status_code=401
        )
    response = RedirectResponse(_safe_next(next), status_code=303)
    signed = session_signer(request.app.state.signing_secret).sign(outcome.session_token)
    response.set_cookie(
        SESSION_COOKIE,
        signed.decode(),
        max_age=settings.session_lifetime_s,
        httponly=True,
        samesite="lax",
        secure=settings.secure_cookies,
    )
    response.delete_cookie(LOGIN_CSRF_COOKIE)
    return response


@router.post("/logout")
def logout(request: Request, db: Db, _: Viewer) -> Response:
    cookie = request.cookies.get(SESSION_COOKIE)
    if cookie is not None:
        try:
            raw = session_signer(request.app.state.signing_secret).unsign(cookie).decode()
        except BadSignature:
            raw = None
        if raw is not None:
            service.sign_out(db, raw)
    response = RedirectResponse("/login", status_code=303)
    response.delete_cookie(SESSION_COOKIE)
    return response


@router.get("/account")
def account(request: Request, actor: Viewer, saved: bool = False) -> HTMLResponse:
    return render(request, "auth/account.html", {"saved": saved}, principal=actor)


@router.post("/account/password")
def change_password(
    request: Request,
    db: Db,
    actor: Viewer,
    current_password: Annotated[str, Form(max_length=1000)],
    new_password: Annotated[str, Form(max_length=1000)],
) -> Response:
    try:
        service.change_password(db, actor, current_password, new_password)
    except InvalidInput as exc:
        return render(
            request,
            "auth/account.html",
            {"errors": {e.field: e.message for e in exc.errors}},
            principal=actor,
            status_code=422,
        )
    return RedirectResponse("/account?saved=true", status_code=303)
