"""Password hashing with Argon2id, and the strength rule for new passwords.

Hashing costs tens of milliseconds of CPU by design: call these from a worker thread
(sync routes run there), never on the event loop. Strength is judged by zxcvbn (Dropbox's
estimator: dictionaries of common passwords, names and words, keyboard patterns,
repeats, dates), which also sees the person's own e-mail and name.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import cache

from pwdlib import PasswordHash
from pwdlib.hashers.argon2 import Argon2Hasher
from zxcvbn import zxcvbn

MIN_PASSWORD_LENGTH = 12
# zxcvbn's score 0–4; 3 is "safely unguessable: moderate protection from an offline
# slow-hash scenario" (≥ 10⁸ guesses), which Argon2 makes far slower still.
MIN_PASSWORD_SCORE = 3
# Longer passwords are not scored: zxcvbn's time grows with the length, and a person's
# passphrase of this length is not among its guesses anyway.
SCORED_LENGTH = 100
ACCEPTED = (
    "a password is accepted when it has at least 12 characters and is not easy to guess: "
    "for example four or five unrelated words, or a long random string from a password manager"
)

# The hash of an account whose person has not set a password yet (an invitation is
# open): no password verifies against it.
NO_PASSWORD = "!no password set"

_hasher = PasswordHash((Argon2Hasher(),))


def has_password(password_hash: str) -> bool:
    """Whether the account's person has set a password (not an open invitation)."""
    return password_hash != NO_PASSWORD


@cache
def _dummy_hash() -> str:
    """Verified against when the account does not exist, so that a wrong e-mail costs as
    much time as a wrong password. Made on first use, not at import: hashing is slow by
    design and would delay every start of the program."""
    return _hasher.hash("camcal-no-such-account-placeholder")


def hash_password(password: str) -> str:
    return _hasher.hash(password)


def verify_password(password: str, password_hash: str | None) -> bool:
    if password_hash is None or password_hash == NO_PASSWORD:
        _hasher.verify(password, _dummy_hash())
        return False
    return _hasher.verify(password, password_hash)


def _personal_words(user_inputs: Iterable[str]) -> list[str]:
    words: list[str] = []
    for value in user_inputs:
        value = value.strip().lower()
        if not value:
            continue
        words.append(value)
        local = value.split("@", 1)[0]
        words.append(local)
        words.extend(part for part in local.replace(".", " ").replace("_", " ").split() if part)
        words.extend(part for part in value.split() if part)
    return words


def password_problem(password: str, *, user_inputs: Iterable[str] = ()) -> str | None:
    """Why a new password is refused, saying what would be accepted; or None."""
    if len(password) < MIN_PASSWORD_LENGTH:
        return f"must be at least {MIN_PASSWORD_LENGTH} characters long; {ACCEPTED}"
    if password.strip() != password:
        return "must not begin or end with spaces"
    if len(password) > SCORED_LENGTH:
        return None
    personal = _personal_words(user_inputs)
    if password.lower() in personal:
        return f"must not be your e-mail address or name; {ACCEPTED}"
    verdict = zxcvbn(password, user_inputs=personal)
    if int(verdict["score"]) >= MIN_PASSWORD_SCORE:
        return None
    feedback = verdict.get("feedback") or {}
    warning = str(feedback.get("warning") or "").rstrip(".")
    reason = f"is too easy to guess ({warning.lower()})" if warning else "is too easy to guess"
    return f"{reason}; {ACCEPTED}"
