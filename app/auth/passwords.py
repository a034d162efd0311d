"""Password hashing with Argon2id. Hashing costs tens of milliseconds of CPU by design:
call these from a worker thread (sync routes run there), never on the event loop."""

from __future__ import annotations

from pwdlib import PasswordHash
from pwdlib.hashers.argon2 import Argon2Hasher

MIN_PASSWORD_LENGTH = 12

_hasher = PasswordHash((Argon2Hasher(),))
# Verified against when the account does not exist, so that a wrong e-mail costs as
# much time as a wrong password and the two cannot be told apart.
_DUMMY_HASH = _hasher.hash("camcal-no-such-account-placeholder")


def hash_password(password: str) -> str:
    return _hasher.hash(password)


def verify_password(password: str, password_hash: str | None) -> bool:
    if password_hash is None:
        _hasher.verify(password, _DUMMY_HASH)
        return False
    return _hasher.verify(password, password_hash)


def password_problem(password: str) -> str | None:
    """Why a new password is refused, or None."""
    if len(password) < MIN_PASSWORD_LENGTH:
        return f"must be at least {MIN_PASSWORD_LENGTH} characters long"
    if password.strip() != password:
        return "must not begin or end with spaces"
    return None
