"""What the certificate of a result would say if it were approved now: the review page shows
it before the reviewer signs."""

from __future__ import annotations

import datetime as dt

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.auth.principal import Principal
from app.certificates.content.assembly import LabIdentity, build_content, instruments_used
from app.certificates.content.changes import changes_since
from app.certificates.content.document import CertificateContent, Supersession
from app.certificates.models import Certificate
from app.db import utcnow
from app.sessions.models import CalibrationSession, Result

PREVIEW_NUMBER = "(drawn at issue)"


def preview_content(
    db: Session,
    actor: Principal,
    session: CalibrationSession,
    result: Result,
    lab: LabIdentity,
    *,
    corrects: tuple[Certificate, str] | None = None,
) -> CertificateContent:
    """What the certificate of ``result`` would say if ``actor`` approved it now: the
    content the issue assembles (or, for a correction, the amendment of ``corrects``'s
    certificate with its reason), with its number still to be drawn. Writes nothing."""
    issued_at = utcnow()
    instruments = instruments_used(db, session)
    revision, supersedes = 0, None
    if corrects is not None:
        old, reason = corrects
        old_content = CertificateContent.model_validate(
            db.scalar(select(Certificate.content).where(Certificate.id == old.id))
        )
        # As amend_certificate assembles it: the traceability the original stated.
        instruments, revision = old_content.instruments, old.revision + 1
        supersedes = Supersession(
            number=old.number,
            issued_on=old.issued_at.astimezone(dt.UTC).date(),
            pdf_sha256=old.pdf_sha256,
            reason=reason,
            changes=changes_since(db, old, old_content, result),
        )
    return build_content(
        db,
        session=session,
        result=result,
        authorizer=actor,
        lab=lab,
        number=PREVIEW_NUMBER,
        base_number=PREVIEW_NUMBER,
        revision=revision,
        issued_at=issued_at,
        instruments=instruments,
        supersedes=supersedes,
    )
