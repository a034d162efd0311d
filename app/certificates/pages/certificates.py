"""Browser pages: certificates (list, page, amend, revoke) and the public verification
page (the review pages are reviews.py). Every form posts and redirects (303), so
nothing needs JavaScript."""

from __future__ import annotations

import datetime as dt
from collections.abc import Callable
from typing import Annotated, Any

from fastapi import File, Form, Request, UploadFile
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app.auth.dependencies import Public, Reviewer, Viewer, client_address, optional_principal
from app.auth.principal import Principal
from app.auth.reauthentication import confirm_password
from app.auth.roles import Role
from app.auth.throttle import policy_from
from app.body_limits import accepts_upload
from app.certificates import numbering
from app.certificates.api import (
    MAX_UPLOAD_BYTES,
    key_ring,
    lab_identity,
    links,
    upload_bytes,
    verification,
)
from app.certificates.formats.pdf import document_context
from app.certificates.queries import listing, records, verifications
from app.certificates.schemas import CertificateStatus
from app.certificates.service import amendments, revocation
from app.deps import Db, read_only
from app.errors import Conflict, DomainError, PermissionDenied
from app.routing import api_router
from app.schemas import IdentifierText, Text
from app.web import render

router = api_router(include_in_schema=False)

STATUS_BADGE = {
    CertificateStatus.VALID: "status-valid",
    CertificateStatus.SUPERSEDED: "status-due-soon",
    CertificateStatus.REVOKED: "status-overdue",
}
VERDICT_BADGE = {
    "pass": "verdict-pass",
    "fail": "verdict-fail",
    "conditional_pass": "verdict-conditional-pass",
    "conditional_fail": "verdict-conditional-fail",
}


def _page_globals() -> dict[str, Any]:
    return {"status_badge": STATUS_BADGE, "verdict_badge": VERDICT_BADGE}


@router.get("/certificates")
def certificate_list(
    request: Request,
    db: Db,
    actor: Viewer,
    camera_serial: IdentifierText | None = None,
    issued_from: dt.date | None = None,
    issued_to: dt.date | None = None,
) -> HTMLResponse:
    rows = listing.list_certificates(
        db,
        camera_serial=camera_serial or None,
        issued_from=issued_from,
        issued_to=issued_to,
        limit=200,
        offset=0,
    )
    return render(
        request,
        "certificates/list.html",
        {
            "rows": [(c, r, records.status_of(c)) for c, r in rows],
            "may_review": actor.role.at_least(Role.REVIEWER),
            "filters": {
                "camera_serial": camera_serial or "",
                "issued_from": issued_from.isoformat() if issued_from else "",
                "issued_to": issued_to.isoformat() if issued_to else "",
            },
            **_page_globals(),
        },
        principal=actor,
        block="results",
    )


