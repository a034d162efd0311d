"""The recall list in the browser, and its CSV for the office's spreadsheet."""

from __future__ import annotations

from fastapi import Request
from fastapi.responses import HTMLResponse, Response

from app import display  # noqa: F401  (registers the template filters)
from app.auth.dependencies import Viewer
from app.deps import Db
from app.errors import InvalidInput
from app.instruments.service import today
from app.recalls import service
from app.recalls.export import recalls_csv
from app.routing import api_router
from app.schemas import Text
from app.web import render

router = api_router(prefix="/recalls", include_in_schema=False)

FIELD = "within_days"
LABEL = "Due within (days)"


def _within_days(text: str) -> int:
    """The window a person typed, or InvalidInput naming the field and the rule."""
    text = text.strip()
    if not text:
        return service.DEFAULT_WITHIN_DAYS
    if not text.isascii() or not text.isdigit() or len(text) > 6:
        raise InvalidInput.on(
            FIELD,
            "whole_number",
            f"give a whole number of days from 0 to {service.MAX_WITHIN_DAYS}; got {text[:20]!r}",
        )
    return service.check_within_days(int(text), FIELD)


@router.get("")
def recall_list(request: Request, db: Db, actor: Viewer, within_days: Text = "") -> HTMLResponse:
    on = today()
    try:
        days = _within_days(within_days)
    except InvalidInput as exc:
        return render(
            request,
            "recalls/list.html",
            {
                "recalls": [],
                "on": on,
                "within_days": within_days,
                "days": None,
                "any_due_dates": True,
                "errors": {FIELD: exc.errors[0].message},
                "label": LABEL,
                "max_days": service.MAX_WITHIN_DAYS,
            },
            principal=actor,
            status_code=422,
        )
    every = service.all_recalls(db, on)
    return render(
        request,
        "recalls/list.html",
        {
            "recalls": service.due_by(every, on, days),
            "any_due_dates": bool(every),
            "on": on,
            "within_days": str(days),
            "days": days,
            "errors": {},
            "label": LABEL,
            "max_days": service.MAX_WITHIN_DAYS,
            "source_text": service.INTERVAL_SOURCE_TEXT,
        },
        principal=actor,
    )


@router.get("/export.csv")
def recall_csv(request: Request, db: Db, _: Viewer, within_days: Text = "") -> Response:
    on = today()
    days = _within_days(within_days)
    body = recalls_csv(service.due_within(db, on, days), str(request.base_url))
    return Response(
        body,
        media_type="text/csv; charset=utf-8",
        headers={
            "Content-Disposition": (
                f'attachment; filename="recalls-{on.isoformat()}-within-{days}-days.csv"'
            )
        },
    )
