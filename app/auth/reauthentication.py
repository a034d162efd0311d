"""Re-entry of a signed-in person's password to confirm a weighty act (approving a
certificate for issue). A wrong password counts as a failed sign-in of that account at
that address (``app.auth.throttle``): the form is no cheaper a place to guess than the
sign-in page, and a person who leaves their browser signed in does not leave their
signature with it."""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.audit.service import record_event
from app.auth import throttle
from app.auth.models import LoginAttempt, User
from app.auth.passwords import verify_password
from app.auth.principal import Principal
from app.auth.throttle import ThrottlePolicy
from app.db import utcnow

WRONG_PASSWORD = "This is not your password: enter the password you sign in with."


@dataclass(frozen=True)
class Reauthentication:
    """None of the fields set: the password was right."""

    error: str | None = None
    retry_after_s: int = 0

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def status_code(self) -> int:
        """What the refusing form answers: 429 while the throttle makes the person wait,
        else 422 (the field is wrong)."""
        return 429 if self.retry_after_s else 422

    @property
    def headers(self) -> dict[str, str]:
        return throttle.retry_after_headers(self.retry_after_s)


def confirm_password(
    db: Session,
    actor: Principal,
    password: str,
    address: str,
    *,
    policy: ThrottlePolicy,
    purpose: str,
) -> Reauthentication:
    """Check ``actor``'s password. Failures and refused tries are recorded and audited,
    so the caller answers with its form rather than raising: the transaction must commit."""
    now = utcnow()
    user = db.scalar(select(User).where(User.id == actor.user_id).with_for_update())
    email = user.email if user is not None else actor.email
    wait, _ = throttle.wait_seconds(db, email, address, now, policy)
    if wait > 0:
        seconds = throttle.retry_after_s(wait)
        record_event(
            db, actor, "reauthentication_throttled", "user", actor.user_id, after={"for": purpose}
        )
        return Reauthentication(
            f"Too many wrong passwords: try again in {seconds} seconds.", retry_after_s=seconds
        )
    usable = user is not None and user.active
    ok = verify_password(password, user.password_hash if usable and user else None)
    db.add(LoginAttempt(email=email, address=address, succeeded=ok, at=now))
    db.flush()
    if not ok:
        record_event(
            db, actor, "reauthentication_failed", "user", actor.user_id, after={"for": purpose}
        )
        return Reauthentication(WRONG_PASSWORD)
    return Reauthentication()