def _certificate_page(
    request: Request,
    db: Db,
    actor: Principal,
    number: IdentifierText,
    *,
    notice: str | None = None,
    error: str | None = None,
    lab_missing: list[str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    certificate, content = records.content_of(db, number)
    return render(
        request,
        "certificates/show.html",
        {
            "certificate": certificate,
            "status": records.status_of(certificate),
            "revisions": records.revisions_of(db, certificate.base_number),
            "links": links(number, lab_identity(request, db), certificate.verification_code),
            "may_review": actor.role.at_least(Role.REVIEWER),
            "notice": notice,
            "error": error,
            "lab_missing": lab_missing,
            **document_context(content),
            **_page_globals(),
        },
        principal=actor,
        status_code=status_code,
    )


@router.get("/certificates/{number}")
def certificate_page(
    number: IdentifierText, request: Request, db: Db, actor: Viewer, issued: bool = False
) -> HTMLResponse:
    notice = f"Certificate {number} was issued." if issued else None
    return _certificate_page(request, db, actor, number, notice=notice)


def _certificate_action(
    request: Request, db: Db, actor: Principal, number: str, reason: str, action: Callable[[], str]
) -> Response:
    if len(reason.strip()) < 3:
        return _certificate_page(
            request, db, actor, number, error="Give the reason.", status_code=422
        )
    try:
        target = action()
    except (Conflict, PermissionDenied) as exc:
        db.rollback()
        return _certificate_page(
            request,
            db,
            actor,
            number,
            error=exc.detail,
            lab_missing=exc.extensions.get("missing"),
            status_code=exc.status,
        )
    return RedirectResponse(f"/certificates/{target}", status_code=303)


@router.post("/certificates/{number}/amend")
def amend(
    number: IdentifierText,
    request: Request,
    db: Db,
    actor: Reviewer,
    reason: Annotated[Text, Form(max_length=2000)] = "",
    password: Annotated[str, Form(max_length=1024)] = "",
) -> Response:
    # An amended certificate carries the reviewer's signature as an approval does, so it
    # is given the same way: with the password, checked and throttled like a sign-in.
    if len(reason.strip()) >= 3:
        refused = _password_refused(request, db, actor, number, password, "amend")
        if refused is not None:
            return refused

    def act() -> str:
        lab = lab_identity(request, db)
        ring = key_ring(request)
        return amendments.amend_certificate(db, actor, number, reason.strip(), lab, ring).number

    return _certificate_action(request, db, actor, number, reason, act)


def _password_refused(
    request: Request, db: Db, actor: Principal, number: str, password: str, act: str
) -> Response | None:
    if not password:
        what = "sign the amended certificate" if act == "amend" else "revoke the certificate"
        return _certificate_page(
            request, db, actor, number, error=f"Enter your password to {what}.", status_code=422
        )
    checked = confirm_password(
        db,
        actor,
        password,
        client_address(request),
        policy=policy_from(request.app.state.settings),
        purpose=f"{act} certificate {number}",
    )
    if checked.ok:
        return None
    page = _certificate_page(
        request,
        db,
        actor,
        number,
        error=checked.error,
        status_code=checked.status_code,
    )
    page.headers.update(checked.headers)
    return page


@router.post("/certificates/{number}/revoke")
def revoke(
    number: IdentifierText,
    request: Request,
    db: Db,
    actor: Reviewer,
    reason: Annotated[Text, Form(max_length=2000)] = "",
    password: Annotated[str, Form(max_length=1024)] = "",
) -> Response:
    # Withdrawing a certificate a customer relies on is as weighty as issuing one: a
    # browser left signed in must not be enough for it either.
    if len(reason.strip()) >= 3:
        refused = _password_refused(request, db, actor, number, password, "revoke")
        if refused is not None:
            return refused

    def act() -> str:
        return revocation.revoke_certificate(db, actor, number, reason.strip()).number

    return _certificate_action(request, db, actor, number, reason, act)


def _verify_page(
    request: Request,
    db: Db,
    number: IdentifierText,
    checked: str | None,
    principal: Principal | None,
    *,
    data: bytes | None = None,
    code: str | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    # A signed-in person of the lab sees what the certificate says anyway.
    result = verification(db, number, checked, data, code=code, signed_in=principal is not None)
    return render(
        request,
        "certificates/verify.html",
        {"v": result, **_page_globals()},
        principal=principal,
        status_code=status_code if result.found else 404,
    )


def _viewer_or_none(request: Request, db: Db) -> Principal | None:
    # Signed-in visitors keep their navigation; anyone else sees the page as the public.
    try:
        return optional_principal(request, db)
    except DomainError:
        return None


@router.get("/verify", dependencies=[Public])
def verify_form(request: Request, db: Db, number: IdentifierText | None = None) -> Response:
    if number and numbering.is_certificate_number(number.strip().upper()):
        return RedirectResponse(f"/verify/{number.strip().upper()}", status_code=303)
    return render(
        request,
        "certificates/verify.html",
        {"v": None, "asked": number, **_page_globals()},
        principal=_viewer_or_none(request, db),
    )


@router.get("/verify/{number}", dependencies=[Public])
def verify_page(
    request: Request, db: Db, number: IdentifierText, code: IdentifierText | None = None
) -> HTMLResponse:
    return _verify_page(request, db, number, None, _viewer_or_none(request, db), code=code)


@router.post("/verify/{number}", dependencies=[Public])
@read_only
@accepts_upload(MAX_UPLOAD_BYTES)
def verify_upload_page(
    request: Request, db: Db, number: IdentifierText, file: Annotated[UploadFile, File()]
) -> HTMLResponse:
    data = upload_bytes(file)
    checked = verifications.digest_of(data)
    return _verify_page(request, db, number, checked, _viewer_or_none(request, db), data=data)
