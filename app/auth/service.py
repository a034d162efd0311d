"""Accounts, sign-in with throttling, browser sessions and API tokens."""

from __future__ import annotations

import datetime as dt
import secrets
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.orm import InstrumentedAttribute, Session

from app.audit.service import record_event, snapshot
from app.auth.models import ApiToken, LoginAttempt, User, WebSession
from app.auth.passwords import hash_password, password_problem, verify_password
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.schemas import TokenCreate, UserCreate, UserUpdate
from app.auth.secrets import new_token, sha256_hex
from app.db import utcnow
from app.errors import Conflict, InvalidInput, NotFound
from app.records import flush_or_conflict, get_or_404, refuse_null_for_required

SIGN_IN_FAILED = "The e-mail address or the password is not right."
_USER_HIDDEN = ("password_hash",)


def normalise_email(email: str) -> str:
    return email.strip().lower()


def _user_snapshot(user: User) -> dict[str, object]:
    return snapshot(user, exclude=_USER_HIDDEN)


def create_user(
    db: Session, actor: Principal | None, data: UserCreate, *, actor_label: str = "command line"
) -> User:
    """A new user; ``actor_label`` says who made it when no signed-in person did."""
    password = data.password.get_secret_value()
    problem = password_problem(password)
    if problem:
        raise InvalidInput.on("password", "password_strength", problem)
    user = User(
        email=normalise_email(data.email),
        name=data.name,
        role=data.role.value,
        password_hash=hash_password(password),
        active=True,
    )
    db.add(user)
    flush_or_conflict(db, f"A user with e-mail {data.email} already exists.")
    record_event(
        db,
        actor,
        "create",
        "user",
        user.id,
        after=_user_snapshot(user),
        actor_label=actor_label if actor is None else None,
    )
    return user


def get_user(db: Session, user_id: int) -> User:
    return get_or_404(db, User, user_id, "user")


def user_by_email(db: Session, email: str) -> User | None:
    return db.scalar(select(User).where(User.email == normalise_email(email)))


def list_users(db: Session, *, limit: int, offset: int) -> list[User]:
    return list(db.scalars(select(User).order_by(User.email).limit(limit).offset(offset)))


def update_user(db: Session, actor: Principal, user_id: int, data: UserUpdate) -> User:
    user = get_user(db, user_id)
    changes = data.model_dump(exclude_unset=True)
    refuse_null_for_required(user, changes)
    if user.id == actor.user_id and (
        changes.get("active") is False or changes.get("role") not in (None, Role.ADMIN)
    ):
        raise Conflict("You cannot deactivate yourself or lower your own role.")
    before = _user_snapshot(user)
    if "name" in changes:
        user.name = changes["name"]
    if "role" in changes and changes["role"] is not None:
        user.role = Role(changes["role"]).value
    if "active" in changes and changes["active"] is not None and changes["active"] != user.active:
        user.active = changes["active"]
        user.deactivated_at = None if user.active else utcnow()
        if not user.active:
            _end_sessions(db, user.id)
    db.flush()
    after = _user_snapshot(user)
    diff = {k: v for k, v in after.items() if before.get(k) != v}
    if diff:
        action = (
            "role_changed"
            if "role" in diff
            else ("deactivate" if diff.get("active") is False else "update")
        )
        record_event(
            db,
            actor,
            action,
            "user",
            user.id,
            before={k: before[k] for k in diff},
            after=diff,
        )
    return user


def _end_sessions(db: Session, user_id: int) -> None:
    now = utcnow()
    for web_session in db.scalars(
        select(WebSession).where(WebSession.user_id == user_id, WebSession.ended_at.is_(None))
    ):
        web_session.ended_at = now


def change_password(db: Session, actor: Principal, current: str, new: str) -> None:
    user = get_user(db, actor.user_id)
    if not verify_password(current, user.password_hash):
        raise InvalidInput.on("current_password", "matches", "the current password is not right")
    problem = password_problem(new)
    if problem:
        raise InvalidInput.on("new_password", "password_strength", problem)
    if current == new:
        raise InvalidInput.on("new_password", "differs", "must differ from the current password")
    user.password_hash = hash_password(new)
    user.password_changed_at = utcnow()
    db.flush()
    record_event(db, actor, "password_changed", "user", user.id)


def set_password(db: Session, email: str, new: str) -> User:
    """The command line's way back in when an admin lost their password."""
    user = user_by_email(db, email)
    if user is None:
        raise NotFound(f"There is no user {email}.")
    problem = password_problem(new)
    if problem:
        raise InvalidInput.on("password", "password_strength", problem)
    user.password_hash = hash_password(new)
    user.password_changed_at = utcnow()
    _end_sessions(db, user.id)
    db.flush()
    record_event(db, None, "password_reset", "user", user.id, actor_label="command line")
    return user


