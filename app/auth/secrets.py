"""Random tokens, their hashes, and the instance's signing secret."""

from __future__ import annotations

import hashlib
import hmac
import secrets

from sqlalchemy import select
from sqlalchemy.exc import IntegrityError

from app.auth.models import InstanceSecret
from app.db import Database

TOKEN_PREFIX = "ccl_"


def new_token() -> str:
    return TOKEN_PREFIX + secrets.token_urlsafe(32)


def sha256_hex(value: str) -> str:
    return hashlib.sha256(value.encode()).hexdigest()


def same(a: str, b: str) -> bool:
    return hmac.compare_digest(a.encode(), b.encode())


def load_signing_secret(database: Database) -> str:
    """The secret that signs cookies and CSRF tokens, made at first start.

    Kept in the database so that every worker and every machine on one database signs
    alike. Two processes starting at once race to insert; the loser reads the winner's.
    """
    with database.transaction(write=False) as db:
        found = db.get(InstanceSecret, "signing")
        if found is not None:
            return found.value
    try:
        with database.transaction() as db:
            candidate = secrets.token_urlsafe(48)
            db.add(InstanceSecret(name="signing", value=candidate))
        return candidate
    except IntegrityError:
        with database.transaction(write=False) as db:
            return db.execute(
                select(InstanceSecret.value).where(InstanceSecret.name == "signing")
            ).scalar_one()
