"""People and their API tokens in the browser: the admin's list of accounts, invitations
and password links, roles, deactivation and tokens; and the one-time page where a person
sets their own password. Each person's own tokens are on their account page
(app.auth.pages)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from fastapi import Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app import display  # noqa: F401  (registers the template filters)
from app.auth import password_links, service
from app.auth.dependencies import Admin, Public
from app.auth.passwords import has_password
from app.auth.principal import Principal
from app.auth.roles import Role
from app.auth.schemas import UserCreate, UserUpdate
from app.deps import Db
from app.errors import Conflict, InvalidInput, NotFound
from app.forms import FORM_ERROR, FormFields, checkbox, discard_changes, errors_by_field, validate
from app.pagination import PathId
from app.routing import api_router
from app.schemas import Text
from app.web import render

router = api_router(prefix="/people", include_in_schema=False)
link_router = api_router(prefix="/password-link", include_in_schema=False)

ROLES = [(r.value, r.value.title()) for r in Role]
ROLE_MEANING = {
    Role.VIEWER: "reads everything, changes nothing",
    Role.TECHNICIAN: "measures: cameras, sessions, readings, flight imports",
    Role.REVIEWER: "also reviews and approves sessions of others, issues certificates",
    Role.ADMIN: "also manages people, instruments, specifications and the laboratory",
}


def _link_url(request: Request, raw: str) -> str:
    return str(request.base_url).rstrip("/") + password_links.LINK_PATH + raw


def _person_page(
    request: Request,
    db: Db,
    actor: Principal,
    user_id: int,
    *,
    link: str | None = None,
    link_purpose: str | None = None,
    errors: Mapping[str, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    person = service.get_user(db, user_id)
    tokens = service.tokens_of(db, user_id)
    return render(
        request,
        "auth/person.html",
        {
            "person": person,
            "tokens": tokens,
            "roles": ROLES,
            "role_meaning": ROLE_MEANING,
            "link": link,
            "link_purpose": link_purpose,
            "errors": errors or {},
            "has_password": has_password(person.password_hash),
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("")
def people(request: Request, db: Db, actor: Admin) -> HTMLResponse:
    users = service.list_users(db, limit=1000, offset=0)
    live = service.live_token_counts(db)
    return render(
        request,
        "auth/people.html",
        {
            "users": users,
            "invited": {u.id for u in users if not has_password(u.password_hash)},
            "live_tokens": live,
            "role_meaning": ROLE_MEANING,
        },
        principal=actor,
    )


def _new_page(
    request: Request,
    actor: Principal,
    values: Mapping[str, Any],
    errors: Mapping[str, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    return render(
        request,
        "auth/person_new.html",
        {"values": values, "errors": errors or {}, "roles": ROLES, "role_meaning": ROLE_MEANING},
        principal=actor,
        status_code=status_code,
    )


@router.get("/new")
def new_person(request: Request, actor: Admin) -> HTMLResponse:
    return _new_page(request, actor, {"role": Role.TECHNICIAN.value})


@router.post("")
def invite_person(request: Request, db: Db, actor: Admin, fields: FormFields) -> Response:
    try:
        # The schema's checks of e-mail, name and role; the password is the person's to set.
        data = validate(
            UserCreate,
            {**{k: fields.get(k, "") for k in ("email", "name", "role")}, "password": "unused"},
        )
        user, raw = password_links.invite_user(
            db, actor, email=data.email, name=data.name, role=data.role
        )
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        errors = errors_by_field(exc, unplaced="email")
        return _new_page(request, actor, fields, errors, status_code=422)
    return _person_page(
        request, db, actor, user.id, link=_link_url(request, raw), link_purpose="invitation"
    )


@router.get("/{user_id}")
def person(request: Request, db: Db, actor: Admin, user_id: PathId) -> HTMLResponse:
    return _person_page(request, db, actor, user_id)


@router.post("/{user_id}")
def update_person(
    request: Request, db: Db, actor: Admin, user_id: PathId, fields: FormFields
) -> Response:
    changes: dict[str, Any] = {"name": fields.get("name", ""), "role": fields.get("role", "")}
    changes["active"] = checkbox(fields, "active")
    try:
        service.update_user(db, actor, user_id, validate(UserUpdate, changes))
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        errors = errors_by_field(exc)
        return _person_page(request, db, actor, user_id, errors=errors, status_code=422)
    return RedirectResponse(f"/people/{user_id}", status_code=303)


@router.post("/{user_id}/password-link")
def make_password_link(request: Request, db: Db, actor: Admin, user_id: PathId) -> Response:
    try:
        raw = password_links.make_reset_link(db, actor, user_id)
    except Conflict as exc:
        discard_changes(db)
        return _person_page(
            request, db, actor, user_id, errors={FORM_ERROR: exc.detail}, status_code=409
        )
    return _person_page(
        request, db, actor, user_id, link=_link_url(request, raw), link_purpose="reset"
    )


@router.post("/{user_id}/tokens/{token_id}/revoke")
def revoke_persons_token(db: Db, actor: Admin, user_id: PathId, token_id: PathId) -> Response:
    service.revoke_token(db, actor, token_id)
    return RedirectResponse(f"/people/{user_id}", status_code=303)


def _link_page(
    request: Request,
    raw: str,
    *,
    person: str | None,
    errors: Mapping[str, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    return render(
        request,
        "auth/password_link.html",
        {"token": raw, "person": person, "errors": errors or {}},
        status_code=status_code,
    )


@link_router.get("/{token}", dependencies=[Public])
def password_link_form(request: Request, db: Db, token: Text) -> HTMLResponse:
    try:
        _, user = password_links.open_link(db, token)
    except NotFound as exc:
        return _link_page(
            request, token, person=None, errors={FORM_ERROR: exc.detail}, status_code=404
        )
    return _link_page(request, token, person=user.name)


@link_router.post("/{token}", dependencies=[Public])
def set_password_by_link(request: Request, db: Db, token: Text, fields: FormFields) -> Response:
    new, again = fields.get("new_password", ""), fields.get("new_password_again", "")
    try:
        if new != again:
            raise InvalidInput.on("new_password_again", "matches", "the two passwords differ")
        password_links.set_password_by_link(db, token, new)
    except NotFound as exc:
        discard_changes(db)
        return _link_page(
            request, token, person=None, errors={FORM_ERROR: exc.detail}, status_code=404
        )
    except InvalidInput as exc:
        discard_changes(db)
        _, user = password_links.open_link(db, token)
        return _link_page(
            request, token, person=user.name, errors=errors_by_field(exc), status_code=422
        )
    return RedirectResponse("/login?password_set=true", status_code=303)
