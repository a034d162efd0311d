"""Customers in the browser: the list with a search, a customer's page with their contact,
cameras and certificates, and the forms to add, edit and deactivate one."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from fastapi import Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app import display  # noqa: F401  (registers the template filters)
from app.audit.service import trail_of
from app.auth.dependencies import Technician, Viewer
from app.auth.principal import Principal
from app.cameras.service import list_cameras
from app.certificates.queries.listing import list_certificates
from app.customers import service
from app.customers.schemas import CustomerCreate, CustomerUpdate
from app.deps import Db
from app.errors import Conflict, InvalidInput
from app.forms import (
    FormFields,
    blanks_as_none,
    checkbox,
    discard_changes,
    errors_by_field,
    filled,
    validate,
)
from app.pagination import PathId
from app.routing import api_router
from app.schemas import Text
from app.web import render

router = api_router(prefix="/customers", include_in_schema=False)

FIELDS = ("name", "address", "country", "contact_name", "contact_email", "contact_phone")
LABELS = {
    "name": "Name",
    "address": "Postal address (as printed on certificates)",
    "country": "Country (ISO code, e.g. DE)",
    "contact_name": "Contact person",
    "contact_email": "Contact e-mail",
    "contact_phone": "Contact phone",
    "active": "Active",
}
LIST_LIMIT = 200


@router.get("")
def customer_list(request: Request, db: Db, actor: Viewer, q: Text = "") -> HTMLResponse:
    rows = service.list_customers(db, q=q.strip() or None, limit=LIST_LIMIT + 1, offset=0)
    return render(
        request,
        "customers/list.html",
        {"rows": rows[:LIST_LIMIT], "more": len(rows) > LIST_LIMIT, "q": q},
        principal=actor,
    )


def _form_page(
    request: Request,
    actor: Principal,
    *,
    values: Mapping[str, Any],
    errors: Mapping[str, str] | None = None,
    customer_id: int | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    return render(
        request,
        "customers/form.html",
        {"values": values, "errors": errors or {}, "labels": LABELS, "customer_id": customer_id},
        principal=actor,
        status_code=status_code,
    )


@router.get("/new")
def new_customer(request: Request, actor: Technician) -> HTMLResponse:
    return _form_page(request, actor, values={})


@router.post("")
def create_customer(request: Request, db: Db, actor: Technician, fields: FormFields) -> Response:
    try:
        data = validate(CustomerCreate, filled(fields, FIELDS))
        customer = service.create_customer(db, actor, data)
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        return _form_page(
            request,
            actor,
            values=fields,
            errors=errors_by_field(exc, unplaced="name"),
            status_code=422,
        )
    return RedirectResponse(f"/customers/{customer.id}?saved=1", status_code=303)


@router.get("/{customer_id}")
def customer_detail(
    request: Request, db: Db, actor: Viewer, customer_id: PathId, saved: bool = False
) -> HTMLResponse:
    customer = service.get_customer(db, customer_id)
    cameras = list_cameras(db, serial=None, customer_id=customer_id, limit=500, offset=0)
    certificates = list_certificates(
        db,
        camera_serial=None,
        issued_from=None,
        issued_to=None,
        customer_id=customer_id,
        limit=100,
        offset=0,
    )
    return render(
        request,
        "customers/detail.html",
        {
            "customer": customer,
            "cameras": cameras,
            "certificates": [c for c, _ in certificates],
            "trail": trail_of(db, "customer", customer_id),
            "saved": saved,
        },
        principal=actor,
    )


@router.get("/{customer_id}/edit")
def edit_customer(request: Request, db: Db, actor: Technician, customer_id: PathId) -> HTMLResponse:
    customer = service.get_customer(db, customer_id)
    values: dict[str, Any] = {name: getattr(customer, name) or "" for name in FIELDS}
    values["active"] = customer.active
    return _form_page(request, actor, values=values, customer_id=customer_id)


@router.post("/{customer_id}")
def update_customer(
    request: Request, db: Db, actor: Technician, customer_id: PathId, fields: FormFields
) -> Response:
    changes: dict[str, Any] = blanks_as_none(fields, FIELDS)
    # Blank text fields mean "none" for the optional ones, "" where the record keeps text.
    for name in ("address", "country", "contact_name", "contact_phone"):
        changes[name] = changes[name] or ""
    changes["active"] = checkbox(fields, "active")
    try:
        service.update_customer(db, actor, customer_id, validate(CustomerUpdate, changes))
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        return _form_page(
            request,
            actor,
            values={**fields, "active": changes["active"]},
            errors=errors_by_field(exc, unplaced="name"),
            customer_id=customer_id,
            status_code=422,
        )
    return RedirectResponse(f"/customers/{customer_id}?saved=1", status_code=303)
