"""Sign-in, sign-out and password change in the browser."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import Form, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from itsdangerous import BadSignature

from app.auth import service
from app.auth.dependencies import (
    Public,
    Viewer,
    client_address,
    session_signer,
    session_token_sha256,
)
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.schemas import TokenCreate
from app.auth.secrets import same
from app.auth.throttle import policy_from
from app.deps import SESSION_COOKIE, Db
from app.errors import InvalidInput
from app.forms import FormFields, discard_changes, errors_by_field, validate
from app.pagination import PathId
from app.routing import api_router
from app.schemas import Text
from app.web import LOGIN_CSRF_COOKIE, new_login_csrf, render

router = api_router(include_in_schema=False)


def _safe_next(target: str | None) -> str:
    # Only paths on this site: "//host" and "https://host" would make the login page an
    # open redirect, and so would "/\host" or "/<tab>/host", which browsers read as
    # "//host" (they turn a backslash into a slash and drop tabs and newlines).
    if (
        target
        and target.startswith("/")
        and not target.startswith("//")
        and "\\" not in target
        and not any(ch.isspace() or ord(ch) < 0x20 or ord(ch) == 0x7F for ch in target)
    ):
        return target
    return "/"


def _login_page(
    request: Request,
    *,
    next_path: str,
    error: str | None = None,
    status_code: int = 200,
    notice: str | None = None,
) -> HTMLResponse:
    login_csrf = request.cookies.get(LOGIN_CSRF_COOKIE) or new_login_csrf()
    response = render(
        request,
        "auth/login.html",
        {"next": next_path, "error": error, "login_csrf": login_csrf, "notice": notice},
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
def login_form(
    request: Request, db: Db, next: Text | None = None, password_set: bool = False
) -> HTMLResponse:
    # ``db`` is unused but opens the request's transaction, in which the page's title and
    # footer read the laboratory's name as the admin set it (app.web.chrome_lab_name).
    del db
    notice = "Your password is set: sign in with it." if password_set else None
    return _login_page(request, next_path=_safe_next(next), notice=notice)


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
        policy=policy_from(settings),
        session_lifetime_s=settings.session_lifetime_s,
    )
    if outcome.throttled_message:
        page = _login_page(
            request, next_path=_safe_next(next), error=outcome.throttled_message, status_code=429
        )
        page.headers.update(outcome.headers)
        return page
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
            service.sign_out(db, raw, client_address(request))
    response = RedirectResponse("/login", status_code=303)
    response.delete_cookie(SESSION_COOKIE)
    return response


def account_page(
    request: Request, db: Db, actor: Principal, status_code: int = 200, **context: object
) -> HTMLResponse:
    tokens = service.list_tokens(db, actor, everyone=False)
    context["tokens"] = tokens
    context["live_tokens"] = sum(1 for t in tokens if t.revoked_at is None)
    context["roles"] = [(r.value, r.value.title()) for r in Role if actor.role.at_least(r)]
    return render(request, "auth/account.html", context, principal=actor, status_code=status_code)


@router.get("/account")
def account(request: Request, db: Db, actor: Viewer, saved: bool = False) -> HTMLResponse:
    return account_page(request, db, actor, saved=saved)


@router.post("/account/tokens")
def create_own_token(request: Request, db: Db, actor: Viewer, fields: FormFields) -> Response:
    """A token of one's own, shown this once on the page that answers."""
    data: dict[str, Any] = {"name": fields.get("token_name", "")}
    if fields.get("token_role"):
        data["role"] = fields["token_role"]
    try:
        token, raw = service.create_token(db, actor, validate(TokenCreate, data))
    except InvalidInput as exc:
        discard_changes(db)
        errors = errors_by_field(exc, rename={"name": "token_name", "role": "token_role"})
        return account_page(request, db, actor, status_code=422, token_errors=errors)
    return account_page(request, db, actor, new_token=raw, new_token_name=token.name)


@router.post("/account/tokens/{token_id}/revoke")
def revoke_own_token(db: Db, actor: Viewer, token_id: PathId) -> Response:
    service.revoke_token(db, actor, token_id)
    return RedirectResponse("/account", status_code=303)


@router.post("/account/password")
def change_password(
    request: Request,
    db: Db,
    actor: Viewer,
    current_password: Annotated[str, Form(max_length=1000)],
    new_password: Annotated[str, Form(max_length=1000)],
    revoke_tokens: Annotated[bool, Form()] = False,
) -> Response:
    try:
        service.change_password(
            db,
            actor,
            current_password,
            new_password,
            keep_session_sha256=session_token_sha256(request),
            revoke_tokens=revoke_tokens,
        )
    except InvalidInput as exc:
        discard_changes(db)
        return account_page(
            request, db, actor, status_code=422, errors={e.field: e.message for e in exc.errors}
        )
    return RedirectResponse("/account?saved=true", status_code=303)
