"""Issuing signs, on SQLite and PostgreSQL: an approved session's certificate comes out with
the lab's signature on its DCC and on its PDF (checked with the customer's own commands),
no key means no issuing (409, nothing written), certificates stored before signing keep
their bytes while their amendments are signed, and the verify routes check signatures."""

from __future__ import annotations

import hashlib
import io
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from pypdf import PdfReader
from sqlalchemy import func, select

from app.auth.roles import Role
from app.certificates.models import Certificate, CertificateCounter, SessionReview
from app.signing.queries import list_keys
from app.signing.service import retire_key
from app.signing.verification import Failure, verify_dcc, verify_pdf
from tests.api.conftest import Lab, make_lab
from tests.certificates.conftest import (
    approval,
    approve,
    dcc_schema,
    issue_as_before_signing,
    submitted_session,
)
from tests.conftest import ISSUING_KEY_NAME, DatabaseUnderTest, IssuingKey
from tests.signing.forms import one_byte_changed, run, write

PDFSIG = ["pdfsig"]
XMLSEC_VERIFY = ["xmlsec1", "--verify", "--enabled-key-data", "x509", "--insecure"]


def _form(lab: Lab, number: str, form: str) -> bytes:
    response = lab.get(f"/api/v1/certificates/{number}/{form}")
    assert response.status_code == 200, response.text
    return bytes(response.content)


def _pdf_is_signed(pdf: bytes, tmp_path: Path, name: str) -> str:
    done = run(PDFSIG, write(tmp_path, name, pdf))
    assert "Signature is Valid" in done.stdout, done.stdout + done.stderr
    assert "Total document signed" in done.stdout, done.stdout
    return done.stdout


def _dcc_is_signed(xml: bytes, tmp_path: Path, name: str) -> None:
    done = run(XMLSEC_VERIFY, write(tmp_path, name, xml))
    assert done.returncode == 0, done.stderr


