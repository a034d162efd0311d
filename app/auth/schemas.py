from __future__ import annotations

import datetime as dt

from pydantic import Field, SecretStr

from app.auth.roles import Role
from app.schemas import Email, InputSchema, PageMeta, ReadSchema


class UserCreate(InputSchema):
    email: Email
    name: str = Field(min_length=1, max_length=200)
    role: Role
    password: SecretStr = Field(description="At least 12 characters.")


class UserUpdate(InputSchema):
    name: str | None = Field(default=None, min_length=1, max_length=200)
    role: Role | None = None
    active: bool | None = Field(
        default=None, description="False deactivates: sign-in and tokens stop working."
    )


class UserRead(ReadSchema):
    id: int
    email: str
    name: str
    role: Role
    active: bool
    created_at: dt.datetime
    deactivated_at: dt.datetime | None


class UserPage(PageMeta):
    items: list[UserRead]


class PasswordChange(InputSchema):
    current_password: SecretStr
    new_password: SecretStr
    # Every other browser session ends in any case; the tokens only when asked.
    revoke_tokens: bool = False


class TokenCreate(InputSchema):
    name: str = Field(min_length=1, max_length=100)
    role: Role | None = Field(
        default=None, description="At most the owner's role; defaults to the owner's role."
    )


class TokenRead(ReadSchema):
    id: int
    user_id: int
    name: str
    role: Role
    prefix: str
    created_at: dt.datetime
    last_used_at: dt.datetime | None
    revoked_at: dt.datetime | None


class TokenCreated(TokenRead):
    token: str = Field(description="Shown this once; camcal keeps only its hash.")


class Me(ReadSchema):
    id: int
    email: str
    name: str
    role: Role
    via: str
