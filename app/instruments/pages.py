"""Instruments in the browser: the list with calibration status in colour, a detail page,
and the admin's forms."""

from __future__ import annotations

import datetime as dt
from collections.abc import Mapping
from typing import Annotated, Any

from fastapi import File, Request, UploadFile
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app import display  # noqa: F401  (registers the template filters)
from app.audit.service import trail_of
from app.auth.dependencies import Admin, Viewer
from app.auth.principal import Principal
from app.body_limits import accepts_upload
from app.deps import Db
from app.errors import Conflict, FieldError, InvalidInput
from app.forms import (
    FormFields,
    checkbox,
    discard_changes,
    errors_by_field,
    filled,
    validate,
)
from app.instruments import calibrations, service
from app.instruments.api import file_response
from app.instruments.schemas import (
    COMPARATOR_CALIBRATION,
    CONSTANTS_BY_KIND,
    REQUIRED_BY_KIND,
    CalibrationCreate,
    ImageOrientation,
    InstrumentCreate,
    InstrumentKind,
    InstrumentUpdate,
    unpaired_uncertainties,
)
from app.pagination import PathId
from app.reductions.number_text import fixed_point
from app.routing import api_router
from app.web import render

router = api_router(prefix="/instruments", include_in_schema=False)

COMMON = ("name", "manufacturer", "serial", "certificate_number", "calibrated_on", "due_on")
BY_KIND: dict[InstrumentKind, tuple[str, ...]] = {
    InstrumentKind.MICROSCOPE: (
        "division_mm",
        "division_u_mm",
        "reading_u_div",
        "image_orientation",
    ),
    InstrumentKind.COMPARATOR: (
        "coordinate_u_mm",
        "scale_error_ppm",
        "scale_error_u_ppm",
        "squareness_arcsec",
        "squareness_u_arcsec",
    ),
    InstrumentKind.RIGHT_ANGLE_MASTER: ("deviation_arcsec", "deviation_u_arcsec"),
}
LABELS = {
    "kind": "Kind",
    "name": "Name",
    "manufacturer": "Manufacturer",
    "serial": "Serial number",
    "certificate_number": "Calibration certificate number",
    "calibrated_on": "Calibrated on",
    "due_on": "Calibration due on",
    "division_mm": "Division constant k (mm per division)",
    "division_u_mm": "Standard uncertainty of k (mm)",
    "reading_u_div": "Standard uncertainty of one reading (divisions)",
    "coordinate_u_mm": "Standard uncertainty of one coordinate (mm)",
    "scale_error_ppm": "Scale error m (ppm): reads L·(1 + m·10⁻⁶)",
    "scale_error_u_ppm": "Standard uncertainty of m (ppm)",
    "squareness_arcsec": "Squareness δ of the axes (″): they stand at 90° + δ",
    "squareness_u_arcsec": "Standard uncertainty of δ (″)",
    "deviation_arcsec": "Certified deviation ϑ_m of the cross (″)",
    "deviation_u_arcsec": "Standard uncertainty of ϑ_m (″)",
    "active": "In use",
    "issuer": "Issued by (calibration laboratory)",
    "image_orientation": "Image in the eyepiece",
    "reason": "Note",
    "file": "The certificate as a file (PDF, PNG, JPEG or XML)",
}
# The history table's column headings: the symbols, each with its label as the
# abbreviation's title, so that the table and its file cell fit the card.
HEADINGS = {
    "division_mm": ("k", "mm/div"),
    "division_u_mm": ("u(k)", "mm"),
    "reading_u_div": ("u(reading)", "div"),
    "coordinate_u_mm": ("u(coordinate)", "mm"),
    "scale_error_ppm": ("m", "ppm"),
    "scale_error_u_ppm": ("u(m)", "ppm"),
    "squareness_arcsec": ("δ", "″"),
    "squareness_u_arcsec": ("u(δ)", "″"),
    "deviation_arcsec": ("ϑ_m", "″"),
    "deviation_u_arcsec": ("u(ϑ_m)", "″"),
}
ORIENTATIONS = [
    (ImageOrientation.ERECT.value, "Erect: the plate as it lies"),
    (ImageOrientation.INVERTED.value, "Inverted: turned through 180° (as in Barth's figure)"),
]
KIND_TEXT = {
    InstrumentKind.MICROSCOPE: "Measuring microscope",
    InstrumentKind.COMPARATOR: "Coordinate comparator",
    InstrumentKind.RIGHT_ANGLE_MASTER: "Right-angle master",
}


def _due_soon_days(request: Request) -> int:
    days: int = request.app.state.settings.instrument_due_soon_days
    return days


