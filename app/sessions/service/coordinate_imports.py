"""A comparator's CSV file into a session: one reading set per plate position, all of
them or none (the request's transaction is rolled back when any is refused)."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.calculations.fiducial_schemas import MarkCoordinates
from app.cameras.fiducial_numbering import name_of
from app.cameras.models import CameraBody
from app.errors import FieldError, InvalidInput
from app.reductions.fiducial import Method, ReadingUnit
from app.sessions.comparator_csv import ComparatorFileError, parse_comparator_csv
from app.sessions.conditions import Condition
from app.sessions.schemas import ReadingSetCreate
from app.sessions.service import checks, drafts, reading_sets
from app.sessions.statements import WrittenSet


def _refused(errors: list[FieldError]) -> InvalidInput:
    count = f"{len(errors)} problem{'s' if len(errors) != 1 else ''}"
    return InvalidInput(
        f"The file has {count}; nothing was stored. " + errors[0].message, errors=errors
    )


def import_coordinates(
    db: Session,
    actor: Principal,
    session_id: int,
    content: bytes,
    position_deg: int = 0,
    *,
    condition: str | None = None,
) -> list[WrittenSet]:
    """Add the file's plate positions as reading sets, in the file's order, each of the
    given condition (as found or as left; None for a session of one condition)."""
    session = drafts.lock_session(db, session_id)
    if Method(session.method) != Method.COMPARATOR:
        raise InvalidInput.on(
            "file", "comparator", f"a {session.method} session takes plate readings, not a file"
        )
    camera = db.get(CameraBody, session.camera_id)
    assert camera is not None
    try:
        plates = parse_comparator_csv(content, name_of(camera.fiducial_numbering), position_deg)
    except ComparatorFileError as exc:
        raise _refused([FieldError(p.field, p.rule, str(p)) for p in exc.problems]) from exc
    sets: list[ReadingSetCreate] = []
    errors: list[FieldError] = []
    for plate in plates:
        data = ReadingSetCreate(
            unit=ReadingUnit.MM,
            coordinates_mm=MarkCoordinates.model_validate(plate.coordinates_mm),
            position_deg=plate.position_deg,
            condition=None if condition is None else Condition(condition),
        )
        try:
            checks.check_marks(db, session, data)
        except InvalidInput as exc:
            for e in exc.errors:
                mark = e.field.rsplit(".", 1)[-1]
                line = plate.lines.get(mark)
                where = f"line {line}" if line else f"position {plate.position_deg}°"
                field = f"file[{line}].mark" if line else "file"
                errors.append(FieldError(field, e.rule, f"{where}: {e.message}"))
        sets.append(data)
    if errors:
        raise _refused(errors)
    return [reading_sets.add_reading_set(db, actor, session_id, data) for data in sets]
