"""A certificate issued through the real app (a session approved over the API, on SQLite
and PostgreSQL) with a lab key created as `camcal keys create` makes it, in the app's key
directory while the app runs, then checked with the customer's commands and by camcal."""

from __future__ import annotations

from pathlib import Path

from sqlalchemy import select

from app.certificates.models import Certificate
from app.signing.service import create_key
from app.signing.verification import verify_dcc, verify_pdf
from tests.api.conftest import make_lab
from tests.certificates.conftest import approve, submitted_session
from tests.conftest import DatabaseUnderTest
from tests.signing.forms import run, write


def test_an_issued_certificate_signed_with_the_registered_key(
    database: DatabaseUnderTest, tmp_path: Path
) -> None:
    key_dir = tmp_path / "keys"
    for lab in make_lab(database, key_dir=key_dir):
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
        with lab.database.transaction(write=False) as db:
            pdf, xml, issued_at = db.execute(
                select(Certificate.pdf, Certificate.dcc_xml, Certificate.issued_at).where(
                    Certificate.number == number
                )
            ).one()

        checked = run(["pdfsig"], write(tmp_path, f"{number}.pdf", pdf))
        assert "Signature is Valid" in checked.stdout, checked.stdout
        assert "Total document signed" in checked.stdout
        verified = run(
            ["xmlsec1", "--verify", "--enabled-key-data", "x509", "--insecure"],
            write(tmp_path, f"{number}.xml", xml),
        )
        assert verified.returncode == 0, verified.stderr
        with lab.database.transaction(write=False) as db:
            for check in (
                verify_pdf(db, pdf, issued_at=issued_at),
                verify_dcc(db, xml, issued_at=issued_at),
            ):
                assert check.valid, check.problems
                assert check.key_id == key_id and check.current_at_issue is True
