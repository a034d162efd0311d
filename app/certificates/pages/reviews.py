"""The reviewer's pages: the queue of sessions waiting for review, and the review page of
one session, where its result, readings with their history, the instruments and what the
certificate will say are shown, and the decision is taken.

Approving here is a signature: it needs an explicit confirmation and the reviewer's
password (``app.auth.reauthentication``, throttled like sign-in). The API's approval,
with a token, is the machine path and takes neither (docs in ``approve_session``)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Annotated

from fastapi import Form, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app.auth.dependencies import Reviewer, Technician, client_address
from app.auth.principal import Principal
from app.auth.reauthentication import confirm_password
from app.auth.throttle import policy_from
from app.certificates.api import key_ring, lab_identity
from app.certificates.formats.pdf import document_context
from app.certificates.pages.certificates import STATUS_BADGE, VERDICT_BADGE
from app.certificates.queries import preview, reviews
from app.certificates.queries.corrections import open_correction_of
from app.certificates.service import corrections, decisions
from app.deps import Db
from app.errors import Conflict, InvalidInput, NotFound, PermissionDenied
from app.pagination import PathId
from app.routing import api_router
from app.schemas import Text
from app.sessions.pages.result_view import result_context
from app.sessions.queries.views import session_view
from app.sessions.schemas import SessionStatus
from app.web import render

router = api_router(include_in_schema=False)

CONFIRMATION = "on"  # what a ticked checkbox sends (macros.checkbox)


def _queue_page(
    request: Request,
    db: Db,
    actor: Principal,
    *,
    error: str | None = None,
    done: str | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    return render(
        request,
        "certificates/reviews.html",
        {
            "waiting": reviews.review_queue(db, status=SessionStatus.SUBMITTED),
            "returned": reviews.review_queue(db, status=SessionStatus.RETURNED),
            "changed": reviews.review_queue(db, status=SessionStatus.CHANGED),
            "error": error,
            "done": done,
            "verdict_badge": VERDICT_BADGE,
        },
        principal=actor,
        block="queue",
        status_code=status_code,
    )


@router.get("/reviews")
def review_queue(
    request: Request, db: Db, actor: Reviewer, returned: str | None = None
) -> HTMLResponse:
    done = f"{returned} was returned to its technician." if returned else None
    return _queue_page(request, db, actor, done=done)


def _review_page(
    request: Request,
    db: Db,
    actor: Principal,
    session_id: int,
    *,
    error: str | None = None,
    field_errors: Mapping[str, str] | None = None,
    values: Mapping[str, str] | None = None,
    lab_missing: list[str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    view = session_view(db, session_id)
    context = result_context(db, view)
    if context is None:
        raise NotFound(f"{view.session.reference} has no result yet: there is nothing to review.")
    result = context["result"]
    lab = lab_identity(request, db)
    under_way = open_correction_of(db, session_id)
    corrects = (under_way[1], under_way[0].reason) if under_way else None
    content = preview.preview_content(db, actor, view.session, result, lab, corrects=corrects)
    blocker = reviews.why_not_reviewable(db, actor, view.session)
    return render(
        request,
        "certificates/review.html",
        {
            **context,
            **document_context(content),
            "reviewing": True,
            "correction": under_way[0] if under_way else None,
            "corrects": under_way[1] if under_way else None,
            "blocker": blocker,
            "history": reviews.reviews_of(db, session_id),
            "error": error,
            "field_errors": field_errors or {},
            "values": values or {},
            "lab_missing": lab_missing,
            "verdict_badge": VERDICT_BADGE,
            "status_badge": STATUS_BADGE,
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("/reviews/{session_id}")
def review_page(session_id: PathId, request: Request, db: Db, actor: Reviewer) -> HTMLResponse:
    return _review_page(request, db, actor, session_id)


def _refusals(
    request: Request, db: Db, actor: Principal, session_id: int, action: Callable[[], Response]
) -> Response:
    """Run a decision; a refusal re-renders the review page saying why, with its status
    (a stale result shows the current one, which the reviewer must review instead)."""
    try:
        return action()
    except (PermissionDenied, Conflict) as exc:
        db.rollback()
        return _review_page(
            request,
            db,
            actor,
            session_id,
            error=exc.detail,
            lab_missing=exc.extensions.get("missing"),
            status_code=exc.status,
        )


@router.post("/reviews/{session_id}/approve")
def approve(
    session_id: PathId,
    request: Request,
    db: Db,
    actor: Reviewer,
    result_id: Annotated[int, Form(ge=1)],
    password: Annotated[str, Form(max_length=1000)] = "",
    confirmed: Annotated[str, Form(max_length=20)] = "",
    comment: Annotated[Text, Form(max_length=2000)] = "",
) -> Response:
    values = {"comment": comment, "confirmed": confirmed}
    problems: dict[str, str] = {}
    if confirmed != CONFIRMATION:
        problems["confirmed"] = "Tick the box to confirm that you reviewed this result."
    if not password:
        problems["password"] = "Enter your password to sign the approval."
    if problems:
        return _review_page(
            request, db, actor, session_id, field_errors=problems, values=values, status_code=422
        )
    checked = confirm_password(
        db,
        actor,
        password,
        client_address(request),
        policy=policy_from(request.app.state.settings),
        purpose=f"approve calibration_session {session_id}",
    )
    if not checked.ok:
        page = _review_page(
            request,
            db,
            actor,
            session_id,
            field_errors={"password": checked.error or ""},
            values=values,
            status_code=checked.status_code,
        )
        page.headers.update(checked.headers)
        return page

    def act() -> Response:
        certificate = decisions.approve_session(
            db,
            actor,
            session_id,
            result_id,
            comment.strip(),
            lab_identity(request, db),
            key_ring(request),
            signed_with_password=True,
        )
        return RedirectResponse(f"/certificates/{certificate.number}?issued=1", status_code=303)

    return _refusals(request, db, actor, session_id, act)


@router.post("/reviews/{session_id}/return")
def return_to_technician(
    session_id: PathId,
    request: Request,
    db: Db,
    actor: Reviewer,
    comment: Annotated[Text, Form(max_length=2000)] = "",
) -> Response:
    if len(comment.strip()) < 3:
        return _review_page(
            request,
            db,
            actor,
            session_id,
            field_errors={
                "return_comment": "Say what the technician must correct: a return needs a comment."
            },
            status_code=422,
        )

    def act() -> Response:
        review = decisions.return_session(db, actor, session_id, comment.strip())
        reference = f"CS-{review.session_id:06d}"
        return RedirectResponse(f"/reviews?returned={reference}", status_code=303)

    return _refusals(request, db, actor, session_id, act)


@router.post("/sessions/{session_id}/corrections")
def open_correction(
    session_id: PathId,
    db: Db,
    actor: Technician,
    reason: Annotated[Text, Form(max_length=2000)] = "",
) -> Response:
    """Reopen a certified session for correction (§7.8.8); refusals are the error page."""
    if len(reason.strip()) < 3:
        raise InvalidInput.on("reason", "min_length", "say why the certified session is corrected")
    corrections.open_correction(db, actor, session_id, reason.strip())
    return RedirectResponse(f"/sessions/{session_id}?correction=opened", status_code=303)
