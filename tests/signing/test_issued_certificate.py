"""A certificate issued through the real app (a session approved over the API, on SQLite
and PostgreSQL) signed with the lab key registered in that database, in the order the
issuing path signs it, then checked with the customer's commands and by camcal."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

from sqlalchemy import select

from app.certificates.content import CertificateContent
from app.certificates.models import Certificate
from app.signing.keyfiles import KeyRing
from app.signing.service import create_key
from app.signing.signer import lab_signer
from app.signing.verification import verify_dcc, verify_pdf
from tests.api.conftest import Lab
from tests.certificates.conftest import approve, submitted_session
from tests.signing.forms import run, signed_forms, write


def test_an_issued_certificate_signed_with_the_registered_key(lab: Lab, tmp_path: Path) -> None:
    key_dir = tmp_path / "keys"
    with lab.database.transaction() as db:
        key, _ = create_key(
            db,
            None,
            name="Lab signing key",
            organisation="Aerial Camera Calibration Lab",
            country="DE",
            key_dir=key_dir,
            valid_days=30,
        )
        key_id = key.id
    number = approve(lab, submitted_session(lab)["id"])["number"]
    ring = KeyRing(key_dir)
    with lab.database.transaction(write=False) as db:
        certificate = db.scalars(select(Certificate).where(Certificate.number == number)).one()
        content = CertificateContent.model_validate(certificate.content)
        issued_at = certificate.issued_at
        signer = lab_signer(db, ring, dt.datetime.now(dt.UTC))
    forms = signed_forms(signer, content)

    pdf = run(["pdfsig"], write(tmp_path, f"{number}.pdf", forms.pdf))
    assert "Signature is Valid" in pdf.stdout and "Total document signed" in pdf.stdout
    xml = run(
        ["xmlsec1", "--verify", "--enabled-key-data", "x509", "--insecure"],
        write(tmp_path, f"{number}.xml", forms.xml),
    )
    assert xml.returncode == 0, xml.stderr
    with lab.database.transaction(write=False) as db:
        for check in (
            verify_pdf(db, forms.pdf, issued_at=issued_at),
            verify_dcc(db, forms.xml, issued_at=issued_at),
        ):
            assert check.valid, check.problems
            assert check.key_id == key_id and check.current_at_issue is True
