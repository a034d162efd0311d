"""Accounts, sign-in with throttling, browser sessions and API tokens."""

from __future__ import annotations

import datetime as dt
import math
import secrets
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.audit.models import AuditEvent
from app.audit.service import record_event, snapshot
from app.auth import throttle
from app.auth.models import ApiToken, LoginAttempt, User, WebSession
from app.auth.passwords import hash_password, password_problem, verify_password
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.schemas import TokenCreate, UserCreate, UserUpdate
from app.auth.secrets import new_token, sha256_hex
from app.auth.throttle import ThrottlePolicy
from app.db import utcnow
from app.errors import Conflict, InvalidInput, NotFound
from app.records import flush_or_conflict, get_or_404, refuse_null_for_required

SIGN_IN_FAILED = "The e-mail address or the password is not right."
_USER_HIDDEN = ("password_hash",)


def normalise_email(email: str) -> str:
    return email.strip().lower()


def user_snapshot(user: User) -> dict[str, object]:
    return snapshot(user, exclude=_USER_HIDDEN)


def create_user(
    db: Session, actor: Principal | None, data: UserCreate, *, actor_label: str = "command line"
) -> User:
    """A new user; ``actor_label`` says who made it when no signed-in person did."""
    password = data.password.get_secret_value()
    problem = password_problem(password, user_inputs=(data.email, data.name))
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
        after=user_snapshot(user),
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
    before = user_snapshot(user)
    if "name" in changes:
        user.name = changes["name"]
    if "role" in changes and changes["role"] is not None:
        user.role = Role(changes["role"]).value
    if "active" in changes and changes["active"] is not None and changes["active"] != user.active:
        user.active = changes["active"]
        user.deactivated_at = None if user.active else utcnow()
        if not user.active:
            end_sessions(db, user.id)
            # For good: reactivating the account later must not bring old tokens back.
            revoked = _revoke_tokens(db, user.id)
            if revoked:
                record_event(
                    db, actor, "tokens_revoked", "user", user.id, after={"tokens": revoked}
                )
    db.flush()
    after = user_snapshot(user)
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


def end_sessions(db: Session, user_id: int, *, keep_sha256: str | None = None) -> int:
    """End the user's open browser sessions (but the one whose token hashes to
    ``keep_sha256``); returns how many were ended."""
    now = utcnow()
    ended = 0
    query = select(WebSession).where(WebSession.user_id == user_id, WebSession.ended_at.is_(None))
    if keep_sha256 is not None:
        query = query.where(WebSession.token_sha256 != keep_sha256)
    for web_session in db.scalars(query):
        web_session.ended_at = now
        ended += 1
    return ended


def _revoke_tokens(db: Session, user_id: int) -> list[int]:
    """Revoke every live API token of the user, for good; returns their ids."""
    now = utcnow()
    revoked = []
    for token in db.scalars(
        select(ApiToken).where(ApiToken.user_id == user_id, ApiToken.revoked_at.is_(None))
    ):
        token.revoked_at = now
        revoked.append(token.id)
    return revoked


def live_token_counts(db: Session) -> dict[int, int]:
    """Per user id, how many API tokens are not revoked."""
    rows = db.execute(
        select(ApiToken.user_id, func.count())
        .where(ApiToken.revoked_at.is_(None))
        .group_by(ApiToken.user_id)
    )
    return {int(user_id): int(count) for user_id, count in rows}


def change_password(
    db: Session,
    actor: Principal,
    current: str,
    new: str,
    *,
    keep_session_sha256: str | None = None,
    revoke_tokens: bool = False,
) -> None:
    """A new password for the actor. Every other browser session of theirs ends (whoever
    knew the old password is signed out); their API tokens too if they ask."""
    user = get_user(db, actor.user_id)
    if not verify_password(current, user.password_hash):
        raise InvalidInput.on("current_password", "matches", "the current password is not right")
    problem = password_problem(new, user_inputs=(user.email, user.name))
    if problem:
        raise InvalidInput.on("new_password", "password_strength", problem)
    if current == new:
        raise InvalidInput.on("new_password", "differs", "must differ from the current password")
    user.password_hash = hash_password(new)
    user.password_changed_at = utcnow()
    ended = end_sessions(db, user.id, keep_sha256=keep_session_sha256)
    revoked = _revoke_tokens(db, user.id) if revoke_tokens else []
    db.flush()
    record_event(
        db,
        actor,
        "password_changed",
        "user",
        user.id,
        after={"other_sessions_ended": ended, "tokens_revoked": revoked},
    )


