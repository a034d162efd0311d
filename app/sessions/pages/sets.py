"""The reading-set steps of a session: enter a set mark by mark, see it reduced as it is
typed, save it; correct a saved set as a new revision with a reason.

The live preview is a GET: it reads the session and reduces, it never writes, so it runs
in a read transaction and does not queue behind writers on SQLite.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Annotated, Any

from fastapi import File, Request, UploadFile
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from markupsafe import Markup

from app import display  # noqa: F401  (registers the template filters)
from app.auth.dependencies import Technician
from app.auth.principal import Principal
from app.cameras.fiducial_numbering import MARK_NAMES, MARKS_OF_LAYOUT, number_of
from app.deps import Db, short_read
from app.errors import Conflict, InvalidInput
from app.forms import FormFields, discard_changes, errors_by_field, query_fields
from app.instruments.schemas import ImageOrientation
from app.pagination import PathId
from app.reductions.fiducial import MARKS
from app.reductions.plate import clockwise_neighbour, positive_over, reading_name, towards
from app.routing import api_router
from app.sessions import comparator_csv
from app.sessions.pages import forms
from app.sessions.pages.charts import fiducial_frame_svg
from app.sessions.pages.forms import ParsedSet
from app.sessions.pages.guides import mark_guide_svg
from app.sessions.pages.preview import Preview, preview_typed
from app.sessions.queries.views import SessionView, SetHistory, session_view
from app.sessions.schemas import ReadingSetRevise
from app.sessions.service import coordinate_imports, reading_sets
from app.sessions.set_kinds import ORIENTATIONS, SetKind
from app.web import is_htmx, render

router = api_router(prefix="/sessions/{session_id}/sets", include_in_schema=False)

# The guides depend only on the mark and on whether the microscope inverts its image, so
# they are drawn once.
GUIDES = {
    inverted: {mark: Markup(mark_guide_svg(mark, inverted)) for mark in MARKS}
    for inverted in (False, True)
}
FIELD_LABELS = {
    "orientation": "Which positive mark lies over negative N",
    "unit": "Readings in",
    **{forms.value_field(m): f"Reading {reading_name(m)} at {m}" for m in MARKS},
    **{forms.near_field(m): f"Near edge at {m}" for m in MARKS},
    **{forms.far_field(m): f"Far edge at {m}" for m in MARKS},
    **{forms.coordinate_field(m, a): f"{m}: {a}" for m in MARK_NAMES for a in "xy"},
    forms.POSITION: "Plate position on the comparator",
    forms.CONDITION: "Condition of the camera",
    forms.REASON: "Reason",
}
CHECK = "check"
"""The ``intent`` of the "Check without saving" button: the no-JavaScript preview."""


def _kind(view: SessionView, raw: str | None) -> SetKind:
    for kind in view.kinds:
        if kind.value == raw:
            return kind
    return view.kinds[0]


def _coordinate_marks(view: SessionView) -> tuple[str, ...]:
    """The marks the camera has, in the order of fiducial-calibration.md."""
    return MARKS_OF_LAYOUT[view.camera.fiducial_layout]


def _parse(
    view: SessionView, kind: SetKind, fields: Mapping[str, str], revision: bool
) -> ParsedSet:
    if kind is SetKind.COORDINATES:
        return forms.parse_coordinates(fields, revision=revision, marks=_coordinate_marks(view))
    return forms.parse_plate_set(fields, kind, revision=revision)


def _mark_text(kind: SetKind) -> dict[str, dict[str, Any]]:
    """Per mark: reading name, neighbours, and which positive mark lies there for each
    orientation this kind allows (the page shows the one that is chosen)."""
    return {
        mark: {
            "q": reading_name(mark),
            "towards": towards(mark),
            "clockwise": clockwise_neighbour(mark),
            "positive": {o.value: positive_over(o.value, mark) for o in ORIENTATIONS[kind]},
        }
        for mark in MARKS
    }


def _set_page(
    request: Request,
    view: SessionView,
    actor: Principal,
    *,
    kind: SetKind,
    values: Mapping[str, str],
    preview: Preview,
    errors: Mapping[str, str] | None = None,
    revise: int | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    shown_errors = {**preview.field_errors, **(errors or {})}
    coordinate_marks = _coordinate_marks(view)
    numbers = number_of(view.camera.fiducial_numbering)
    return render(
        request,
        "sessions/set_form.html",
        {
            "v": view,
            "kind": kind,
            "values": values,
            "errors": shown_errors,
            "preview": preview,
            "revise": revise,
            "orientations": ORIENTATIONS[kind],
            "marks": MARKS,
            "mark_text": _mark_text(kind),
            "guides": GUIDES[view.instrument.image_orientation == ImageOrientation.INVERTED],
            "inverted": view.instrument.image_orientation == ImageOrientation.INVERTED,
            "layout": Markup(fiducial_frame_svg(coordinate_marks, numbers)),
            "coordinate_marks": coordinate_marks,
            "numbers": numbers,
            "positions": forms.POSITIONS,
            "conditions": forms.CONDITIONS,
            "oob": is_htmx(request),
            "all_fields": _all_fields(kind, coordinate_marks),
            "warned_fields": [] if kind is SetKind.COORDINATES else _reading_fields(),
            "labels": FIELD_LABELS,
        },
        principal=actor,
        status_code=status_code,
        block="preview",
    )


def _all_fields(kind: SetKind, coordinate_marks: Sequence[str]) -> list[str]:
    """Every field that can carry an error: the preview clears or fills each one."""
    if kind is SetKind.COORDINATES:
        names = [forms.coordinate_field(m, a) for m in coordinate_marks for a in "xy"]
        names.append(forms.POSITION)
    else:
        names = [
            f(m) for m in MARKS for f in (forms.value_field, forms.near_field, forms.far_field)
        ]
        names += ["orientation", "unit"]
    return [*names, forms.CONDITION, forms.REASON]


def _reading_fields() -> list[str]:
    """The fields of a plate set's readings: each has a place for a warning about it."""
    return [f(m) for m in MARKS for f in (forms.value_field, forms.near_field, forms.far_field)]


