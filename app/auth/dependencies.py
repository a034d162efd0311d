"""Who may call a route: every route declares it with ``require(Role.X)`` or ``public``.

Browsers authenticate with a signed session cookie and must echo a CSRF token on every
unsafe request; token clients send ``Authorization: Bearer TOKEN`` and need no CSRF token,
since a bearer token is never sent by a browser on its own.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import hmac
from collections.abc import Awaitable, Callable
from typing import Annotated, Any

from fastapi import Depends, Request
from itsdangerous import BadSignature, Signer
from sqlalchemy import Connection, bindparam, select, update
from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from app.auth.models import ApiToken, User, WebSession
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.secrets import same, sha256_hex
from app.db import Database, utcnow
from app.deps import SAFE_METHODS, SESSION_COOKIE, Db, get_database
from app.errors import NotAuthenticated, PermissionDenied

CSRF_FIELD = "csrf_token"
CSRF_HEADER = "X-CSRF-Token"
# last_used_at is a hint for the token's owner, not a log: write it at most this often.
LAST_USED_RESOLUTION = dt.timedelta(seconds=60)
# Where a request keeps the principal once looked up (app.body_limits looks before the
# body is read, the role dependency after).
KNOWN_PRINCIPAL = "camcal_principal"


def _secret(request: Request) -> str:
    secret: str = request.app.state.signing_secret
    return secret


def session_signer(secret: str) -> Signer:
    return Signer(secret, salt="camcal-session")


def csrf_token_for(secret: str, session_cookie: str) -> str:
    return hmac.new(secret.encode(), b"csrf|" + session_cookie.encode(), hashlib.sha256).hexdigest()


def session_token_sha256(request: Request) -> str | None:
    """The hash of the request's own browser session token (None without a valid cookie)."""
    cookie = request.cookies.get(SESSION_COOKIE)
    if cookie is None:
        return None
    try:
        raw = session_signer(_secret(request)).unsign(cookie).decode()
    except BadSignature:
        return None
    return sha256_hex(raw)


def client_address(request: Request) -> str:
    return request.client.host if request.client else "unknown"


async def csrf_guard(request: Request) -> None:
    if request.method in SAFE_METHODS or "authorization" in request.headers:
        return
    cookie = request.cookies.get(SESSION_COOKIE)
    if cookie is None:
        return
    sent = request.headers.get(CSRF_HEADER)
    if sent is None and request.headers.get("content-type", "").startswith(
        ("application/x-www-form-urlencoded", "multipart/form-data")
    ):
        field = (await request.form()).get(CSRF_FIELD)
        sent = field if isinstance(field, str) else None
    if not sent or not same(sent, csrf_token_for(_secret(request), cookie)):
        raise PermissionDenied(
            "The form's security token is missing or out of date: reload the page and try again."
        )


# Columns, not entities: authentication runs on every request, and selecting plain
# columns skips the ORM's identity map (measured several times faster).
_TOKEN_LOOKUP = (
    select(
        ApiToken.id,
        ApiToken.token_sha256,
        ApiToken.role,
        ApiToken.revoked_at,
        ApiToken.last_used_at,
        User.id,
        User.email,
        User.name,
        User.role,
        User.active,
    )
    .join(User, User.id == ApiToken.user_id)
    .where(ApiToken.token_sha256 == bindparam("digest"))
)
_SESSION_LOOKUP = (
    select(
        WebSession.ended_at,
        WebSession.expires_at,
        User.id,
        User.email,
        User.name,
        User.role,
        User.active,
    )
    .join(User, User.id == WebSession.user_id)
    .where(WebSession.token_sha256 == bindparam("digest"))
)


def authenticate(request: Request, db: Session | Connection) -> Principal | None:
    """The principal behind the request's credentials, None when it carries none.

    Credentials that are present but wrong are an error, never a silent fall-back to
    anonymous. Runs on a worker thread: it may write the token's last-used hint.
    """
    principal, touch = _lookup(request, db)
    if touch is not None:
        _touch_token(get_database(request), *touch)
    return principal


