"""The home page: my open sessions, sessions waiting for review, instruments falling due,
and for admins what stops certificates from being signed (and so issued)."""

from __future__ import annotations

import datetime as dt

from fastapi import Request
from fastapi.responses import HTMLResponse

from app import display  # noqa: F401  (registers the template filters)
from app.auth.dependencies import Viewer
from app.auth.roles import Role
from app.dashboard import service
from app.deps import Db
from app.instruments.service import today
from app.laboratory.service import effective_laboratory
from app.recalls.service import DEFAULT_WITHIN_DAYS, all_recalls, due_by
from app.routing import api_router
from app.sessions.queries.records import user_names
from app.signing.queries import signing_alerts
from app.web import render

router = api_router(include_in_schema=False)
# The card shows the first few; the recall list has them all.
RECALLS_SHOWN = 5


@router.get("/")
def dashboard(request: Request, db: Db, actor: Viewer) -> HTMLResponse:
    on = today()
    mine = service.open_sessions_of(db, actor.user_id)
    waiting = service.sessions_awaiting_review(db)
    instruments = service.instruments_needing_attention(
        db, on, request.app.state.settings.instrument_due_soon_days
    )
    every_recall = all_recalls(db, on)
    recalls = due_by(every_recall, on, DEFAULT_WITHIN_DAYS)
    names = user_names(db, (line.session.performed_by_id for line in waiting))
    lab_missing = (
        effective_laboratory(db, request.app.state.settings).missing_for_issuing
        if actor.role is Role.ADMIN
        else []
    )
    # Only an admin can act on these (with `camcal keys`); a reviewer hears of a missing
    # key when an approval is refused.
    alerts = (
        signing_alerts(
            db,
            request.app.state.key_ring,
            dt.datetime.now(dt.UTC),
            warning_days=request.app.state.settings.signing_key_warning_days,
        )
        if actor.role.at_least(Role.ADMIN)
        else []
    )
    return render(
        request,
        "dashboard/index.html",
        {
            "mine": mine,
            "waiting": waiting,
            "instruments": instruments,
            "any_instruments": bool(instruments) or service.has_instruments(db),
            "recalls": recalls[:RECALLS_SHOWN],
            "recall_count": len(recalls),
            "recall_days": DEFAULT_WITHIN_DAYS,
            "any_due_dates": bool(every_recall),
            "names": names,
            "lab_missing": lab_missing,
            "signing_alerts": alerts,
        },
        principal=actor,
    )