@router.get("")
def instrument_list(request: Request, db: Db, actor: Viewer) -> HTMLResponse:
    rows = service.list_instruments(db, kind=None, due_before=None, limit=500, offset=0)
    days = _due_soon_days(request)
    return render(
        request,
        "instruments/list.html",
        {"rows": [service.to_read(i, days) for i in rows], "kinds": KIND_TEXT},
        principal=actor,
    )


def _form_page(
    request: Request,
    actor: Principal,
    *,
    values: Mapping[str, Any],
    errors: Mapping[str, str] | None = None,
    instrument_id: int | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    return render(
        request,
        "instruments/form.html",
        {
            "values": values,
            "errors": errors or {},
            "labels": LABELS,
            "instrument_id": instrument_id,
            "kinds": [(k.value, text) for k, text in KIND_TEXT.items()],
            "kind_text": KIND_TEXT,
            "orientations": ORIENTATIONS,
        },
        principal=actor,
        status_code=status_code,
    )


def _kind(fields: Mapping[str, str]) -> InstrumentKind:
    try:
        return InstrumentKind(fields.get("kind", ""))
    except ValueError:
        raise InvalidInput.on("kind", "enum", "Choose what kind of instrument this is.") from None


def _parse(fields: Mapping[str, str], kind: InstrumentKind) -> InstrumentCreate:
    """The form as an InstrumentCreate; the schema's record-level checks are repeated here
    field by field so that each message lands next to its field."""
    own: list[FieldError] = [
        FieldError(name, "required", f"A {KIND_TEXT[kind].lower()} needs this.")
        for name in REQUIRED_BY_KIND[kind]
        if not fields.get(name)
    ]
    try:
        calibrated = dt.date.fromisoformat(fields.get("calibrated_on", ""))
        due = dt.date.fromisoformat(fields.get("due_on", ""))
        if due < calibrated:
            own.append(
                FieldError("due_on", "after", "The due date is before the calibration date.")
            )
    except ValueError:
        pass  # the schema names the unreadable date
    own += [
        FieldError(
            COMPARATOR_CALIBRATION[name], "required", "State the uncertainty of this value too."
        )
        for name in unpaired_uncertainties({k: fields.get(k) or None for k in fields})
    ]
    data = {**filled(fields, (*COMMON, "issuer", *BY_KIND[kind])), "kind": kind.value}
    try:
        created = validate(InstrumentCreate, data)
    except InvalidInput as exc:
        field_errors = [e for e in exc.errors if e.field != "__form__" or not own]
        raise InvalidInput("The form has errors.", errors=own + field_errors) from exc
    if own:
        raise InvalidInput("The form has errors.", errors=own)
    return created


@router.get("/new")
def new_instrument(request: Request, actor: Admin) -> HTMLResponse:
    return _form_page(request, actor, values={"kind": InstrumentKind.MICROSCOPE.value})


@router.post("")
def create_instrument(request: Request, db: Db, actor: Admin, fields: FormFields) -> Response:
    try:
        instrument = service.create_instrument(db, actor, _parse(fields, _kind(fields)))
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        return _form_page(request, actor, values=fields, errors=_errors(exc), status_code=422)
    return RedirectResponse(f"/instruments/{instrument.id}?saved=1", status_code=303)


@router.get("/{instrument_id}")
def instrument_detail(
    request: Request, db: Db, actor: Viewer, instrument_id: PathId, saved: bool = False
) -> HTMLResponse:
    return _detail_page(request, db, actor, instrument_id, saved=saved)


def _detail_page(
    request: Request,
    db: Db,
    actor: Principal,
    instrument_id: int,
    *,
    saved: bool = False,
    values: Mapping[str, Any] | None = None,
    errors: Mapping[str, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    instrument = service.to_read(service.get_instrument(db, instrument_id), _due_soon_days(request))
    kind = InstrumentKind(instrument.kind)
    history = calibrations.to_reads(db, calibrations.history(db, instrument_id))
    if values is None:
        # The form starts from the current calibration's constants: a recalibration
        # usually changes the dates, the certificate and a digit or two.
        values = {
            n: "" if getattr(instrument, n) is None else fixed_point(getattr(instrument, n))
            for n in CONSTANTS_BY_KIND[kind]
        }
    return render(
        request,
        "instruments/detail.html",
        {
            "i": instrument,
            "labels": LABELS,
            "headings": HEADINGS,
            "kinds": KIND_TEXT,
            "saved": saved,
            "shown": COMMON + BY_KIND[instrument.kind],
            "history": history,
            "constants": CONSTANTS_BY_KIND[kind],
            "values": values,
            "errors": errors or {},
            # The attach forms' errors are shown in their rows, not in the summary.
            "form_errors": {k: v for k, v in (errors or {}).items() if not k.startswith("file-")},
            "max_file_mib": calibrations.MAX_FILE_BYTES // (1024 * 1024),
            "trail": trail_of(db, "instrument", instrument.id),
        },
        principal=actor,
        status_code=status_code,
    )


@router.post("/{instrument_id}/calibrations")
@accepts_upload(calibrations.MAX_FILE_BYTES)
def add_calibration(
    request: Request,
    db: Db,
    actor: Admin,
    instrument_id: PathId,
    fields: FormFields,
    file: Annotated[UploadFile | None, File()] = None,
) -> Response:
    instrument = service.get_instrument(db, instrument_id)
    names: tuple[str, ...] = ("certificate_number", "issuer", "calibrated_on", "due_on", "reason")
    names += CONSTANTS_BY_KIND[InstrumentKind(instrument.kind)]
    try:
        data = validate(CalibrationCreate, filled(fields, names))
        calibration = calibrations.record_calibration(db, actor, instrument, data)
        upload = _upload(file)
        if upload is not None:
            calibrations.attach_file(db, actor, calibration, *upload)
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        errors = errors_by_field(exc) if isinstance(exc, InvalidInput) else {"file": exc.detail}
        return _detail_page(
            request, db, actor, instrument_id, values=fields, errors=errors, status_code=422
        )
    return RedirectResponse(f"/instruments/{instrument_id}?saved=1#history", status_code=303)


@router.post("/{instrument_id}/calibrations/{calibration_id}/file")
@accepts_upload(calibrations.MAX_FILE_BYTES)
def attach_calibration_file(
    request: Request,
    db: Db,
    actor: Admin,
    instrument_id: PathId,
    calibration_id: PathId,
    file: Annotated[UploadFile | None, File()] = None,
) -> Response:
    calibration = calibrations.get_calibration(db, instrument_id, calibration_id)
    try:
        upload = _upload(file)
        if upload is None:
            raise InvalidInput.on("file", "required", "Choose the certificate file to keep.")
        calibrations.attach_file(db, actor, calibration, *upload)
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        message = exc.detail if isinstance(exc, Conflict) else errors_by_field(exc)["file"]
        errors = {f"file-{calibration_id}": message}
        return _detail_page(request, db, actor, instrument_id, errors=errors, status_code=422)
    return RedirectResponse(f"/instruments/{instrument_id}?saved=1#history", status_code=303)


@router.get("/{instrument_id}/calibrations/{calibration_id}/file")
def calibration_file(db: Db, _: Viewer, instrument_id: PathId, calibration_id: PathId) -> Response:
    calibration = calibrations.get_calibration(db, instrument_id, calibration_id)
    return file_response(db, calibration.id)


def _upload(file: UploadFile | None) -> tuple[str, bytes] | None:
    """The uploaded file's name and bytes, None when none was chosen; refused beyond the
    size limit without reading further."""
    if file is None or not file.filename:
        return None
    data = file.file.read(calibrations.MAX_FILE_BYTES + 1)
    if len(data) > calibrations.MAX_FILE_BYTES:
        raise InvalidInput.on("file", "max_size", "The file is too large for a certificate.")
    return file.filename, data


@router.get("/{instrument_id}/edit")
def edit_instrument(request: Request, db: Db, actor: Admin, instrument_id: PathId) -> HTMLResponse:
    instrument = service.get_instrument(db, instrument_id)
    names = ("kind", "active", *COMMON, *BY_KIND[InstrumentKind(instrument.kind)])
    values = {
        n: "" if getattr(instrument, n) is None else str(getattr(instrument, n)) for n in names
    }
    values["active"] = "on" if instrument.active else ""
    return _form_page(request, actor, values=values, instrument_id=instrument_id)


@router.post("/{instrument_id}")
def update_instrument(
    request: Request, db: Db, actor: Admin, instrument_id: PathId, fields: FormFields
) -> Response:
    instrument = service.get_instrument(db, instrument_id)
    kind = InstrumentKind(instrument.kind)
    # Kind and serial identify the instrument and are not edited; the form shows them.
    posted = {**fields, "kind": kind.value, "serial": instrument.serial}
    try:
        complete = _parse(posted, kind)
        changes = complete.model_dump(include=set(COMMON + BY_KIND[kind]) - {"serial"})
        if kind is not InstrumentKind.MICROSCOPE:
            changes.pop("image_orientation", None)
        service.update_instrument(
            db,
            actor,
            instrument_id,
            InstrumentUpdate(**changes, active=checkbox(fields, "active")),
        )
    except (InvalidInput, Conflict) as exc:
        discard_changes(db)
        return _form_page(
            request,
            actor,
            values=posted,
            errors=_errors(exc),
            instrument_id=instrument_id,
            status_code=422,
        )
    return RedirectResponse(f"/instruments/{instrument_id}?saved=1", status_code=303)


def _errors(exc: InvalidInput | Conflict) -> dict[str, str]:
    # The only conflict these forms can meet is a duplicate serial.
    if isinstance(exc, Conflict):
        return {"serial": exc.detail}
    return errors_by_field(exc)
