"""Certificates through the REST API, on SQLite and PostgreSQL: one user's session approved
by another yields three forms that agree with each other and with the stored result;
downloads are the stored bytes; amendments, revocation and public verification."""

from __future__ import annotations

import csv
import datetime as dt
import hashlib
import io
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

from pypdf import PdfReader

from app.auth.roles import Role
from app.certificates.formats.dcc.elements import DCC_NS, SI_NS
from tests.api.conftest import Lab
from tests.certificates.conftest import (
    approve,
    camera_with_customer,
    dcc_schema,
    pdf_text,
    submitted_session,
)

NS = {"dcc": DCC_NS, "si": SI_NS}


def _form(lab: Lab, number: str, form: str) -> bytes:
    response = lab.get(f"/api/v1/certificates/{number}/{form}")
    assert response.status_code == 200, response.text
    return bytes(response.content)


def test_three_forms_agree_with_each_other_and_with_the_stored_result(
    lab: Lab, tmp_path: Path
) -> None:
    session = submitted_session(lab, role=Role.TECHNICIAN)
    stored = lab.get(f"/api/v1/sessions/{session['id']}/result").json()
    certificate = approve(lab, session["id"], role=Role.REVIEWER)
    number = certificate["number"]
    year = dt.datetime.now(dt.UTC).year
    assert number == f"CAMCAL-{year}-0001"
    assert certificate["status"] == "valid"
    assert certificate["result_id"] == stored["id"]
    assert certificate["theta_rad"] == stored["theta_rad"]

    pdf, csv_bytes, xml = (_form(lab, number, f) for f in ("pdf", "csv", "xml"))
    assert hashlib.sha256(pdf).hexdigest() == certificate["pdf_sha256"]
    assert hashlib.sha256(csv_bytes).hexdigest() == certificate["csv_sha256"]
    assert hashlib.sha256(xml).hexdigest() == certificate["dcc_sha256"]

    # The PDF, read back: number, result, verdict and the two people.
    text = " ".join(pdf_text(pdf, tmp_path).split())
    for expected in (
        number,
        "ϑ = +6.2″, U = 4.1″ (k = 2)",
        "89° 59′ 53.8″",
        "Verdict: Pass — the item conforms to the specification",
        "Calibration performed by Technician Person",
        "Certificate authorized by Reviewer Person",
        "RC8-1001",
        "CAL-M1-2026",
    ):
        assert expected in text, expected
    assert PdfReader(io.BytesIO(pdf)).attachments[f"{number}.xml"] == [xml]

    # The CSV and the DCC carry the stored numbers exactly.
    rows = list(csv.DictReader(io.StringIO(csv_bytes.decode())))
    assert float(rows[0]["theta_rad"]) == stored["theta_rad"]
    assert rows[0]["theta_arcsec"] == f"{stored['detail']['theta_arcsec']:.1f}" == "6.2"
    assert rows[0]["verdict"] == stored["verdict"] == "pass"
    assert [float(r["theta_rad"]) for r in rows[1:] if r["row"] != "instrument"] == [
        s["theta_rad"] for s in stored["detail"]["controls"] + stored["detail"]["sets"]
    ]
    (microscope,) = [r for r in rows if r["row"] == "instrument"]
    assert microscope["instrument_constant"].startswith("k = 0.0454 mm per division")
    dcc_schema().validate(xml.decode())
    root = ET.fromstring(xml)
    radian = root.find(".//dcc:result[@id='theta']//si:real[si:unit='\\radian']", NS)
    assert radian is not None
    assert float(radian.findtext("si:value", "", NS)) == stored["theta_rad"]
    expanded = float(radian.findtext("si:expandedUnc/si:uncertainty", "", NS))
    assert expanded == stored["expanded_uncertainty_rad"]
    assert root.findtext(".//dcc:uniqueIdentifier", namespaces=NS) == number
    names = [n.text for n in root.iterfind(".//dcc:respPerson/dcc:person/dcc:name/dcc:content", NS)]
    assert names == ["Technician Person", "Reviewer Person"]


