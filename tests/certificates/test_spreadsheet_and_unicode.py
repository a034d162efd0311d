"""What a certificate carries from outside: any legal unicode is issued as written, and a
serial that a spreadsheet would run as a formula reaches the CSV as text — on SQLite and
PostgreSQL."""

from __future__ import annotations

import csv
import io

from tests.api.conftest import Lab
from tests.certificates.conftest import approve, customer, submitted_session


def test_a_certificate_is_issued_with_any_legal_unicode(lab: Lab) -> None:
    owner = customer(lab, "Société Photogrammétrique 東京 — فهرس")
    serial = "RC8-Ø1001-東"
    camera = lab.camera(
        serial=serial, make="Wild Heerbrugg ÅÖ", customer_id=owner["id"], notes="tab\there ✓"
    )
    certificate = approve(lab, submitted_session(lab, camera=camera)["id"])
    number = certificate["number"]
    xml = lab.get(f"/api/v1/certificates/{number}/xml")
    assert xml.status_code == 200
    assert serial.encode() in xml.content
    assert lab.get(f"/api/v1/certificates/{number}/pdf").status_code == 200
    rows = list(csv.DictReader(io.StringIO(lab.get(f"/api/v1/certificates/{number}/csv").text)))
    assert {r["camera_serial"] for r in rows} == {serial}


def test_a_formula_serial_reaches_the_csv_as_text_and_numbers_stay_numbers(lab: Lab) -> None:
    camera = lab.camera(serial="=1+1", customer_id=customer(lab)["id"])
    number = approve(lab, submitted_session(lab, camera=camera)["id"])["number"]
    text = lab.get(f"/api/v1/certificates/{number}/csv").text
    rows = list(csv.DictReader(io.StringIO(text)))
    assert {r["camera_serial"] for r in rows} == {"'=1+1"}
    # The microscope's serial M-=1+1 (named after the camera) is no formula: it starts M.
    assert "=1+1" not in text.replace("'=1+1", "").replace("M-=1+1", "")
    # The control set's ϑ is negative and stays a plain number.
    assert rows[1]["theta_arcsec"] == "-1.0"
    results = [r for r in rows if r["row"] != "instrument"]
    assert all(float(r["theta_rad"]) == float(r["theta_rad"]) for r in results)
