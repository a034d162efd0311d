from __future__ import annotations

from fastapi import Request, status

from app.auth import service
from app.auth.dependencies import Admin, Viewer, session_token_sha256
from app.auth.schemas import (
    Me,
    PasswordChange,
    TokenCreate,
    TokenCreated,
    TokenRead,
    UserCreate,
    UserPage,
    UserRead,
    UserUpdate,
)
from app.deps import Db
from app.pagination import Limit, Offset, PathId
from app.routing import api_router

router = api_router(prefix="/api/v1", tags=["identity"])


@router.get("/me")
def who_am_i(actor: Viewer) -> Me:
    return Me(id=actor.user_id, email=actor.email, name=actor.name, role=actor.role, via=actor.via)


@router.post("/me/password", status_code=status.HTTP_204_NO_CONTENT)
def change_my_password(request: Request, data: PasswordChange, db: Db, actor: Viewer) -> None:
    """A new password: every other browser session of yours ends (the one making this call
    stays), and with ``revoke_tokens`` every API token of yours too, the calling one included."""
    service.change_password(
        db,
        actor,
        data.current_password.get_secret_value(),
        data.new_password.get_secret_value(),
        keep_session_sha256=session_token_sha256(request),
        revoke_tokens=data.revoke_tokens,
    )


@router.post("/users", status_code=status.HTTP_201_CREATED)
def create_user(data: UserCreate, db: Db, actor: Admin) -> UserRead:
    return UserRead.model_validate(service.create_user(db, actor, data))


@router.get("/users")
def list_users(db: Db, _: Admin, limit: Limit = 50, offset: Offset = 0) -> UserPage:
    rows = service.list_users(db, limit=limit + 1, offset=offset)
    return UserPage.of(rows, limit, offset, UserRead.model_validate)


@router.get("/users/{user_id}")
def get_user(user_id: PathId, db: Db, _: Admin) -> UserRead:
    return UserRead.model_validate(service.get_user(db, user_id))


@router.patch("/users/{user_id}")
def update_user(user_id: PathId, data: UserUpdate, db: Db, actor: Admin) -> UserRead:
    """Rename, change the role, or deactivate (active=false). Records stay attributed."""
    return UserRead.model_validate(service.update_user(db, actor, user_id, data))


@router.post("/tokens", status_code=status.HTTP_201_CREATED)
def create_token(data: TokenCreate, db: Db, actor: Viewer) -> TokenCreated:
    token, raw = service.create_token(db, actor, data)
    return TokenCreated.model_validate(
        {**TokenRead.model_validate(token).model_dump(), "token": raw}
    )


@router.get("/tokens")
def list_tokens(db: Db, actor: Viewer, all_users: bool = False) -> list[TokenRead]:
    """Your tokens; an admin may ask for everyone's with all_users=true."""
    return [TokenRead.model_validate(t) for t in service.list_tokens(db, actor, everyone=all_users)]


@router.delete("/tokens/{token_id}")
def revoke_token(token_id: PathId, db: Db, actor: Viewer) -> TokenRead:
    return TokenRead.model_validate(service.revoke_token(db, actor, token_id))