@dataclass(frozen=True)
class SignIn:
    """The outcome of a sign-in: a user and a new session, or why not."""

    user: User | None = None
    session_token: str | None = None
    throttled_message: str | None = None

    @property
    def ok(self) -> bool:
        return self.session_token is not None


def _recent_failures(
    db: Session, column: InstrumentedAttribute[str], value: str, since: dt.datetime
) -> int:
    count = db.scalar(
        select(func.count())
        .select_from(LoginAttempt)
        .where(column == value, LoginAttempt.succeeded.is_(False), LoginAttempt.at >= since)
    )
    return int(count or 0)


def sign_in(
    db: Session,
    email: str,
    password: str,
    address: str,
    *,
    max_per_account: int,
    max_per_address: int,
    window_s: int,
    session_lifetime_s: int,
) -> SignIn:
    """Check a password, with throttling per account and per address.

    A wrong e-mail and a wrong password give the same outcome (and cost the same time).
    Every failure is recorded and audited, so the caller returns its refusal as a response
    rather than raising: the request's transaction must commit.
    """
    email = normalise_email(email)
    since = utcnow() - dt.timedelta(seconds=window_s)
    if (
        _recent_failures(db, LoginAttempt.email, email, since) >= max_per_account
        or _recent_failures(db, LoginAttempt.address, address, since) >= max_per_address
    ):
        record_event(
            db, None, "login_throttled", "login", email, actor_label=email, address=address
        )
        return SignIn(
            throttled_message=(
                f"Too many failed sign-ins: wait {window_s // 60} minutes and try again."
            )
        )
    user = user_by_email(db, email)
    usable = user is not None and user.active
    ok = verify_password(password, user.password_hash if usable and user else None)
    db.add(LoginAttempt(email=email, address=address, succeeded=ok))
    if not ok or user is None:
        record_event(db, None, "login_failed", "login", email, actor_label=email, address=address)
        db.flush()
        return SignIn()
    raw = secrets.token_urlsafe(32)
    db.add(
        WebSession(
            user_id=user.id,
            token_sha256=sha256_hex(raw),
            expires_at=utcnow() + dt.timedelta(seconds=session_lifetime_s),
        )
    )
    db.flush()
    return SignIn(user, raw)


def sign_out(db: Session, raw_session_token: str) -> None:
    web_session = db.scalar(
        select(WebSession).where(WebSession.token_sha256 == sha256_hex(raw_session_token))
    )
    if web_session is not None and web_session.ended_at is None:
        web_session.ended_at = utcnow()


def create_token(db: Session, actor: Principal, data: TokenCreate) -> tuple[ApiToken, str]:
    role = data.role or actor.role
    if not actor.role.at_least(role):
        raise InvalidInput.on(
            "role", "not_above_owner", f"cannot exceed your own role ({actor.role.value})"
        )
    raw = new_token()
    token = ApiToken(
        user_id=actor.user_id,
        name=data.name,
        role=role.value,
        prefix=raw[:10],
        token_sha256=sha256_hex(raw),
    )
    db.add(token)
    db.flush()
    record_event(
        db,
        actor,
        "token_created",
        "api_token",
        token.id,
        after=snapshot(token, exclude=("token_sha256",)),
    )
    return token, raw


def create_token_for(db: Session, email: str, name: str, role: Role | None) -> tuple[ApiToken, str]:
    user = user_by_email(db, email)
    if user is None or not user.active:
        raise NotFound(f"There is no active user {email}.")
    owner = Principal(user.id, user.email, user.name, Role(user.role), "cli")
    return create_token(db, owner, TokenCreate(name=name, role=role))


def list_tokens(db: Session, actor: Principal, *, everyone: bool) -> list[ApiToken]:
    query = select(ApiToken).order_by(ApiToken.id)
    if not (everyone and actor.role == Role.ADMIN):
        query = query.where(ApiToken.user_id == actor.user_id)
    return list(db.scalars(query))


def revoke_token(db: Session, actor: Principal, token_id: int) -> ApiToken:
    token = db.get(ApiToken, token_id)
    if token is None or (token.user_id != actor.user_id and actor.role != Role.ADMIN):
        # A stranger's token is as absent as a missing one: ids are not an oracle.
        raise NotFound(f"You have no token with id {token_id}.")
    if token.revoked_at is None:
        token.revoked_at = utcnow()
        db.flush()
        record_event(
            db,
            actor,
            "token_revoked",
            "api_token",
            token.id,
            before={"revoked_at": None},
            after={"revoked_at": token.revoked_at.isoformat()},
        )
    return token
