from __future__ import annotations

from typing import Annotated

from fastapi import Query

from app.auth.dependencies import Viewer
from app.deps import Db
from app.instruments.service import today
from app.recalls import service
from app.recalls.schemas import RecallList, RecallRead
from app.routing import api_router

router = api_router(prefix="/api/v1/recalls", tags=["recalls"])

WithinDays = Annotated[
    int,
    Query(
        ge=0,
        le=service.MAX_WITHIN_DAYS,
        description="Cameras due within this many days from today, and every overdue one.",
    ),
]


@router.get("")
def list_recalls(
    db: Db, _: Viewer, within_days: WithinDays = service.DEFAULT_WITHIN_DAYS
) -> RecallList:
    """Cameras due for recalibration, overdue first, with the customer's contact."""
    on = today()
    recalls = service.due_within(db, on, within_days)
    return RecallList(
        on=on,
        within_days=within_days,
        items=[RecallRead.model_validate(r) for r in recalls],
    )
