"""How long a sign-in from an address for an account must wait after failed tries.

The aim is to slow a stranger's guessing down without locking the owner out. Failures
are counted in three scopes, each with some free tries and then a delay that doubles with
every further failure, up to a ceiling:

- one account from one address (a guesser at one machine): the long ceiling, so that
  a stranger soon gets one try every few minutes;
- one address, whatever the account (a guesser trying many accounts): the same;
- one account, from any address (a guesser spread over many machines): a short ceiling,
  so that the owner, at their own machine, waits seconds at worst, never minutes.

Only failures within the window and after the scope's last successful sign-in count. The
caller records nothing for a refused try beyond one audit event per failure it follows,
so neither the audit trail nor the attempts table grows faster than the delays allow.
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass

from sqlalchemy import ColumnElement, and_, func, select
from sqlalchemy.orm import Session

from app.auth.models import LoginAttempt
from app.config import Settings


@dataclass(frozen=True)
class ThrottlePolicy:
    """Free failures and the delay ceiling of each scope; delays start at ``base_delay_s``
    after the free failures and double with each further one."""

    window_s: int
    base_delay_s: float
    free_per_account_address: int
    free_per_address: int
    free_per_account: int
    max_delay_s: float
    max_account_delay_s: float


def delay_after(failures: int, free: int, base_s: float, ceiling_s: float) -> float:
    """Seconds to wait after ``failures`` failures of which ``free`` cost nothing."""
    beyond = failures - free
    if beyond <= 0:
        return 0.0
    # Capped before the power, so that a huge count cannot overflow.
    return float(min(ceiling_s, base_s * 2.0 ** min(beyond - 1, 60)))


def _failures_since_success(
    db: Session, scope: ColumnElement[bool], since: dt.datetime
) -> tuple[int, dt.datetime | None]:
    """The failures in ``scope`` after ``since`` and after its last success, and the last."""
    last_success = db.scalar(
        select(func.max(LoginAttempt.at)).where(
            scope, LoginAttempt.succeeded.is_(True), LoginAttempt.at >= since
        )
    )
    start = max(since, last_success) if last_success is not None else since
    row = db.execute(
        select(func.count(), func.max(LoginAttempt.at)).where(
            scope, LoginAttempt.succeeded.is_(False), LoginAttempt.at > start
        )
    ).one()
    return int(row[0] or 0), row[1]


def wait_seconds(
    db: Session, email: str, address: str, now: dt.datetime, policy: ThrottlePolicy
) -> tuple[float, dt.datetime | None]:
    """How long this try must still wait (0: go ahead), and the latest failure counted."""
    since = now - dt.timedelta(seconds=policy.window_s)
    scopes = (
        (
            and_(LoginAttempt.email == email, LoginAttempt.address == address),
            policy.free_per_account_address,
            policy.max_delay_s,
        ),
        (LoginAttempt.address == address, policy.free_per_address, policy.max_delay_s),
        (LoginAttempt.email == email, policy.free_per_account, policy.max_account_delay_s),
    )
    wait = 0.0
    latest: dt.datetime | None = None
    for scope, free, ceiling in scopes:
        count, last = _failures_since_success(db, scope, since)
        if last is None:
            continue
        latest = last if latest is None or last > latest else latest
        delay = delay_after(count, free, policy.base_delay_s, ceiling)
        wait = max(wait, (last - now).total_seconds() + delay)
    return max(wait, 0.0), latest


def retry_after_s(wait_s: float) -> int:
    """The whole seconds a refused try is told to wait (``Retry-After``): never 0, which
    would invite an immediate retry that is refused again."""
    return max(1, math.ceil(wait_s))


def retry_after_headers(seconds: int) -> dict[str, str]:
    """The ``Retry-After`` header of a throttled answer; none when nothing was throttled."""
    return {"Retry-After": str(seconds)} if seconds > 0 else {}


def policy_from(settings: Settings) -> ThrottlePolicy:
    return ThrottlePolicy(
        window_s=settings.login_window_s,
        base_delay_s=settings.login_base_delay_s,
        free_per_account_address=settings.login_free_failures_per_account_address,
        free_per_address=settings.login_free_failures_per_address,
        free_per_account=settings.login_free_failures_per_account,
        max_delay_s=settings.login_max_delay_s,
        max_account_delay_s=settings.login_max_account_delay_s,
    )
