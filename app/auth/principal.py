"""Who is acting: the person, the role they act in, and how they proved it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from app.auth.roles import Role


@dataclass(frozen=True)
class Principal:
    user_id: int
    email: str
    name: str
    role: Role
    via: Literal["cookie", "token", "cli"]
    token_id: int | None = None
    address: str | None = None
