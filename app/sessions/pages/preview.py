"""The live preview of a reading-set form: the session's stored sets and constants plus
the set being typed, reduced by the same code that stores results — and nothing written.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from sqlalchemy.orm import Session

from app.calculations.fiducial_schemas import (
    CoordinateSetIn,
    FiducialReductionRequest,
    Readings,
    ReadingSetIn,
)
from app.calculations.fiducial_service import reduce_record
from app.errors import InvalidInput
from app.reductions.fiducial import CONTROL_ORIENTATIONS, MARKS, Method, Orientation
from app.reductions.fiducial_record import FiducialRecord, SetRecord, WarningRecord
from app.sessions.conditions import is_as_found
from app.sessions.models import CalibrationSession
from app.sessions.pages.forms import (
    MODE_PAIR,
    MODE_SINGLE,
    ParsedSet,
    far_field,
    form_field_for,
    near_field,
    still_needed,
    value_field,
)
from app.sessions.queries.reduction_inputs import numbered_reduction_request


@dataclass(frozen=True)
class StoredSet:
    """One stored plate set's own value, and whether a control set meets its purpose."""

    number: int
    value: SetRecord

    @property
    def control_within_u(self) -> bool | None:
        """A control set should give zero within its own expanded uncertainty; None for a
        measuring set."""
        if not self.value.is_control:
            return None
        return abs(self.value.theta_arcsec) <= self.value.expanded_uncertainty_arcsec


@dataclass
class Preview:
    """What the preview panel shows.

    ``this_set`` is the typed set's own value; ``session`` the whole session with it (None
    while that cannot be reduced yet, e.g. a control set alone); ``field_errors`` are
    reduction errors about the typed set's fields; ``problems`` the rest, in plain words;
    ``to_save`` what the form still lacks before it can be saved (a reason, say), which
    never holds back the figures of readings already complete; ``field_warnings`` the
    warnings that point at one field of the typed set (a misread edge at E).
    """

    this_set: SetRecord | None = None
    session: FiducialRecord | None = None
    warnings: list[WarningRecord] = field(default_factory=list)
    field_errors: dict[str, str] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    to_save: list[str] = field(default_factory=list)
    field_warnings: dict[str, str] = field(default_factory=dict)
    stored_sets: list[StoredSet] = field(default_factory=list)
    waiting_for_measuring: bool = False


def _as_input(parsed: ParsedSet) -> ReadingSetIn:
    data = parsed.data
    assert data is not None and data.readings is not None and data.orientation is not None
    return ReadingSetIn(
        orientation=data.orientation,
        unit=data.unit,
        readings=Readings.model_validate(data.readings.model_dump()),
    )


def _typed_request(
    db: Session, session: CalibrationSession, parsed: ParsedSet, replaces: int | None
) -> tuple[FiducialReductionRequest, int]:
    """The stored request with the typed set in it, and the typed set's index there: the
    request of the typed set's condition (as found or as left), which it is reduced with."""
    assert parsed.data is not None
    request, numbers = numbered_reduction_request(
        db, session, as_found=is_as_found(parsed.data.condition)
    )
    if Method(session.method) == Method.COMPARATOR:
        return _typed_coordinates(request, numbers, parsed, replaces)
    sets = list(request.sets)
    typed = _as_input(parsed)
    if replaces is not None and replaces in numbers:
        index = numbers.index(replaces)
        sets[index] = typed
    else:
        index = len(sets)
        sets.append(typed)
    return request.model_copy(update={"sets": sets}), index


def _typed_coordinates(
    request: FiducialReductionRequest, numbers: list[int], parsed: ParsedSet, replaces: int | None
) -> tuple[FiducialReductionRequest, int]:
    """The comparator request with the typed plate position in it (coordinate_sets when
    the session then holds more than one set, or a turned one)."""
    data = parsed.data
    assert data is not None and data.coordinates_mm is not None
    if request.coordinate_sets is not None:
        sets = list(request.coordinate_sets)
    elif request.coordinates_mm is not None:
        sets = [CoordinateSetIn(coordinates_mm=request.coordinates_mm, label=f"set {numbers[0]}")]
    else:
        sets = []
    typed = CoordinateSetIn(
        coordinates_mm=data.coordinates_mm, position_deg=data.position_deg or 0, label="this set"
    )
    if replaces is not None and replaces in numbers:
        index = numbers.index(replaces)
        sets[index] = typed
    else:
        index = len(sets)
        sets.append(typed)
    if len(sets) == 1 and sets[0].position_deg == 0:
        update = {"coordinates_mm": sets[0].coordinates_mm, "coordinate_sets": None}
        return request.model_copy(update=update), 0
    return request.model_copy(update={"coordinates_mm": None, "coordinate_sets": sets}), index