def _defaults(view: SessionView, kind: SetKind) -> dict[str, str]:
    if kind is SetKind.COORDINATES:
        return {"unit": "mm"}
    return {"orientation": ORIENTATIONS[kind][0].value, "unit": "div", "mode": forms.MODE_SINGLE}


def _refuse_if_closed(view: SessionView, revise: int | None) -> None:
    if revise is None and not view.editable:
        raise Conflict(
            f"{view.session.reference} is {view.status.value}: no more sets can be added. "
            "Correct a set with a revision instead."
        )
    if revise is not None and not view.correctable:
        raise Conflict(
            f"{view.session.reference} is approved: its sets can no longer be corrected."
        )


@router.get("/new")
def new_set(
    request: Request, db: Db, actor: Technician, session_id: PathId, kind: str = ""
) -> HTMLResponse:
    view = session_view(db, session_id)
    _refuse_if_closed(view, None)
    chosen = _kind(view, kind)
    parsed = ParsedSet(missing=list(MARKS))
    values = _defaults(view, chosen)
    if chosen is SetKind.COORDINATES and view.sets:
        # A further plate position: the next quarter turn of the last one entered.
        last = view.sets[-1].current.position_deg or 0
        values[forms.POSITION] = str((last + 90) % 360)
    return _set_page(
        request,
        view,
        actor,
        kind=chosen,
        values=values,
        preview=preview_typed(db, view.session, parsed),
    )