def test_every_download_is_the_stored_bytes(lab: Lab) -> None:
    number = approve(lab, submitted_session(lab)["id"])["number"]
    first = lab.get(f"/api/v1/certificates/{number}/pdf")
    second = lab.get(f"/api/v1/certificates/{number}/pdf")
    assert first.content == second.content
    assert first.headers["content-type"] == "application/pdf"
    assert first.headers["etag"] == f'"{hashlib.sha256(first.content).hexdigest()}"'
    assert "attachment" in first.headers["content-disposition"]
    unchanged = lab.client.get(
        f"/api/v1/certificates/{number}/pdf",
        headers={**lab.auth(Role.VIEWER), "If-None-Match": first.headers["etag"]},
    )
    assert unchanged.status_code == 304
    assert lab.client.get(f"/api/v1/certificates/{number}/pdf").status_code == 401
    assert lab.get("/api/v1/certificates/CAMCAL-1999-0001/pdf").status_code == 404


def test_an_amendment_supersedes_and_the_old_revision_stays_retrievable(lab: Lab) -> None:
    sid = submitted_session(lab)["id"]
    original = approve(lab, sid)
    number = original["number"]
    old_pdf = _form(lab, number, "pdf")

    reason = {"reason": "Customer address corrected."}
    amended = lab.post(f"/api/v1/certificates/{number}/amend", reason, role=Role.REVIEWER)
    assert amended.status_code == 201, amended.text
    new = amended.json()
    assert new["number"] == f"{number}-R1"
    assert new["revision"] == 1
    assert new["supersedes"] == number
    assert new["amendment_reason"] == "Customer address corrected."

    old = lab.get(f"/api/v1/certificates/{number}").json()
    assert old["status"] == "superseded"
    assert old["superseded_by"] == new["number"]
    assert old["status_reason"] == "Customer address corrected."
    assert _form(lab, number, "pdf") == old_pdf, "the superseded PDF is unchanged"

    xml = ET.fromstring(_form(lab, new["number"], "xml"))
    previous = xml.find(".//dcc:coreData/dcc:previousReport", NS)
    assert previous is not None
    assert previous.findtext("dcc:referralID", namespaces=NS) == number
    assert previous.findtext("dcc:value", namespaces=NS) == original["pdf_sha256"]

    again = lab.post(f"/api/v1/certificates/{number}/amend", reason, role=Role.REVIEWER)
    assert again.status_code == 409
    second = lab.post(f"/api/v1/certificates/{new['number']}/amend", reason, role=Role.REVIEWER)
    assert second.json()["number"] == f"{number}-R2"
    # The performer cannot authorize an amendment either.
    third = lab.post(f"/api/v1/certificates/{number}-R2/amend", reason, role=Role.TECHNICIAN)
    assert third.status_code == 403


def test_revocation(lab: Lab) -> None:
    number = approve(lab, submitted_session(lab)["id"])["number"]
    assert (
        lab.post(f"/api/v1/certificates/{number}/revoke", {"reason": "not mine"}).status_code == 403
    )
    revoked = lab.post(
        f"/api/v1/certificates/{number}/revoke",
        {"reason": "Wrong camera body measured."},
        role=Role.REVIEWER,
    )
    assert revoked.status_code == 200, revoked.text
    assert revoked.json()["status"] == "revoked"
    again = lab.post(
        f"/api/v1/certificates/{number}/revoke", {"reason": "twice"}, role=Role.REVIEWER
    )
    assert again.status_code == 409
    amend = lab.post(
        f"/api/v1/certificates/{number}/amend", {"reason": "too late"}, role=Role.REVIEWER
    )
    assert amend.status_code == 409
    assert lab.get(f"/api/v1/certificates/{number}/pdf").status_code == 200


def _pdf_text(lab: Lab, number: str) -> str:
    pdf = lab.get(f"/api/v1/certificates/{number}/pdf").content
    done = subprocess.run(
        ["pdftotext", "-layout", "-", "-"], input=pdf, check=True, capture_output=True
    )
    return done.stdout.decode()


