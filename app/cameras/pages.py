"""Camera bodies in the browser: search, detail with the calibration history, forms."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from fastapi import Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from markupsafe import Markup

from app import display  # noqa: F401  (registers the template filters)
from app.audit.service import trail_of
from app.auth.dependencies import Technician, Viewer
from app.auth.principal import Principal
from app.cameras import service
from app.cameras.fiducial_numbering import MARK_NAMES, NUMBERS, name_of, number_of
from app.cameras.schemas import LAYOUT_TEXT, CameraBodyCreate, CameraBodyUpdate, FiducialLayout
from app.customers.service import find_customer, list_customers
from app.deps import Db
from app.errors import Conflict, InvalidInput
from app.forms import FormFields, discard_changes, errors_by_field, filled, validate
from app.instruments.service import today
from app.pagination import PathId
from app.recalls.service import INTERVAL_SOURCE_TEXT, recall_of
from app.reductions.fiducial_record import read_record
from app.routing import api_router
from app.schemas import IdentifierText
from app.sessions.pages.charts import HistoryPoint, history_svg
from app.sessions.queries.records import HistoryRow, camera_history
from app.web import render

router = api_router(prefix="/cameras", include_in_schema=False)

FIELDS = tuple(n for n in CameraBodyCreate.model_fields if n != "fiducial_numbering")
NUMBER_FIELDS = {number: f"mark_number_{number}" for number in NUMBERS}
"""The form's one select per maker's number, naming the mark it stands for."""
SEARCH_LIMIT = 100
LABELS = {
    "make": "Make",
    "model": "Model",
    "serial": "Serial number",
    "customer_id": "Customer",
    "lens_make": "Lens make",
    "lens_model": "Lens model",
    "lens_serial": "Lens serial",
    "calibrated_focal_length_mm": "Calibrated focal length",
    "format_width_mm": "Format width",
    "format_height_mm": "Format height",
    "fiducial_layout": "Fiducial layout",
    "fiducial_distance_mm": "Distance between opposite marks (s)",
    "fiducial_distance_u_mm": "Standard uncertainty of s, u(s)",
    "s_ac_mm": "Diagonal N–S (s_ac)",
    "s_bd_mm": "Diagonal W–E (s_bd)",
    "fiducial_numbering": "The maker's numbers of the marks",
    **{field: f"Mark {number}" for number, field in NUMBER_FIELDS.items()},
    "principal_point_x_mm": "Principal point x_p",
    "principal_point_y_mm": "Principal point y_p",
    "principal_point_u_mm": "Standard uncertainty of x_p and y_p",
    "principal_point_source": "Source of the principal point",
    "received_on": "Received on",
    "calibration_interval_months": "Calibration interval (months)",
    "notes": "Notes",
}


@router.get("")
def camera_list(request: Request, db: Db, actor: Viewer, q: IdentifierText = "") -> HTMLResponse:
    cameras = service.list_cameras(
        db, serial=q.strip() or None, customer_id=None, limit=SEARCH_LIMIT, offset=0
    )
    return render(
        request,
        "cameras/list.html",
        {"cameras": cameras, "q": q},
        principal=actor,
        block="results",
    )


def _form_page(
    request: Request,
    db: Db,
    actor: Principal,
    *,
    values: Mapping[str, Any],
    errors: Mapping[str, str] | None = None,
    camera_id: int | None = None,
    refusal: str | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    customers = list_customers(db, q=None, limit=500, offset=0, active_only=True)
    current = str(values.get("customer_id") or "")
    offered = [(str(c.id), c.name) for c in customers]
    if current and current not in {value for value, _ in offered}:
        # A deactivated customer stays on the cameras that already have it.
        kept = find_customer(db, int(current)) if current.isdigit() else None
        if kept is not None:
            offered.append((current, f"{kept.name} (deactivated)"))
    return render(
        request,
        "cameras/form.html",
        {
            "values": values,
            "errors": errors or {},
            "labels": LABELS,
            "camera_id": camera_id,
            "refusal": refusal,
            "customers": offered,
            "layouts": [(v.value, LAYOUT_TEXT[v].capitalize()) for v in FiducialLayout],
            "number_fields": NUMBER_FIELDS,
            "mark_names": [(name, name) for name in MARK_NAMES],
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("/new")
def new_camera(request: Request, db: Db, actor: Technician) -> HTMLResponse:
    return _form_page(request, db, actor, values={"fiducial_layout": "side"})


def _parse(fields: Mapping[str, str]) -> CameraBodyCreate:
    data = filled(fields, FIELDS)
    numbering = {n: fields[f] for n, f in NUMBER_FIELDS.items() if fields.get(f, "") != ""}
    if numbering:
        data["fiducial_numbering"] = numbering
    return validate(CameraBodyCreate, data)


@router.post("")
def create_camera(request: Request, db: Db, actor: Technician, fields: FormFields) -> Response:
    try:
        camera = service.create_camera(db, actor, _parse(fields))
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        return _form_page(request, db, actor, values=fields, errors=_errors(exc), status_code=422)
    return RedirectResponse(f"/cameras/{camera.id}?saved=1", status_code=303)


def _history(db: Db, camera_id: PathId) -> tuple[list[HistoryRow], Markup]:
    rows = camera_history(db, camera_id)
    points = []
    for row in rows:
        if row.result is None:
            continue
        detail = read_record(row.result.detail)
        points.append(
            HistoryPoint(
                label=row.session.performed_on.isoformat(),
                theta_arcsec=detail.theta_arcsec,
                expanded_arcsec=detail.expanded_uncertainty_arcsec,
                # The tolerance the result was judged by, not today's specification.
                tolerance_arcsec=detail.tolerance_arcsec,
                verdict=row.result.verdict,
            )
        )
    return rows, Markup(history_svg(points))


@router.get("/{camera_id}")
def camera_detail(
    request: Request, db: Db, actor: Viewer, camera_id: PathId, saved: bool = False
) -> HTMLResponse:
    camera = service.get_camera(db, camera_id)
    rows, chart = _history(db, camera_id)
    customer = find_customer(db, camera.customer_id) if camera.customer_id else None
    return render(
        request,
        "cameras/detail.html",
        {
            "camera": camera,
            "customer": customer,
            "layout_text": LAYOUT_TEXT.get(FiducialLayout(camera.fiducial_layout)),
            "refusal": service.edit_refusal(db, camera_id),
            "rows": rows,
            "chart": chart,
            "saved": saved,
            "labels": LABELS,
            "numbers": number_of(camera.fiducial_numbering),
            "trail": trail_of(db, "camera_body", camera.id),
            "recall": recall_of(db, camera.id, today()),
            "source_text": INTERVAL_SOURCE_TEXT,
        },
        principal=actor,
    )


@router.get("/{camera_id}/edit")
def edit_camera(request: Request, db: Db, actor: Technician, camera_id: PathId) -> HTMLResponse:
    camera = service.get_camera(db, camera_id)
    values = {n: "" if getattr(camera, n) is None else str(getattr(camera, n)) for n in FIELDS}
    for number, name in name_of(camera.fiducial_numbering).items():
        values[NUMBER_FIELDS[number]] = name
    refusal = service.edit_refusal(db, camera_id)
    return _form_page(
        request,
        db,
        actor,
        values=values,
        camera_id=camera_id,
        refusal=refusal,
        status_code=409 if refusal else 200,
    )


@router.post("/{camera_id}")
def update_camera(
    request: Request, db: Db, actor: Technician, camera_id: PathId, fields: FormFields
) -> Response:
    service.get_camera(db, camera_id)
    refusal = service.edit_refusal(db, camera_id)
    if refusal is not None:
        return _form_page(
            request,
            db,
            actor,
            values=fields,
            camera_id=camera_id,
            refusal=refusal,
            status_code=409,
        )
    try:
        # The edit form shows every field, so it is validated as a whole record and a
        # field left blank is cleared.
        complete = _parse(fields)
        service.update_camera(db, actor, camera_id, CameraBodyUpdate(**complete.model_dump()))
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        return _form_page(
            request,
            db,
            actor,
            values=fields,
            errors=_errors(exc),
            camera_id=camera_id,
            status_code=422,
        )
    return RedirectResponse(f"/cameras/{camera_id}?saved=1", status_code=303)


def _errors(exc: InvalidInput | Conflict) -> dict[str, str]:
    # The only conflict these forms can meet is a duplicate serial.
    if isinstance(exc, Conflict):
        return {"serial": exc.detail}
    return errors_by_field(exc)