def set_password(db: Session, email: str, new: str) -> User:
    """The command line's way back in when an admin lost their password."""
    user = user_by_email(db, email)
    if user is None:
        raise NotFound(f"There is no user {email}.")
    problem = password_problem(new, user_inputs=(user.email, user.name))
    if problem:
        raise InvalidInput.on("password", "password_strength", problem)
    user.password_hash = hash_password(new)
    user.password_changed_at = utcnow()
    end_sessions(db, user.id)
    db.flush()
    record_event(db, None, "password_reset", "user", user.id, actor_label="command line")
    return user


@dataclass(frozen=True)
class SignIn:
    """The outcome of a sign-in: a user and a new session, or why not."""

    user: User | None = None
    session_token: str | None = None
    throttled_message: str | None = None
    retry_after_s: int = 0

    @property
    def ok(self) -> bool:
        return self.session_token is not None

    @property
    def headers(self) -> dict[str, str]:
        """``Retry-After`` while the throttle makes the sign-in wait, else none."""
        return throttle.retry_after_headers(self.retry_after_s)


def _wait_message(seconds: int) -> str:
    if seconds < 90:
        return f"Too many failed sign-ins: try again in {seconds} seconds."
    return f"Too many failed sign-ins: try again in {math.ceil(seconds / 60)} minutes."


def _throttled_already_audited(
    db: Session, email: str, address: str, latest_failure: dt.datetime | None
) -> bool:
    """Whether a refused try since the latest failure was audited: one event per failure
    it follows is enough to show the guessing, and keeps the trail's growth bounded."""
    query = select(AuditEvent.id).where(
        AuditEvent.action == "login_throttled",
        AuditEvent.entity_id == email,
        AuditEvent.address == address,
    )
    if latest_failure is not None:
        query = query.where(AuditEvent.at >= latest_failure)
    return db.scalar(query.limit(1)) is not None


def sign_in(
    db: Session,
    email: str,
    password: str,
    address: str,
    *,
    policy: ThrottlePolicy,
    session_lifetime_s: int,
) -> SignIn:
    """Check a password, with growing delays after failures (app.auth.throttle).

    A wrong e-mail and a wrong password give the same outcome (and cost the same time).
    Failures are recorded and audited, so the caller returns its refusal as a response
    rather than raising: the request's transaction must commit. The account's row is
    locked first, so that parallel guesses at one account queue behind each other's
    failures instead of all passing the throttle at once.
    """
    email = normalise_email(email)
    now = utcnow()
    user = db.scalar(select(User).where(User.email == email).with_for_update())
    wait, latest_failure = throttle.wait_seconds(db, email, address, now, policy)
    if wait > 0:
        if not _throttled_already_audited(db, email, address, latest_failure):
            record_event(
                db, None, "login_throttled", "login", email, actor_label=email, address=address
            )
        seconds = throttle.retry_after_s(wait)
        return SignIn(throttled_message=_wait_message(seconds), retry_after_s=seconds)
    usable = user is not None and user.active
    ok = verify_password(password, user.password_hash if usable and user else None)
    db.add(LoginAttempt(email=email, address=address, succeeded=ok, at=now))
    if not ok or user is None:
        record_event(db, None, "login_failed", "login", email, actor_label=email, address=address)
        db.flush()
        return SignIn()
    raw = secrets.token_urlsafe(32)
    db.add(
        WebSession(
            user_id=user.id,
            token_sha256=sha256_hex(raw),
            expires_at=now + dt.timedelta(seconds=session_lifetime_s),
        )
    )
    db.flush()
    who = Principal(user.id, user.email, user.name, Role(user.role), "cookie", address=address)
    record_event(db, who, "sign_in", "user", user.id)
    return SignIn(user, raw)


def sign_out(db: Session, raw_session_token: str, address: str | None = None) -> None:
    web_session = db.scalar(
        select(WebSession).where(WebSession.token_sha256 == sha256_hex(raw_session_token))
    )
    if web_session is not None and web_session.ended_at is None:
        web_session.ended_at = utcnow()
        user = get_user(db, web_session.user_id)
        who = Principal(user.id, user.email, user.name, Role(user.role), "cookie", address=address)
        record_event(db, who, "sign_out", "user", user.id)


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
    from_cli = actor.via == "cli"
    record_event(
        db,
        None if from_cli else actor,
        "token_created",
        "api_token",
        token.id,
        after=snapshot(token, exclude=("token_sha256",)),
        actor_label="command line" if from_cli else None,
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


def tokens_of(db: Session, user_id: int) -> list[ApiToken]:
    """One person's tokens, for the admin's page of that person."""
    return list(
        db.scalars(select(ApiToken).where(ApiToken.user_id == user_id).order_by(ApiToken.id))
    )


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