def test_an_issued_certificate_is_signed_by_the_lab_in_both_forms(lab: Lab, tmp_path: Path) -> None:
    number = approve(lab, submitted_session(lab)["id"])["number"]
    pdf, xml = _form(lab, number, "pdf"), _form(lab, number, "xml")
    listed = lab.get(f"/api/v1/certificates/{number}").json()
    assert listed["pdf_sha256"] == hashlib.sha256(pdf).hexdigest()
    assert listed["dcc_sha256"] == hashlib.sha256(xml).hexdigest()

    _pdf_is_signed(pdf, tmp_path, f"{number}.pdf")
    _dcc_is_signed(xml, tmp_path, f"{number}.xml")
    dcc_schema().validate(io.BytesIO(xml))
    # The PDF carries the signed DCC, byte for byte, and is still PDF/A-3b.
    reader = PdfReader(io.BytesIO(pdf))
    assert reader.attachments[f"{number}.xml"] == [xml]
    assert reader.pdf_header == "%PDF-1.7"
    xmp = reader.trailer["/Root"]["/Metadata"].get_object().get_data()
    assert re.search(rb"pdfaid:part(>|=\")3", xmp), xmp
    assert re.search(rb"pdfaid:conformance(>|=\")B", xmp), xmp
    assert [i["/S"] for i in reader.trailer["/Root"]["/OutputIntents"]] == ["/GTS_PDFA1"]
    # The visible field sits where the layout marks it: on the authorisation block.
    widgets = [
        a.get_object()
        for page in reader.pages
        for a in page.get("/Annots") or []
        if a.get_object().get("/FT") == "/Sig"
    ]
    assert len(widgets) == 1
    assert widgets[0]["/V"].get_object()["/Reason"] == (
        f"Certificate {number} reviewed and approved for issue by Reviewer Person (reviewer)"
    )

    with lab.database.transaction(write=False) as db:
        key = next(k for k in list_keys(db) if k.name == ISSUING_KEY_NAME)
        issued_at = db.scalar(select(Certificate.issued_at).where(Certificate.number == number))
        for check in (
            verify_pdf(db, pdf, issued_at=issued_at),
            verify_dcc(db, xml, issued_at=issued_at),
        ):
            assert check.valid, check.problems
            assert check.key_id == key.id and check.current_at_issue is True

    changed = one_byte_changed(pdf, len(pdf) // 3)
    done = run(PDFSIG, write(tmp_path, "changed.pdf", changed))
    assert "Signature is Valid" not in done.stdout


@pytest.fixture
def keyless_lab(database: DatabaseUnderTest, tmp_path: Path) -> Iterator[Lab]:
    """The app with an empty key directory and no key registered."""
    yield from make_lab(database, key_dir=tmp_path / "keys")


def _counts(lab: Lab) -> tuple[int, int, int]:
    with lab.database.transaction(write=False) as db:
        return (
            db.scalar(select(func.count()).select_from(Certificate)) or 0,
            db.scalar(select(func.count()).select_from(CertificateCounter)) or 0,
            db.scalar(select(func.count()).select_from(SessionReview)) or 0,
        )


def _refused(response: Any, expected: str) -> None:
    assert response.status_code == 409, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    problem = response.json()
    assert problem["type"].endswith("/no-signing-key"), problem
    assert expected in problem["detail"], problem["detail"]


def test_without_a_key_an_approval_is_refused_and_nothing_is_written(keyless_lab: Lab) -> None:
    lab = keyless_lab
    session = submitted_session(lab)
    response = lab.post(
        f"/api/v1/sessions/{session['id']}/approve",
        approval(lab, session["id"]),
        role=Role.REVIEWER,
    )
    _refused(response, "camcal keys create --name NAME")
    # No certificate, no number drawn, no review: the session waits as it did.
    assert _counts(lab) == (0, 0, 0)
    assert lab.get(f"/api/v1/sessions/{session['id']}").json()["status"] == "submitted"


def test_a_registered_key_without_its_file_refuses_naming_the_file(
    database: DatabaseUnderTest, issuing_key: IssuingKey, tmp_path: Path
) -> None:
    issuing_key.register(database.url)
    for lab in make_lab(database, key_dir=tmp_path / "keys"):
        session = submitted_session(lab)
        response = lab.post(
            f"/api/v1/sessions/{session['id']}/approve",
            approval(lab, session["id"]),
            role=Role.REVIEWER,
        )
        _refused(response, "does not exist")
        assert _counts(lab) == (0, 0, 0)


def test_a_retired_key_signs_nothing(lab: Lab) -> None:
    with lab.database.transaction() as db:
        key = next(k for k in list_keys(db) if k.name == ISSUING_KEY_NAME)
        retire_key(db, None, key.id, "compromised in a test")
    session = submitted_session(lab)
    response = lab.post(
        f"/api/v1/sessions/{session['id']}/approve",
        approval(lab, session["id"]),
        role=Role.REVIEWER,
    )
    _refused(response, "retired")
    assert _counts(lab) == (0, 0, 0)


def test_without_a_key_an_amendment_is_refused_and_the_original_stands(
    keyless_lab: Lab,
) -> None:
    lab = keyless_lab
    number = issue_as_before_signing(lab, submitted_session(lab)["id"])
    before = _counts(lab)
    response = lab.post(
        f"/api/v1/certificates/{number}/amend", {"reason": "Customer renamed"}, role=Role.REVIEWER
    )
    _refused(response, "camcal keys create")
    assert _counts(lab) == before
    assert lab.get(f"/api/v1/certificates/{number}").json()["status"] == "valid"


def test_a_certificate_stored_before_signing_keeps_its_bytes_and_its_amendment_is_signed(
    lab: Lab, tmp_path: Path
) -> None:
    number = issue_as_before_signing(lab, submitted_session(lab)["id"])
    forms = ("pdf", "csv", "xml")
    before = {form: _form(lab, number, form) for form in forms}
    with lab.database.transaction(write=False) as db:
        assert verify_pdf(db, before["pdf"]).failed(Failure.UNSIGNED)
        assert verify_dcc(db, before["xml"]).failed(Failure.UNSIGNED)
        stored = db.execute(
            select(Certificate.pdf, Certificate.csv, Certificate.dcc_xml).where(
                Certificate.number == number
            )
        ).one()

    amended = lab.post(
        f"/api/v1/certificates/{number}/amend",
        {"reason": "Customer address corrected"},
        role=Role.REVIEWER,
    )
    assert amended.status_code == 201, amended.text
    new = amended.json()["number"]

    after = {form: _form(lab, number, form) for form in forms}
    assert after == before
    with lab.database.transaction(write=False) as db:
        again = db.execute(
            select(Certificate.pdf, Certificate.csv, Certificate.dcc_xml).where(
                Certificate.number == number
            )
        ).one()
    assert tuple(bytes(v) for v in again) == tuple(bytes(v) for v in stored)
    old = lab.get(f"/api/v1/certificates/{number}").json()
    assert old["status"] == "superseded"
    assert old["pdf_sha256"] == hashlib.sha256(before["pdf"]).hexdigest()

    _pdf_is_signed(_form(lab, new, "pdf"), tmp_path, f"{new}.pdf")
    _dcc_is_signed(_form(lab, new, "xml"), tmp_path, f"{new}.xml")


def _upload(lab: Lab, number: str, name: str, data: bytes) -> dict[str, Any]:
    response = lab.client.post(f"/api/v1/verify/{number}", files={"file": (name, data)})
    assert response.status_code == 200, response.text
    return dict(response.json())


def test_the_verify_api_checks_the_signature_of_an_uploaded_pdf_or_dcc(lab: Lab) -> None:
    number = approve(lab, submitted_session(lab)["id"])["number"]
    pdf, xml, csv = (_form(lab, number, form) for form in ("pdf", "xml", "csv"))
    with lab.database.transaction(write=False) as db:
        key = next(k for k in list_keys(db) if k.name == ISSUING_KEY_NAME)

    for name, data, form in (("c.pdf", pdf, "pdf"), ("c.xml", xml, "dcc")):
        found = _upload(lab, number, name, data)
        assert found["matches"] is True
        signature = found["signature"]
        assert signature["form"] == form and signature["valid"] is True, signature
        assert signature["key_id"] == key.id and signature["key_name"] == ISSUING_KEY_NAME
        assert signature["current_at_issue"] is True
        assert signature["key_state_at_issue"] == "current"
        assert "CN=Test calibration laboratory signing key" in signature["signer"]
        assert signature["problems"] == []

    assert _upload(lab, number, "c.csv", csv)["signature"] is None
    assert lab.get(f"/api/v1/verify/{number}").json()["signature"] is None

    # A changed byte inside the DCC's signed content: the digest no longer matches.
    at = xml.index(f">{number}<".encode()) + 1
    tampered = _upload(lab, number, "c.xml", one_byte_changed(xml, at))
    assert tampered["matches"] is False
    assert tampered["signature"]["valid"] is False
    assert [p["failure"] for p in tampered["signature"]["problems"]] == ["digest"]
    # A changed byte in the PDF's signed bytes: named as such too.
    tampered = _upload(lab, number, "c.pdf", one_byte_changed(pdf, len(pdf) // 3))
    assert tampered["matches"] is False
    failures = [p["failure"] for p in tampered["signature"]["problems"]]
    assert "digest" in failures, tampered["signature"]