def test_public_verification_checks_a_file_against_the_stored_hash(lab: Lab) -> None:
    certificate = approve(lab, submitted_session(lab)["id"])
    number = certificate["number"]
    pdf = _form(lab, number, "pdf")

    # The number alone (numbers are sequential): whether it exists and its status only.
    public = lab.client.get(f"/api/v1/verify/{number}")
    assert public.status_code == 200
    body = public.json()
    assert body["found"] and body["status"] == "valid" and body["details_shown"] is False
    assert body["pdf_sha256"] is None and body["item"] is None and body["laboratory"] is None
    guessed = lab.client.get(f"/api/v1/verify/{number}", params={"code": "ABCDEFGHJKMN"}).json()
    assert guessed["details_shown"] is False and guessed["item"] is None

    # The code printed on the certificate (and in its QR link) shows what it certifies.
    verify_link = lab.get(f"/api/v1/certificates/{number}").json()["links"]["verify"]
    code = verify_link.split("?code=", 1)[1]
    assert code in _pdf_text(lab, number), "the code is printed on the certificate"
    holder = lab.client.get(f"/api/v1/verify/{number}", params={"code": code.lower()}).json()
    assert holder["details_shown"] is True
    assert holder["pdf_sha256"] == certificate["pdf_sha256"]
    assert "theta" not in str(holder) and "Customer" not in str(holder)

    matched = lab.client.post(
        f"/api/v1/verify/{number}", files={"file": ("c.pdf", pdf, "application/pdf")}
    ).json()
    assert matched["matches"] is True and matched["matched_form"] == "pdf"

    changed = bytearray(pdf)
    changed[len(changed) // 2] ^= 0x01
    forged = lab.client.post(
        f"/api/v1/verify/{number}", files={"file": ("c.pdf", bytes(changed), "application/pdf")}
    ).json()
    assert forged["matches"] is False
    assert forged["checked_sha256"] == hashlib.sha256(changed).hexdigest()

    xml = _form(lab, number, "xml")
    by_digest = lab.client.get(
        f"/api/v1/verify/{number}", params={"sha256": hashlib.sha256(xml).hexdigest()}
    ).json()
    assert by_digest["matches"] is True and by_digest["matched_form"] == "xml"
    assert lab.client.get(f"/api/v1/verify/{number}", params={"sha256": "zz"}).status_code == 422

    unknown = lab.client.get("/api/v1/verify/CAMCAL-1999-0001").json()
    assert unknown == {**unknown, "found": False, "status": None}

    lab.post(f"/api/v1/certificates/{number}/amend", {"reason": "typo"}, role=Role.REVIEWER)
    superseded = lab.client.get(f"/api/v1/verify/{number}", params={"code": code}).json()
    assert superseded["status"] == "superseded"
    assert superseded["superseded_by"] == f"{number}-R1"
    lab.post(f"/api/v1/certificates/{number}-R1/revoke", {"reason": "void"}, role=Role.REVIEWER)
    anyone = lab.client.get(f"/api/v1/verify/{number}-R1").json()
    assert anyone["status"] == "revoked" and anyone["status_reason"] is None, "no reasons"
    new_link = lab.get(f"/api/v1/certificates/{number}-R1").json()["links"]["verify"]
    new_code = new_link.split("?code=", 1)[1]
    revoked = lab.client.get(f"/api/v1/verify/{number}-R1", params={"code": new_code}).json()
    assert (revoked["status"], revoked["status_reason"]) == ("revoked", "void")


def test_list_by_camera_serial_and_date_range(lab: Lab) -> None:
    first = approve(lab, submitted_session(lab, camera=camera_with_customer(lab, "A-1"))["id"])
    second = approve(lab, submitted_session(lab, camera=camera_with_customer(lab, "B-2"))["id"])
    assert first["number"].endswith("-0001") and second["number"].endswith("-0002")
    today = dt.datetime.now(dt.UTC).date()

    by_serial = lab.get("/api/v1/certificates", params={"camera_serial": "B-2"}).json()
    assert [c["number"] for c in by_serial["items"]] == [second["number"]]
    in_range = lab.get(
        "/api/v1/certificates",
        params={"issued_from": today.isoformat(), "issued_to": today.isoformat()},
    ).json()
    assert [c["number"] for c in in_range["items"]] == [second["number"], first["number"]]
    before = lab.get(
        "/api/v1/certificates", params={"issued_to": (today - dt.timedelta(days=1)).isoformat()}
    ).json()
    assert before["items"] == []
    paged = lab.get("/api/v1/certificates", params={"limit": 1}).json()
    assert len(paged["items"]) == 1 and paged["next_offset"] == 1
    by_session = lab.get("/api/v1/certificates", params={"session_id": first["session_id"]})
    assert [c["number"] for c in by_session.json()["items"]] == [first["number"]]
