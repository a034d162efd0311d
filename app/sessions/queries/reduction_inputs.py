"""A session's stored readings and constants as one reduction request: what submit
stores and the previews show, read with the prebuilt statements of
``app.sessions.statements``."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any, Protocol

from pydantic import ValidationError
from sqlalchemy.orm import Session

from app.calculations.fiducial_schemas import (
    FiducialReductionRequest,
    MarkCoordinates,
    NearFar,
    Readings,
    ReadingSetIn,
)
from app.errors import FieldError, InvalidInput, field_path
from app.reductions import fiducial
from app.reductions.fiducial import Method
from app.sessions.conditions import (
    SessionRequests,
    as_left_needed,
    split_by_condition,
)
from app.sessions.statements import (
    MASTER_CALIBRATION_ROW,
    READINGS_OF_SESSION,
    REDUCTION_CONSTANTS,
    AnyRow,
    SessionLike,
)


class StoredReading(Protocol):
    """One mark's stored reading (a Reading, or a row of one)."""

    @property
    def mark(self) -> str: ...
    @property
    def value(self) -> float | None: ...
    @property
    def near(self) -> float | None: ...
    @property
    def far(self) -> float | None: ...
    @property
    def x_mm(self) -> float | None: ...
    @property
    def y_mm(self) -> float | None: ...


def reduction_request(
    db: Session, session: SessionLike, *, as_found: bool = False
) -> FiducialReductionRequest:
    """The session's current readings and constants as one reduction request: of the sets
    as left (all of them, for a session of one condition), or of those as found."""
    return numbered_reduction_request(db, session, as_found=as_found)[0]


def numbered_reduction_request(
    db: Session, session: SessionLike, *, as_found: bool = False
) -> tuple[FiducialReductionRequest, list[int]]:
    """reduction_request(), with the set number of each of its sets, in their order."""
    constants = reduction_constants(db, session)
    master = master_of(db, session)
    left, found = split_by_condition(current_readings(db, session))
    sets = found if as_found else left
    request = request_from(Method(session.method), constants, master, sets)
    return request, [readings[0].set_number for readings in sets]


def session_requests_of(db: Session, session: SessionLike) -> SessionRequests:
    """What submit and a correction reduce: as left, and as found if any set was."""
    constants = reduction_constants(db, session)
    return session_requests(
        Method(session.method), constants, master_of(db, session), current_readings(db, session)
    )


def session_requests(
    method: Method,
    constants: AnyRow,
    master: AnyRow | None,
    sets: Sequence[Sequence[AnyRow]],
) -> SessionRequests:
    left, found = split_by_condition(sets)
    if found and not left:
        raise as_left_needed()
    return SessionRequests(
        as_left=request_from(method, constants, master, left),
        as_found=request_from(method, constants, master, found) if found else None,
    )


def stored_out_of_range(exc: ValidationError) -> InvalidInput:
    """Readings or constants stored before their ranges were enforced, that the ranges
    now refuse: a 422 saying what to correct, rather than a session that fails for good."""
    errors = [
        FieldError(field_path(e["loc"]) or "session", e["type"], e["msg"])
        for e in exc.errors(include_url=False)
    ]
    detail = "; ".join(f"{e.field}: {e.message}" for e in errors[:5])
    return InvalidInput(
        f"Stored values are outside the accepted ranges; revise the reading set or correct "
        f"the camera or instrument: {detail}",
        errors=errors,
    )


def reduction_constants(db: Session, session: SessionLike) -> AnyRow:
    """The camera's and the specification's constants and those of the instrument's
    calibration the session names, in one query."""
    return db.execute(REDUCTION_CONSTANTS, {"session_id": session.id}).one()


def master_of(db: Session, session: SessionLike) -> AnyRow | None:
    """The right-angle master's calibration the session names, if it uses one."""
    if session.master_calibration_id is None:
        return None
    return db.execute(MASTER_CALIBRATION_ROW, {"id": session.master_calibration_id}).one()


def current_readings(db: Session, session: SessionLike) -> list[list[AnyRow]]:
    """The readings of the latest revision of each set, one list per set, in set order."""
    by_revision: dict[tuple[int, int], list[AnyRow]] = {}
    for row in db.execute(READINGS_OF_SESSION, {"session_id": session.id}):
        by_revision.setdefault((row.set_number, row.revision), []).append(row)
    # In revision order within a set number, so the last one kept is the current one.
    current = {number: readings for (number, _), readings in by_revision.items()}
    return list(current.values())


def request_from(
    method: Method,
    constants: AnyRow,
    master: AnyRow | None,
    sets: Sequence[Sequence[AnyRow]],
) -> FiducialReductionRequest:
    try:
        return _request_from(method, constants, master, sets)
    except ValidationError as exc:
        raise stored_out_of_range(exc) from exc


