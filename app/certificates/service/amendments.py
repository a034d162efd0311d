"""Amending a certificate: a new revision, signed, that names the one it supersedes, why,
and what changed; the superseded one gets a status row and stays retrievable."""

from __future__ import annotations

import datetime as dt

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.certificates import numbering
from app.certificates.content.assembly import LabIdentity, build_content
from app.certificates.content.changes import changes_since
from app.certificates.content.document import CertificateContent, Supersession
from app.certificates.independence import require_independent
from app.certificates.models import Certificate
from app.certificates.queries.records import get_certificate
from app.certificates.schemas import CertificateStatus
from app.certificates.service.issuing import require_ready_to_issue, store_certificate
from app.certificates.service.status import change_status, require_valid
from app.db import utcnow
from app.errors import Conflict
from app.sessions.queries.records import get_session
from app.sessions.schemas import SessionStatus
from app.signing.keyfiles import KeyRing
from app.signing.signer import lab_signer


def amend_certificate(
    db: Session,
    actor: Principal,
    number: str,
    reason: str,
    lab: LabIdentity,
    ring: KeyRing,
    *,
    reviewed_correction: bool = False,
) -> Certificate:
    """A new revision from the session's current result and today's records of camera
    and customer, keeping the traceability the original stated (the instruments as they
    were calibrated when the measurement was made). The new revision is signed; the one
    it supersedes keeps its stored bytes, signed or not.

    With ``reviewed_correction`` it is the approval of a corrected certified session
    (``app.certificates.service.corrections``): its result may differ from the one certified, and
    the amendment says how. Otherwise (a corrected customer or camera record) the result
    must be the one certified and no correction under way: corrected readings are
    approved on their review page only."""
    require_ready_to_issue(lab)
    old = get_certificate(db, number, for_update=True)
    require_valid(old, "amended")
    issued_at = utcnow()
    signer = lab_signer(db, ring, issued_at)
    old_content = CertificateContent.model_validate(
        db.scalar(select(Certificate.content).where(Certificate.id == old.id))
    )
    session = get_session(db, old.session_id, for_update=True)
    result = require_independent(db, actor, session)
    if not reviewed_correction and (
        session.status == SessionStatus.CORRECTING.value or result.id != old.result_id
    ):
        raise Conflict(
            f"{session.reference} is being corrected ({session.status}): its amended "
            "certificate is issued when the correction is approved on its review page."
        )
    revision = old.revision + 1
    new_number = numbering.revision_number(old.base_number, revision)
    content = build_content(
        db,
        session=session,
        result=result,
        authorizer=actor,
        lab=lab,
        number=new_number,
        base_number=old.base_number,
        revision=revision,
        issued_at=issued_at,
        instruments=old_content.instruments,
        supersedes=Supersession(
            number=old.number,
            issued_on=old.issued_at.astimezone(dt.UTC).date(),
            pdf_sha256=old.pdf_sha256,
            reason=reason,
            changes=changes_since(db, old, old_content, result),
        ),
    )
    new = store_certificate(
        db, actor, content, session=session, result=result, supersedes=old, signer=signer
    )
    change_status(db, actor, old, CertificateStatus.SUPERSEDED, reason, superseded_by=new)
    return new