@router.get("/preview")
@short_read
def preview_set(request: Request, db: Db, actor: Technician, session_id: PathId) -> HTMLResponse:
    """The preview panel for htmx; without JavaScript the whole form, filled in, with it
    (the form's "Check without saving" button)."""
    view = session_view(db, session_id, with_history=not is_htmx(request))
    fields = query_fields(request)
    revise = int(fields["revise"]) if fields.get("revise", "").isdigit() else None
    kind = _kind(view, fields.get("kind"))
    parsed = _parse(view, kind, fields, revise is not None)
    preview = preview_typed(db, view.session, parsed, replaces=revise)
    # While typing, a missing reason is not yet an error worth showing.
    errors = {k: v for k, v in parsed.errors.items() if k != forms.REASON or not is_htmx(request)}
    return _set_page(
        request,
        view,
        actor,
        kind=kind,
        values=fields,
        preview=preview,
        errors=errors,
        revise=revise,
    )


def _complete(parsed: ParsedSet, kind: SetKind, fields: Mapping[str, str]) -> dict[str, str]:
    """The errors that stop a save: the parser's, and a word for each mark left empty."""
    errors = dict(parsed.errors)
    for mark in parsed.missing:
        if kind is SetKind.COORDINATES:
            name, text = forms.coordinate_field(mark, "x"), f"Enter the coordinates of {mark}."
        elif fields.get("mode") == forms.MODE_PAIR:
            name, text = forms.near_field(mark), f"Enter the near and far edges at {mark}."
        else:
            name, text = forms.value_field(mark), f"Enter the reading at {mark}."
        errors.setdefault(name, text)
    return errors


def _check_and_preview(
    db: Db, view: SessionView, kind: SetKind, fields: Mapping[str, str], revise: int | None
) -> tuple[ParsedSet, Preview, dict[str, str]]:
    parsed = _parse(view, kind, fields, revise is not None)
    preview = preview_typed(db, view.session, parsed, replaces=revise)
    errors = {**_complete(parsed, kind, fields), **preview.field_errors}
    return parsed, preview, errors


def _post_set(
    request: Request,
    db: Db,
    actor: Principal,
    view: SessionView,
    kind: SetKind,
    fields: Mapping[str, str],
    revise: int | None,
) -> Response:
    """A posted set form, new (``revise`` None) or a correction of set ``revise``: "check"
    shows it reduced again; otherwise it is saved and the session page follows, or the form
    comes back with what stops the save (422)."""
    parsed, preview, errors = _check_and_preview(db, view, kind, fields, revise)
    if fields.get("intent") == CHECK:
        # A correction's reason is asked for when it is saved, not while it is checked.
        shown = parsed.errors
        if revise is not None:
            shown = {k: e for k, e in parsed.errors.items() if k != forms.REASON}
        return _set_page(
            request,
            view,
            actor,
            kind=kind,
            values=fields,
            preview=preview,
            errors=shown,
            revise=revise,
        )
    if not errors and parsed.data is not None:
        try:
            saved = _save(db, actor, view.session.id, parsed, revise)
        except InvalidInput as exc:
            discard_changes(db)
            errors = errors_by_field(exc)
        else:
            if saved is not None:
                return RedirectResponse(
                    f"/sessions/{view.session.id}?{saved}#sets", status_code=303
                )
    return _set_page(
        request,
        view,
        actor,
        kind=kind,
        values=fields,
        preview=preview,
        errors=errors,
        revise=revise,
        status_code=422,
    )


def _save(
    db: Db, actor: Principal, session_id: int, parsed: ParsedSet, revise: int | None
) -> str | None:
    """Store the set (a new one, or a revision of set ``revise`` with its reason): the
    session page's query naming it, or None when a correction has no reason yet."""
    assert parsed.data is not None
    if revise is None:
        reading_set = reading_sets.add_reading_set(db, actor, session_id, parsed.data)
        return f"saved_set={reading_set.set_number}"
    if parsed.reason is None:
        return None
    data = ReadingSetRevise(**parsed.data.model_dump(), reason=parsed.reason)
    reading_sets.revise_reading_set(db, actor, session_id, revise, data)
    return f"revised_set={revise}"