def _request_from(
    method: Method,
    constants: AnyRow,
    master: AnyRow | None,
    sets: Sequence[Sequence[AnyRow]],
) -> FiducialReductionRequest:
    body: dict[str, Any] = {
        "method": method,
        "s_mm": constants.fiducial_distance_mm,
        "s_ac_mm": constants.s_ac_mm,
        "s_bd_mm": constants.s_bd_mm,
        "tolerance_arcsec": constants.tolerance_arcsec,
        "decision_rule": constants.decision_rule,
    }
    if method == Method.COMPARATOR:
        body["reading_u_mm"] = constants.coordinate_u_mm
        body.update(calibration_constants(constants))
        body.update(principal_point_of(constants))
        body.update(coordinate_sets_of(sets))
    else:
        # The comparator measures the distances; the plates take the camera's stated ones.
        body["s_u_mm"] = constants.fiducial_distance_u_mm or 0.0
        body["division_mm"] = constants.division_mm
        body["division_u_mm"] = constants.division_u_mm or 0.0
        body["reading_u_div"] = constants.reading_u_div
        body["sets"] = [reading_set_in(readings) for readings in sets]
    if master is not None:
        body["master_deviation_arcsec"] = master.deviation_arcsec or 0.0
        body["master_u_arcsec"] = master.deviation_u_arcsec or 0.0
    return FiducialReductionRequest.model_validate(body)


def calibration_constants(constants: AnyRow) -> dict[str, Any]:
    """The specification's fiducial limits and the comparator's own calibration, where
    stated: a session without them asks what the comparator method always asked."""
    body: dict[str, Any] = {}
    for name in ("corner_tolerance_arcsec", "centre_tolerance_um"):
        if getattr(constants, name) is not None:
            body[name] = getattr(constants, name)
    if constants.scale_error_ppm is not None or constants.squareness_arcsec is not None:
        body["comparator"] = {
            "scale_error_ppm": constants.scale_error_ppm or 0.0,
            "scale_error_u_ppm": constants.scale_error_u_ppm or 0.0,
            "squareness_arcsec": constants.squareness_arcsec or 0.0,
            "squareness_u_arcsec": constants.squareness_u_arcsec or 0.0,
        }
    return body


def principal_point_of(constants: AnyRow) -> dict[str, Any]:
    """The camera's calibrated principal point, its uncertainty and source, as the session
    finds them when it is reduced (the result keeps them in its inputs); nothing for a
    camera without one, whose centre offset is then from the frame's origin."""
    if constants.principal_point_x_mm is None or constants.principal_point_y_mm is None:
        return {}
    return {
        "principal_point_mm": (constants.principal_point_x_mm, constants.principal_point_y_mm),
        "principal_point_u_mm": constants.principal_point_u_mm or 0.0,
        "principal_point_source": constants.principal_point_source,
    }


def coordinate_sets_of(sets: Sequence[Sequence[AnyRow]]) -> dict[str, Any]:
    """One set at position 0° as coordinates_mm (the request Method C always took), several
    sets or a turned plate as coordinate_sets, each labelled with its set number."""
    if not sets:
        return {}
    if len(sets) == 1 and not sets[0][0].position_deg:
        return {"coordinates_mm": MarkCoordinates.model_validate(coordinates_of(sets[0]))}
    return {
        "coordinate_sets": [
            {
                "coordinates_mm": coordinates_of(readings),
                "position_deg": readings[0].position_deg or 0,
                "label": f"set {readings[0].set_number}",
            }
            for readings in sets
        ]
    }


def coordinates_of(readings: Iterable[StoredReading]) -> dict[str, tuple[float, float]]:
    return {r.mark: (float(r.x_mm or 0.0), float(r.y_mm or 0.0)) for r in readings}


def reading_values(readings: Iterable[StoredReading]) -> dict[str, float | NearFar]:
    out: dict[str, float | NearFar] = {}
    for r in readings:
        if r.value is not None:
            out[r.mark] = r.value
        else:
            assert r.near is not None and r.far is not None
            out[r.mark] = NearFar(near=r.near, far=r.far)
    return out


def reading_set_in(readings: Sequence[AnyRow]) -> ReadingSetIn:
    """A stored set of plate readings; each row carries its set's orientation and unit."""
    first = readings[0]
    assert first.orientation is not None, "plate readings always carry an orientation"
    return ReadingSetIn(
        orientation=fiducial.Orientation(first.orientation),
        unit=fiducial.ReadingUnit(first.unit),
        readings=Readings.model_validate(reading_values(readings)),
    )
