"""Calibration sessions in the browser: the list, the new-session wizard's first step,
the session's own page (its steps and sets), editing its set-up while it is a draft,
submit, and the result.

The reading-set steps are in sets.py.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from fastapi import Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app import display  # noqa: F401  (registers the template filters)
from app.audit.service import trail_of
from app.auth.dependencies import Technician, Viewer
from app.auth.principal import Principal
from app.cameras.service import camera_choices
from app.deps import Db
from app.errors import Conflict, FieldError, InvalidInput
from app.forms import (
    FormFields,
    blanks_as_none,
    checkbox,
    discard_changes,
    errors_by_field,
    filled,
    validate,
)
from app.instruments.schemas import InstrumentKind
from app.instruments.service import InstrumentChoice, instrument_choices, today
from app.pagination import PathId
from app.reductions.fiducial import Method
from app.routing import api_router
from app.schemas import IdentifierText, Text
from app.sessions.pages.preview import preview_stored
from app.sessions.pages.result_view import result_context
from app.sessions.queries.listing import session_summaries
from app.sessions.queries.records import user_names
from app.sessions.queries.views import session_view
from app.sessions.schemas import SessionCreate, SessionStatus, SessionUpdate
from app.sessions.service import checks, drafts, submission
from app.sessions.set_kinds import SetKind
from app.specifications.service import list_specifications
from app.web import is_htmx, render

router = api_router(prefix="/sessions", include_in_schema=False)

SETUP_FIELDS = (
    "camera_id",
    "method",
    "instrument_id",
    "master_id",
    "specification_id",
    "negative_plate_id",
    "positive_plate_id",
    "temperature_c",
    "humidity_pct",
    "performed_on",
    "notes",
)
LABELS = {
    "camera_id": "Camera body",
    "method": "Method",
    "instrument_id": "Instrument",
    "master_id": "Right-angle master",
    "specification_id": "Specification",
    "negative_plate_id": "Negative (flash) plate",
    "positive_plate_id": "Positive (contact) plate",
    "temperature_c": "Temperature",
    "humidity_pct": "Relative humidity",
    "performed_on": "Performed on",
    "received_on": "Camera received on",
    "recalibration_requested": "The customer asks for a recalibration date",
    "recalibration_interval_months": "Recalibration interval",
    "notes": "Notes",
}
# What the set-up's edit form sends: a blank optional field clears it, one that is
# required (the instrument, the specification, the date) stays required.
EDIT_REQUIRED = ("instrument_id", "specification_id", "performed_on")
EDIT_OPTIONAL = (
    "negative_plate_id",
    "positive_plate_id",
    "temperature_c",
    "humidity_pct",
    "received_on",
    "recalibration_interval_months",
)
DEFAULT_SPECIFICATION_PREFIX = "MIL-C-1365A"
LIST_LIMIT = 200


@router.get("")
def session_list(
    request: Request, db: Db, actor: Viewer, status: Text = "", camera: IdentifierText = ""
) -> HTMLResponse:
    chosen = SessionStatus(status) if status in {s.value for s in SessionStatus} else None
    rows = session_summaries(
        db, camera_serial=camera.strip() or None, status=chosen, limit=LIST_LIMIT, offset=0
    )
    names = user_names(db, (s.performed_by_id for s in rows))
    return render(
        request,
        "sessions/list.html",
        {
            "rows": rows,
            "names": names,
            "status": status,
            "camera": camera,
            "statuses": list(SessionStatus),
        },
        principal=actor,
    )


def _instrument_choices(
    instruments: list[InstrumentChoice], kind: InstrumentKind
) -> tuple[list[tuple[str, str, bool]], list[str]]:
    """Options for a select (value, text, disabled) and, for each one that cannot be
    chosen, the reason in plain words."""
    on = today()
    options: list[tuple[str, str, bool]] = []
    refused: list[str] = []
    for i in instruments:
        if i.kind != kind.value:
            continue
        if not i.active:
            options.append((str(i.id), f"{i.name} ({i.serial}) — withdrawn", True))
            refused.append(f"{i.name} (serial {i.serial}) is withdrawn from use.")
        elif i.due_on < on:
            options.append(
                (str(i.id), f"{i.name} ({i.serial}) — calibration overdue since {i.due_on}", True)
            )
            refused.append(
                f"{i.name} (serial {i.serial}) cannot be chosen: its calibration (certificate "
                f"{i.certificate_number}) was due on {i.due_on.isoformat()}. An instrument out "
                "of calibration makes the result untraceable; have it recalibrated and its new "
                "certificate entered on the Instruments page."
            )
        else:
            options.append((str(i.id), f"{i.name} ({i.serial}), due {i.due_on}", False))
    return options, refused


def _wizard_page(
    request: Request,
    db: Db,
    actor: Principal,
    *,
    values: Mapping[str, Any],
    errors: Mapping[str, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    method_raw = str(values.get("method") or Method.SUPERPOSITION.value)
    method = Method(method_raw) if method_raw in {m.value for m in Method} else Method.SUPERPOSITION
    instruments = instrument_choices(db, limit=500)
    options, refused = _instrument_choices(instruments, checks.INSTRUMENT_KIND_FOR_METHOD[method])
    masters, masters_refused = _instrument_choices(instruments, InstrumentKind.RIGHT_ANGLE_MASTER)
    specs = list_specifications(db, include_inactive=False, limit=200, offset=0)
    values = dict(values)
    values["method"] = method.value
    if not values.get("specification_id") and specs:
        default = next(
            (s for s in specs if s.name.startswith(DEFAULT_SPECIFICATION_PREFIX)), specs[0]
        )
        values["specification_id"] = str(default.id)
    values.setdefault("performed_on", today().isoformat())
    cameras = camera_choices(db, limit=500)
    return render(
        request,
        "sessions/new.html",
        {
            "values": values,
            "errors": errors or {},
            "labels": LABELS,
            "method": method,
            "methods": list(Method),
            "cameras": [
                (str(i), f"{serial} — {make} {model}") for i, serial, make, model in cameras
            ],
            "instruments": options,
            "refused": refused,
            "masters": masters,
            "masters_refused": masters_refused,
            "oob": is_htmx(request),
            "specifications": [
                (
                    str(s.id),
                    f"{s.name} (±{s.tolerance_arcsec:g}″, {s.decision_rule.replace('_', ' ')})",
                )
                for s in specs
            ],
        },
        principal=actor,
        status_code=status_code,
        block="setup",
    )


@router.get("/new")
def new_session(request: Request, db: Db, actor: Technician) -> HTMLResponse:
    values = {k: v for k, v in request.query_params.items() if k in SETUP_FIELDS}
    return _wizard_page(request, db, actor, values=values)


@router.post("")
def create_session(request: Request, db: Db, actor: Technician, fields: FormFields) -> Response:
    data = filled(fields, SETUP_FIELDS)
    if data.get("method") != Method.RIGHT_ANGLE_MASTER.value:
        data.pop("master_id", None)
    try:
        session = drafts.create_session(db, actor, validate(SessionCreate, data))
    except InvalidInput as exc:
        discard_changes(db)
        return _wizard_page(
            request, db, actor, values=fields, errors=errors_by_field(exc), status_code=422
        )
    return RedirectResponse(f"/sessions/{session.id}", status_code=303)


def _session_page(
    request: Request,
    db: Db,
    actor: Principal,
    session_id: PathId,
    *,
    error: str | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    view = session_view(db, session_id)
    trail = trail_of(db, "calibration_session", session_id)
    # People by name, as everywhere on the page; the audit trail keeps their e-mail.
    actors = user_names(db, (e.actor_user_id for e in trail if e.actor_user_id is not None))
    return render(
        request,
        "sessions/detail.html",
        {
            # What the reviewer asked to correct, while the session is back for it.
            "returned_with": next((e for e in trail if e.action == "return"), None)
            if view.status is SessionStatus.RETURNED
            else None,
            # Why a certified session was reopened (§7.8.8), while it is being corrected.
            "correction_opened": next((e for e in trail if e.action == "open_correction"), None)
            if view.status is SessionStatus.CORRECTING
            else None,
            "actors": actors,
            "v": view,
            "preview": preview_stored(db, view.session),
            "error": error,
            "saved_setup": request.query_params.get("saved_setup"),
            "saved_set": request.query_params.get("saved_set"),
            "imported_sets": request.query_params.get("imported_sets"),
            "revised_set": request.query_params.get("revised_set"),
            "kinds": SetKind,
            "trail": trail,
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("/{session_id}")
def session_detail(request: Request, db: Db, actor: Viewer, session_id: PathId) -> HTMLResponse:
    return _session_page(request, db, actor, session_id)


@router.post("/{session_id}/submit")
def submit_session(request: Request, db: Db, actor: Technician, session_id: PathId) -> Response:
    try:
        submission.submit_session(db, actor, session_id)
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        message = "; ".join(e.message for e in exc.errors) if exc.errors else exc.detail
        return _session_page(
            request,
            db,
            actor,
            session_id,
            error=message,
            status_code=422 if isinstance(exc, InvalidInput) else 409,
        )
    return RedirectResponse(f"/sessions/{session_id}/result?submitted=1", status_code=303)


@router.get("/{session_id}/result")
def session_result(request: Request, db: Db, actor: Viewer, session_id: PathId) -> HTMLResponse:
    view = session_view(db, session_id)
    context = result_context(db, view)
    if context is None:
        return render(request, "sessions/no_result.html", {"v": view}, principal=actor)
    return render(
        request,
        "sessions/result.html",
        {**context, "submitted": request.query_params.get("submitted")},
        principal=actor,
    )


def _edit_page(
    request: Request,
    db: Db,
    actor: Principal,
    session_id: PathId,
    *,
    values: Mapping[str, Any] | None = None,
    errors: Mapping[str, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    view = session_view(db, session_id, with_history=False)
    session = view.session
    if values is None:
        values = {
            name: "" if getattr(session, name) is None else str(getattr(session, name))
            for name in (*EDIT_REQUIRED, *EDIT_OPTIONAL, "master_id", "notes")
        }
        values["recalibration_requested"] = "on" if session.recalibration_requested else ""
    instruments = instrument_choices(db, limit=500)
    options, refused = _instrument_choices(
        instruments, checks.INSTRUMENT_KIND_FOR_METHOD[view.method]
    )
    masters, masters_refused = _instrument_choices(instruments, InstrumentKind.RIGHT_ANGLE_MASTER)
    specs = list_specifications(db, include_inactive=False, limit=200, offset=0)
    refusal = None
    try:
        checks.require_editable(session, "editing its set-up")
    except Conflict as exc:
        refusal = exc.detail
    return render(
        request,
        "sessions/edit.html",
        {
            "v": view,
            "values": values,
            "errors": errors or {},
            "labels": LABELS,
            "refusal": refusal,
            "instruments": options,
            "refused": refused,
            "masters": masters,
            "masters_refused": masters_refused,
            "specifications": [(str(s.id), s.name) for s in specs],
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("/{session_id}/edit")
def edit_session(request: Request, db: Db, actor: Technician, session_id: PathId) -> HTMLResponse:
    return _edit_page(request, db, actor, session_id)


def _parse_setup(fields: Mapping[str, str], method: Method) -> SessionUpdate:
    """The edit form as the API's SessionUpdate; every bad field named at once."""
    required = (*EDIT_REQUIRED, *(("master_id",) if method is Method.RIGHT_ANGLE_MASTER else ()))
    errors = [FieldError(n, "missing", "This is required.") for n in required if not fields.get(n)]
    # Only method A has a positive plate; the others leave theirs as it is (none).
    optional = [
        n for n in EDIT_OPTIONAL if n != "positive_plate_id" or method is Method.SUPERPOSITION
    ]
    data: dict[str, Any] = {
        **filled(fields, required),
        **blanks_as_none(fields, optional),
        "notes": fields.get("notes", ""),
        "recalibration_requested": checkbox(fields, "recalibration_requested"),
    }
    try:
        parsed = validate(SessionUpdate, data)
    except InvalidInput as exc:
        errors += exc.errors
    if errors:
        raise InvalidInput("The form has errors.", errors=errors)
    return parsed


@router.post("/{session_id}")
def update_session(
    request: Request, db: Db, actor: Technician, session_id: PathId, fields: FormFields
) -> Response:
    """The draft's set-up changed, through the API's use case: checked against the
    instruments in calibration on its date, audited with before and after."""
    view = session_view(db, session_id, with_history=False)
    try:
        drafts.update_session(db, actor, session_id, _parse_setup(fields, view.method))
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        return _edit_page(
            request,
            db,
            actor,
            session_id,
            values=fields,
            errors=errors_by_field(exc),
            status_code=422 if isinstance(exc, InvalidInput) else 409,
        )
    return RedirectResponse(f"/sessions/{session_id}?saved_setup=1", status_code=303)
