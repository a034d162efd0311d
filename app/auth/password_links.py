"""One-time links by which a person sets their own password: the invitation that comes
with a new account, and the reset an admin makes when a password is lost.

No password ever passes through another person's hands or travels in clear: the admin
hands on a link, which works once, for a limited time, and only until a newer link for the
same person replaces it. Only the link's hash is stored.
"""

from __future__ import annotations

import datetime as dt
import secrets
from enum import StrEnum

from sqlalchemy import select, update
from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth.models import PasswordLink, User
from app.auth.passwords import NO_PASSWORD, hash_password, password_problem
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.secrets import sha256_hex
from app.auth.service import end_sessions, get_user, normalise_email, user_snapshot
from app.db import utcnow
from app.errors import Conflict, InvalidInput, NotFound
from app.records import flush_or_conflict


class LinkPurpose(StrEnum):
    INVITATION = "invitation"
    RESET = "reset"


VALID_FOR = {
    LinkPurpose.INVITATION: dt.timedelta(days=7),
    LinkPurpose.RESET: dt.timedelta(hours=24),
}
LINK_PATH = "/password-link/"


def _new_link(db: Session, actor: Principal, user: User, purpose: LinkPurpose) -> str:
    now = utcnow()
    # A newer link replaces every earlier one still open: only the last one handed on works.
    db.execute(
        update(PasswordLink)
        .where(
            PasswordLink.user_id == user.id,
            PasswordLink.used_at.is_(None),
            PasswordLink.withdrawn_at.is_(None),
        )
        .values(withdrawn_at=now)
    )
    raw = secrets.token_urlsafe(32)
    link = PasswordLink(
        user_id=user.id,
        purpose=purpose.value,
        token_sha256=sha256_hex(raw),
        created_by_user_id=actor.user_id,
        created_at=now,
        expires_at=now + VALID_FOR[purpose],
    )
    db.add(link)
    db.flush()
    record_event(
        db,
        actor,
        f"password_link_{purpose.value}",
        "user",
        user.id,
        after={"link_id": link.id, "expires_at": link.expires_at.isoformat()},
    )
    return raw


def invite_user(
    db: Session, actor: Principal, *, email: str, name: str, role: Role
) -> tuple[User, str]:
    """A new account without a password, and the invitation link to set one."""
    user = User(
        email=normalise_email(email),
        name=name,
        role=role.value,
        password_hash=NO_PASSWORD,
        active=True,
    )
    db.add(user)
    flush_or_conflict(db, f"A user with e-mail {email} already exists.")
    record_event(db, actor, "create", "user", user.id, after=user_snapshot(user))
    return user, _new_link(db, actor, user, LinkPurpose.INVITATION)


def make_reset_link(db: Session, actor: Principal, user_id: int) -> str:
    user = get_user(db, user_id)
    if not user.active:
        raise Conflict("Reactivate the account before making a password link for it.")
    return _new_link(db, actor, user, LinkPurpose.RESET)


def open_link(db: Session, raw: str) -> tuple[PasswordLink, User]:
    """The link behind ``raw`` while it may still be used, or NotFound saying nothing more
    (a stranger learns neither whom a link was for nor why it no longer works)."""
    link = db.scalar(
        select(PasswordLink).where(PasswordLink.token_sha256 == sha256_hex(raw)).with_for_update()
    )
    if (
        link is None
        or link.used_at is not None
        or link.withdrawn_at is not None
        or link.expires_at <= utcnow()
    ):
        raise NotFound(
            "This link is not valid: it was used, it expired, or a newer one replaced it."
        )
    user = get_user(db, link.user_id)
    if not user.active:
        raise NotFound(
            "This link is not valid: it was used, it expired, or a newer one replaced it."
        )
    return link, user


def set_password_by_link(db: Session, raw: str, new: str) -> User:
    """The person's own new password; the link is spent, and every session of theirs ends."""
    link, user = open_link(db, raw)
    problem = password_problem(new, user_inputs=(user.email, user.name))
    if problem:
        raise InvalidInput.on("new_password", "password_strength", problem)
    now = utcnow()
    user.password_hash = hash_password(new)
    user.password_changed_at = now
    link.used_at = now
    end_sessions(db, user.id)
    db.flush()
    who = Principal(user.id, user.email, user.name, Role(user.role), "cookie")
    record_event(db, who, "password_set_by_link", "user", user.id, after={"link_id": link.id})
    return user