def _only_controls(request: FiducialReductionRequest) -> bool:
    return request.method == Method.SUPERPOSITION and all(
        s.orientation in CONTROL_ORIENTATIONS for s in request.sets
    )


def _probe_controls(request: FiducialReductionRequest) -> tuple[FiducialRecord, str]:
    """Control sets alone cannot be reduced (the session's ϑ needs a measuring set), but
    each set's own value does not depend on the others. So reduce them beside a copy of
    the last one read as a measuring set, and keep only the controls' figures; the copy's
    label is returned so its warnings can be dropped."""
    probe = request.sets[-1].model_copy(update={"orientation": Orientation.E})
    response = reduce_record(request.model_copy(update={"sets": [*request.sets, probe]}))
    return response, f"Set {len(request.sets) + 1}"


def _not_about(label: str, warnings: list[WarningRecord]) -> list[WarningRecord]:
    return [w for w in warnings if not w.message.startswith((f"{label}:", f"{label} "))]


def preview_typed(
    db: Session, session: CalibrationSession, parsed: ParsedSet, *, replaces: int | None = None
) -> Preview:
    """Reduce the session as it would be with the typed set; never raises for bad input."""
    preview = Preview(missing=list(parsed.missing), to_save=still_needed(parsed))
    if parsed.data is None:
        stored = preview_stored(db, session)
        preview.session, preview.problems = stored.session, []
        preview.waiting_for_measuring = stored.waiting_for_measuring
        return preview
    request, index = _typed_request(db, session, parsed, replaces)
    try:
        if _only_controls(request):
            response, probe_label = _probe_controls(request)
            preview.waiting_for_measuring = True
            preview.warnings = _not_about(probe_label, list(response.warnings))
        else:
            response = reduce_record(request)
            preview.session = response
            preview.warnings = list(response.warnings)
    except InvalidInput as exc:
        _sort_errors(preview, exc, index, parsed)
        return preview
    everything = [*response.controls, *response.sets]
    preview.this_set = next((s for s in everything if s.index == index), None)
    preview.field_warnings = _field_warnings(preview.warnings, index, parsed)
    return preview


def _field_warnings(warnings: list[WarningRecord], index: int, parsed: ParsedSet) -> dict[str, str]:
    """The warnings about one mark of the typed set, by the form field(s) of that mark."""
    shown: dict[str, str] = {}
    for w in warnings:
        if w.set_index != index or w.mark not in MARKS:
            continue
        assert w.mark is not None
        names = (near_field(w.mark), far_field(w.mark)) if parsed.pair else (value_field(w.mark),)
        for name in names:
            shown.setdefault(name, w.message)
    return shown


def _sort_errors(preview: Preview, exc: InvalidInput, index: int, parsed: ParsedSet) -> None:
    mode = {"mode": MODE_PAIR if parsed.pair else MODE_SINGLE}
    for error in exc.errors:
        name = form_field_for(error.field, index, mode)
        message = error.message[:1].upper() + error.message[1:]
        if name is None:
            preview.problems.append(message)
        else:
            preview.field_errors.setdefault(name, message)
    if not exc.errors:
        preview.problems.append(exc.detail)


def _empty(request: FiducialReductionRequest) -> bool:
    return not request.sets and request.coordinates_mm is None and request.coordinate_sets is None


def preview_stored(db: Session, session: CalibrationSession) -> Preview:
    """The session's stored sets reduced, as submit would reduce them: as left, or as found
    while only sets measured as found are stored (the as-left ones come after them);
    ``stored_sets`` each plate set's own value by its set number, control sets too before
    there is a measuring set (each one's value does not depend on the others)."""
    preview = Preview()
    try:
        request, numbers = numbered_reduction_request(db, session)
        if _empty(request):
            request, numbers = numbered_reduction_request(db, session, as_found=True)
    except InvalidInput as exc:
        preview.problems = [f"{e.field}: {e.message}" for e in exc.errors] or [exc.detail]
        return preview
    if _empty(request):
        preview.problems.append("No readings yet.")
        return preview
    try:
        if _only_controls(request):
            preview.waiting_for_measuring = True
            response, _ = _probe_controls(request)
        else:
            response = reduce_record(request)
            preview.session = response
            preview.warnings = list(response.warnings)
    except InvalidInput as exc:
        preview.problems = [e.message for e in exc.errors] or [exc.detail]
        return preview
    if request.sets:
        preview.stored_sets = [
            StoredSet(numbers[s.index], s)
            for s in sorted([*response.controls, *response.sets], key=lambda s: s.index)
            if s.index < len(numbers)
        ]
    return preview
