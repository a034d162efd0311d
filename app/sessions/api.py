from __future__ import annotations

import datetime as dt
from typing import Annotated, Literal

from fastapi import File, Form, UploadFile, status

from app.auth.dependencies import Technician, Viewer
from app.calculations.fiducial_schemas import FiducialReductionResponse
from app.calculations.fiducial_service import response_of
from app.deps import Db, read_only, short_read
from app.pagination import Limit, Offset, PathId, QueryId, SearchText
from app.routing import api_router
from app.sessions import comparator_csv
from app.sessions.conditions import Condition
from app.sessions.models import Result
from app.sessions.queries import records
from app.sessions.queries.listing import session_summaries
from app.sessions.schemas import (
    ReadingSetCreate,
    ReadingSetRead,
    ReadingSetRevise,
    ResultRead,
    SessionCreate,
    SessionPage,
    SessionRead,
    SessionStatus,
    SessionUpdate,
)
from app.sessions.service import coordinate_imports, drafts, reading_sets, submission

router = api_router(prefix="/api/v1/sessions", tags=["sessions"])


def _result(result: Result) -> ResultRead:
    return ResultRead.model_validate(result)


@router.post("", status_code=status.HTTP_201_CREATED)
def create_session(data: SessionCreate, db: Db, actor: Technician) -> SessionRead:
    return SessionRead.model_validate(drafts.create_session(db, actor, data))


@router.get("")
@short_read
def list_sessions(
    db: Db,
    _: Viewer,
    camera_serial: SearchText | None = None,
    camera_id: QueryId | None = None,
    status: SessionStatus | None = None,
    performed_from: dt.date | None = None,
    performed_to: dt.date | None = None,
    limit: Limit = 50,
    offset: Offset = 0,
) -> SessionPage:
    rows = session_summaries(
        db,
        camera_serial=camera_serial,
        camera_id=camera_id,
        status=status,
        performed_from=performed_from,
        performed_to=performed_to,
        limit=limit + 1,
        offset=offset,
    )
    return SessionPage.of(rows, limit, offset, lambda summary: summary)


@router.get("/{session_id}")
@short_read
def get_session(session_id: PathId, db: Db, _: Viewer) -> SessionRead:
    return SessionRead.model_validate(records.get_session(db, session_id))


@router.patch("/{session_id}")
def update_session(
    session_id: PathId, data: SessionUpdate, db: Db, actor: Technician
) -> SessionRead:
    return SessionRead.model_validate(drafts.update_session(db, actor, session_id, data))


@router.post("/{session_id}/reading-sets", status_code=status.HTTP_201_CREATED)
def add_reading_set(
    session_id: PathId, data: ReadingSetCreate, db: Db, actor: Technician
) -> ReadingSetRead:
    reading_set = reading_sets.add_reading_set(db, actor, session_id, data)
    return records.to_reading_set_read(reading_set, current=True)


@router.post("/{session_id}/reading-sets/csv", status_code=status.HTTP_201_CREATED)
def import_reading_sets(
    session_id: PathId,
    db: Db,
    actor: Technician,
    file: Annotated[
        UploadFile, File(description="The comparator's CSV: mark, x, y (mm), optionally position.")
    ],
    position_deg: Annotated[Literal[0, 90, 180, 270], Form()] = 0,
    condition: Annotated[
        Condition | None,
        Form(description="as_found or as_left, for every set of the file; none: one condition."),
    ] = None,
) -> list[ReadingSetRead]:
    """Comparator coordinates from a CSV file (docs/methods/fiducial-calibration.md): one
    set per plate position, the marks by the maker's number or by name. Every problem is
    named by line and column, and nothing of a bad file is stored."""
    content = file.file.read(comparator_csv.MAX_BYTES + 1)
    written = coordinate_imports.import_coordinates(
        db, actor, session_id, content, position_deg, condition=condition
    )
    return [records.to_reading_set_read(s, current=True) for s in written]


@router.get("/{session_id}/reading-sets")
def list_reading_sets(session_id: PathId, db: Db, _: Viewer) -> list[ReadingSetRead]:
    """Every revision of every set; ``current`` marks the ones the result uses."""
    return records.reading_set_history(db, session_id)


@router.post(
    "/{session_id}/reading-sets/{set_number}/revisions", status_code=status.HTTP_201_CREATED
)
def revise_reading_set(
    session_id: PathId, set_number: PathId, data: ReadingSetRevise, db: Db, actor: Technician
) -> ReadingSetRead:
    """Correct a set: the new revision replaces it in the result, the old stays readable.
    On a submitted session a new result is stored and the session goes back to its
    technician (status changed): a review opened before cannot approve it."""
    reading_set, _ = reading_sets.revise_reading_set(db, actor, session_id, set_number, data)
    return records.to_reading_set_read(reading_set, current=True)


@router.post("/{session_id}/preview")
@read_only
def preview_session(session_id: PathId, db: Db, _: Technician) -> FiducialReductionResponse:
    """Reduce the current readings without storing anything."""
    return response_of(records.preview(db, session_id))


@router.post("/{session_id}/submit")
def submit_session(session_id: PathId, db: Db, actor: Technician) -> ResultRead:
    return _result(submission.submit_session(db, actor, session_id))


@router.get("/{session_id}/result")
@short_read
def get_result(session_id: PathId, db: Db, _: Viewer) -> ResultRead:
    return _result(records.current_result(db, session_id))


@router.get("/{session_id}/results")
def list_results(session_id: PathId, db: Db, _: Viewer) -> list[ResultRead]:
    return [_result(r) for r in records.results_of(db, session_id)]