async def authenticate_on_loop(request: Request) -> Principal | None:
    """authenticate() on the event loop, on the loop's own connection: a credential
    lookup is one indexed read, cheaper than the hop to a worker thread. The token's
    last-used hint, a write that may queue for the write lock, still goes to a thread."""
    known = request.scope.get("state", {}).get(KNOWN_PRINCIPAL)
    if isinstance(known, Principal):
        return known
    engine = get_database(request).loop_engine
    try:
        with engine.connect() as connection:
            principal, touch = _lookup(request, connection)
    except DBAPIError as error:
        if not error.connection_invalidated:
            raise
        # The pooled connection died (the database restarted): once more, on a new one.
        with engine.connect() as connection:
            principal, touch = _lookup(request, connection)
    if touch is not None:
        await run_in_threadpool(_touch_token, get_database(request), *touch)
    if principal is not None:
        setattr(request.state, KNOWN_PRINCIPAL, principal)
    return principal


# A token whose last-used hint is due: its id and the time to write.
_Touch = tuple[int, dt.datetime]


def _lookup(request: Request, db: Session | Connection) -> tuple[Principal | None, _Touch | None]:
    address = client_address(request)
    header = request.headers.get("authorization")
    if header is not None:
        scheme, _, raw = header.partition(" ")
        if scheme.lower() != "bearer" or not raw.strip():
            raise NotAuthenticated("Send the API token as 'Authorization: Bearer TOKEN'.")
        return _from_token(db, raw.strip(), address)
    cookie = request.cookies.get(SESSION_COOKIE)
    if cookie is not None:
        return _from_cookie(request, db, cookie, address), None
    return None, None


def _from_token(
    db: Session | Connection, raw: str, address: str
) -> tuple[Principal, _Touch | None]:
    digest = sha256_hex(raw)
    row = db.execute(_TOKEN_LOOKUP, {"digest": digest}).first()
    if row is None:
        raise NotAuthenticated("The API token is not valid.")
    token_id, stored, token_role, revoked_at, last_used_at, user_id, email, name, role, active = row
    if not same(stored, digest) or revoked_at is not None or not active:
        raise NotAuthenticated("The API token has been revoked or its owner deactivated.")
    now = utcnow()
    due = last_used_at is None or now - last_used_at >= LAST_USED_RESOLUTION
    effective = min(Role(token_role), Role(role), key=lambda r: r.rank)
    principal = Principal(user_id, email, name, effective, "token", token_id, address)
    return principal, (token_id, now) if due else None


def _touch_token(database: Database, token_id: int, now: dt.datetime) -> None:
    # A short transaction of its own, begun before the request's: never nested in it.
    with database.transaction() as db:
        db.execute(update(ApiToken).where(ApiToken.id == token_id).values(last_used_at=now))


def _from_cookie(
    request: Request, db: Session | Connection, cookie: str, address: str
) -> Principal | None:
    try:
        raw = session_signer(_secret(request)).unsign(cookie).decode()
    except BadSignature:
        return None
    row = db.execute(_SESSION_LOOKUP, {"digest": sha256_hex(raw)}).first()
    if row is None:
        return None
    ended_at, expires_at, user_id, email, name, role, active = row
    if ended_at is not None or expires_at <= utcnow() or not active:
        return None
    return Principal(user_id, email, name, Role(role), "cookie", None, address)


def require(minimum: Role) -> Callable[..., Awaitable[Principal]]:
    """A dependency admitting principals whose role is at least ``minimum``.

    It runs on the event loop, before the route's parameters are checked: a stranger gets
    401 and a lower role 403 whatever they send.
    """

    async def dependency(
        request: Request, _csrf: Annotated[None, Depends(csrf_guard)]
    ) -> Principal:
        principal = await authenticate_on_loop(request)
        if principal is None:
            raise NotAuthenticated("Sign in, or send an API token, to use this.")
        if not principal.role.at_least(minimum):
            raise PermissionDenied(
                f"This needs the {minimum.value} role or higher; you act as {principal.role.value}."
            )
        return principal

    dependency.camcal_access = minimum.value  # type: ignore[attr-defined]
    return dependency


def optional_principal(request: Request, db: Db) -> Principal | None:
    return authenticate(request, db)


async def public() -> None:
    """Marks a route as open to anyone, by design. Async, as every dependency of a
    ``short_read`` route must be (app.routing): a plain ``def`` would cost a thread hop."""


public.camcal_access = "public"  # type: ignore[attr-defined]


def access_of(call: Any) -> str | None:
    access = getattr(call, "camcal_access", None)
    return access if isinstance(access, str) else None


Viewer = Annotated[Principal, Depends(require(Role.VIEWER))]
Technician = Annotated[Principal, Depends(require(Role.TECHNICIAN))]
Reviewer = Annotated[Principal, Depends(require(Role.REVIEWER))]
Admin = Annotated[Principal, Depends(require(Role.ADMIN))]
Public = Depends(public)