@router.post("")
def add_set(
    request: Request, db: Db, actor: Technician, session_id: PathId, fields: FormFields
) -> Response:
    view = session_view(db, session_id)
    _refuse_if_closed(view, None)
    return _post_set(request, db, actor, view, _kind(view, fields.get("kind")), fields, None)


def _current(view: SessionView, set_number: PathId) -> SetHistory:
    found = next((s for s in view.sets if s.number == set_number), None)
    if found is None:
        raise InvalidInput.on(
            "set_number", "exists", f"{view.session.reference} has no set {set_number}"
        )
    return found


@router.get("/{set_number}/revise")
def revise_form(
    request: Request, db: Db, actor: Technician, session_id: PathId, set_number: PathId
) -> HTMLResponse:
    view = session_view(db, session_id)
    _refuse_if_closed(view, set_number)
    history = _current(view, set_number)
    values = forms.form_from_set(history.current)
    parsed = _parse(view, history.kind, values, False)
    return _set_page(
        request,
        view,
        actor,
        kind=history.kind,
        values=values,
        revise=set_number,
        preview=preview_typed(db, view.session, parsed, replaces=set_number),
    )


@router.post("/{set_number}/revisions")
def revise_set(
    request: Request,
    db: Db,
    actor: Technician,
    session_id: PathId,
    set_number: PathId,
    fields: FormFields,
) -> Response:
    view = session_view(db, session_id)
    _refuse_if_closed(view, set_number)
    kind = _current(view, set_number).kind
    return _post_set(request, db, actor, view, kind, fields, set_number)


def _import_page(
    request: Request,
    view: SessionView,
    actor: Principal,
    *,
    values: Mapping[str, str],
    problems: list[str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    coordinate_marks = _coordinate_marks(view)
    numbers = number_of(view.camera.fiducial_numbering)
    return render(
        request,
        "sessions/import.html",
        {
            "v": view,
            "values": values,
            "problems": problems or [],
            "layout": Markup(fiducial_frame_svg(coordinate_marks, numbers)),
            "numbers": numbers,
            "coordinate_marks": coordinate_marks,
            "conditions": forms.CONDITIONS,
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("/import")
def import_form(request: Request, db: Db, actor: Technician, session_id: PathId) -> HTMLResponse:
    view = session_view(db, session_id)
    _refuse_if_closed(view, None)
    return _import_page(request, view, actor, values={forms.POSITION: "0"})


@router.post("/import")
def import_file(
    request: Request,
    db: Db,
    actor: Technician,
    session_id: PathId,
    fields: FormFields,
    file: Annotated[UploadFile | None, File()] = None,
) -> Response:
    """The comparator's CSV file: every set it holds, or, on any problem, none of them and
    each problem by line and column."""
    view = session_view(db, session_id)
    _refuse_if_closed(view, None)
    position = fields.get(forms.POSITION, "0")
    condition_errors: dict[str, str] = {}
    condition = forms.condition_of(fields, condition_errors)
    try:
        if condition_errors:
            raise InvalidInput.on(forms.CONDITION, "condition", condition_errors[forms.CONDITION])
        if file is None or not file.filename:
            raise InvalidInput.on("file", "required", "Choose the comparator's CSV file.")
        if position not in forms.POSITIONS:
            raise InvalidInput.on(forms.POSITION, "position", "Choose 0°, 90°, 180° or 270°.")
        content = file.file.read(comparator_csv.MAX_BYTES + 1)
        written = coordinate_imports.import_coordinates(
            db, actor, session_id, content, int(position), condition=condition
        )
    except InvalidInput as exc:
        discard_changes(db)
        problems = [e.message for e in exc.errors] or [exc.detail]
        return _import_page(request, view, actor, values=fields, problems=problems, status_code=422)
    numbers = ",".join(str(s.set_number) for s in written)
    return RedirectResponse(f"/sessions/{session_id}?imported_sets={numbers}#sets", status_code=303)
