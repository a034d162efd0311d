"""Specifications in the browser: the list for everyone, forms for the admin."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from fastapi import Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app import display
from app.auth.dependencies import Admin, Viewer
from app.auth.principal import Principal
from app.deps import Db
from app.errors import Conflict, InvalidInput
from app.forms import FormFields, checkbox, discard_changes, errors_by_field, filled, validate
from app.pagination import PathId
from app.reductions.conformity import DecisionRule
from app.routing import api_router
from app.specifications import service
from app.specifications.schemas import SpecificationCreate, SpecificationUpdate
from app.web import render

router = api_router(prefix="/specifications", include_in_schema=False)

FIELDS = (
    "name",
    "tolerance_arcsec",
    "corner_tolerance_arcsec",
    "centre_tolerance_um",
    "decision_rule",
    "default_interval_months",
    "description",
)
LABELS = {
    "name": "Name",
    "tolerance_arcsec": "Tolerance T on |ϑ| (seconds of arc)",
    "corner_tolerance_arcsec": "Tolerance on |ϑ| of the corner marks (seconds of arc)",
    "centre_tolerance_um": "Largest offset of the fiducial centre from the principal point (µm)",
    "decision_rule": "Decision rule",
    "default_interval_months": "Default calibration interval (months)",
    "description": "Description (source, scope)",
    "active": "Offered for new sessions",
}


@router.get("")
def specification_list(request: Request, db: Db, actor: Viewer) -> HTMLResponse:
    rows = service.list_specifications(db, include_inactive=True, limit=500, offset=0)
    return render(request, "specifications/list.html", {"rows": rows}, principal=actor)


def _form_page(
    request: Request,
    actor: Principal,
    *,
    values: Mapping[str, Any],
    errors: Mapping[str, str] | None = None,
    specification_id: int | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    return render(
        request,
        "specifications/form.html",
        {
            "values": values,
            "errors": errors or {},
            "labels": LABELS,
            "specification_id": specification_id,
            "rules": [(r.value, display.rule_text(r)) for r in DecisionRule],
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("/new")
def new_specification(request: Request, actor: Admin) -> HTMLResponse:
    return _form_page(request, actor, values={"decision_rule": DecisionRule.SIMPLE.value})


@router.post("")
def create_specification(request: Request, db: Db, actor: Admin, fields: FormFields) -> Response:
    try:
        service.create_specification(
            db, actor, validate(SpecificationCreate, filled(fields, FIELDS))
        )
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        return _form_page(request, actor, values=fields, errors=_errors(exc), status_code=422)
    return RedirectResponse("/specifications?saved=1", status_code=303)


@router.get("/{specification_id}/edit")
def edit_specification(
    request: Request, db: Db, actor: Admin, specification_id: PathId
) -> HTMLResponse:
    spec = service.get_specification(db, specification_id)
    values = {n: "" if getattr(spec, n) is None else str(getattr(spec, n)) for n in FIELDS}
    values["active"] = "on" if spec.active else ""
    return _form_page(request, actor, values=values, specification_id=specification_id)


@router.post("/{specification_id}")
def update_specification(
    request: Request, db: Db, actor: Admin, specification_id: PathId, fields: FormFields
) -> Response:
    service.get_specification(db, specification_id)
    try:
        complete = validate(SpecificationCreate, filled(fields, FIELDS))
        service.update_specification(
            db,
            actor,
            specification_id,
            SpecificationUpdate(**complete.model_dump(), active=checkbox(fields, "active")),
        )
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        return _form_page(
            request,
            actor,
            values=fields,
            errors=_errors(exc),
            specification_id=specification_id,
            status_code=422,
        )
    return RedirectResponse("/specifications?saved=1", status_code=303)


def _errors(exc: InvalidInput | Conflict) -> dict[str, str]:
    # The only conflict these forms can meet is a duplicate name.
    if isinstance(exc, Conflict):
        return {"name": exc.detail}
    return errors_by_field(exc)
