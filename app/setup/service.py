"""First start: while no user exists, a one-time, short-lived setup link lets whoever
started the server create the first admin in the browser.

The link is useless once any user exists, after it was used once, after it expired, and
after the server printed a newer one; each of these looks the same from outside (404),
so the page tells a stranger nothing.
"""

from __future__ import annotations

import datetime as dt
import secrets

from sqlalchemy import delete, func, select, update
from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.models import User
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.schemas import UserCreate
from app.auth.secrets import sha256_hex
from app.auth.service import create_user
from app.db import utcnow
from app.errors import NotFound
from app.setup.models import SetupToken

SETUP_LINK_LIFETIME = dt.timedelta(hours=1)
NOT_FOUND = "There is no such page."


def user_count(db: Session) -> int:
    return int(db.scalar(select(func.count()).select_from(User)) or 0)


def issue_setup_token(db: Session, *, lifetime: dt.timedelta = SETUP_LINK_LIFETIME) -> str | None:
    """A new setup token (the raw value, shown once), or None when a user exists. Any
    earlier unused token stops working: only the latest printed link is valid."""
    if user_count(db) > 0:
        return None
    db.execute(delete(SetupToken).where(SetupToken.used_at.is_(None)))
    raw = secrets.token_urlsafe(32)
    token = SetupToken(token_sha256=sha256_hex(raw), expires_at=utcnow() + lifetime)
    db.add(token)
    db.flush()
    record_event(
        db,
        None,
        "issue",
        "setup_token",
        token.id,
        after={"expires_at": token.expires_at.isoformat()},
        actor_label="camcal serve",
    )
    return raw


def valid_setup_token(db: Session, raw: str) -> SetupToken:
    """The token behind a setup link, if the link still works; else NotFound."""
    token = db.scalar(select(SetupToken).where(SetupToken.token_sha256 == sha256_hex(raw)))
    if (
        token is None
        or token.used_at is not None
        or token.expires_at <= utcnow()
        or user_count(db) > 0
    ):
        raise NotFound(NOT_FOUND)
    return token


def create_first_admin(db: Session, raw: str, data: UserCreate, address: str | None) -> User:
    """The first admin, through the setup link, which is spent by it. The token is
    claimed by a conditional update first, so two submissions cannot both succeed."""
    token = valid_setup_token(db, raw)
    claimed = db.execute(
        update(SetupToken)
        .where(SetupToken.id == token.id, SetupToken.used_at.is_(None))
        .values(used_at=utcnow())
        .execution_options(synchronize_session=False)
    )
    if claimed.rowcount != 1:  # type: ignore[attr-defined]
        raise NotFound(NOT_FOUND)
    user = create_user(
        db, None, data.model_copy(update={"role": Role.ADMIN}), actor_label="setup link"
    )
    actor = Principal(user.id, user.email, user.name, Role.ADMIN, "cookie", address=address)
    record_event(
        db,
        actor,
        "use",
        "setup_token",
        token.id,
        before={"used_at": None},
        after={"used_at": utcnow().isoformat(), "user_id": user.id},
        address=address,
    )
    return user
