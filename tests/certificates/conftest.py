"""The real app on a real database (the API tests' `lab`), with helpers that take a session
through submission and review, and one that stores a certificate as camcal stored them
before it signed."""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

import xmlschema

from app.auth.principal import Principal
from app.auth.roles import Role
from app.certificates import numbering
from app.certificates.content.assembly import LabIdentity, build_content, instruments_used
from app.certificates.formats.dcc.elements import DS_NS, SI_NS
from app.certificates.formats.dcc.validation import DCC_XSD, DS_XSD, DSI_XSD
from app.certificates.formats.rendering import render_forms
from app.certificates.independence import require_independent
from app.certificates.service.issuing import store_forms
from app.db import utcnow
from app.sessions.queries.records import get_session
from tests.api.conftest import PAPER_CONTROL, PAPER_MEASURING, Lab, lab, sqlite_lab

__all__ = ["lab", "sqlite_lab"]


def customer(lab: Lab, name: str = "Mapping Co.") -> dict[str, Any]:
    response = lab.post(
        "/api/v1/customers",
        {"name": name, "address": "5 Photo Lane, Reston", "contact_email": "ops@mapping.test"},
    )
    assert response.status_code == 201, response.text
    return dict(response.json())


def camera_with_customer(lab: Lab, serial: str = "RC8-1001") -> dict[str, Any]:
    return lab.camera(serial=serial, customer_id=customer(lab, f"Customer of {serial}")["id"])


def submitted_session(
    lab: Lab, *, role: Role = Role.TECHNICIAN, camera: dict[str, Any] | None = None, **fields: Any
) -> dict[str, Any]:
    """A session of the paper's two sets, performed and submitted by ``role``; on a new
    camera (RC8-1001, RC8-1002, …) unless one is given."""
    if camera is None:
        known = len(lab.get("/api/v1/cameras", params={"limit": 200}).json()["items"])
        camera = camera_with_customer(lab, f"RC8-{1001 + known}")
    body = {
        "camera_id": camera["id"],
        "method": "superposition",
        "instrument_id": lab.microscope(serial=f"M-{camera['serial']}")["id"],
        "specification_id": lab.specification_id(),
        "negative_plate_id": "NEG-1",
        "positive_plate_id": "POS-1",
        "temperature_c": 20.5,
        "humidity_pct": 45.0,
        **fields,
    }
    created = lab.post("/api/v1/sessions", body, role=role)
    assert created.status_code == 201, created.text
    sid = created.json()["id"]
    for reading_set in (PAPER_CONTROL, PAPER_MEASURING):
        added = lab.post(f"/api/v1/sessions/{sid}/reading-sets", reading_set, role=role)
        assert added.status_code == 201, added.text
    submitted = lab.post(f"/api/v1/sessions/{sid}/submit", {}, role=role)
    assert submitted.status_code == 200, submitted.text
    return dict(created.json())


def approval(lab: Lab, session_id: int, **fields: Any) -> dict[str, Any]:
    """The body of an approval of the session's current result, as its reviewer saw it."""
    current = lab.get(f"/api/v1/sessions/{session_id}/result")
    assert current.status_code == 200, current.text
    return {"result_id": current.json()["id"], **fields}


def approve(lab: Lab, session_id: int, role: Role = Role.REVIEWER) -> dict[str, Any]:
    response = lab.post(
        f"/api/v1/sessions/{session_id}/approve", approval(lab, session_id), role=role
    )
    assert response.status_code == 201, response.text
    return dict(response.json())


def _reviewer(lab: Lab) -> Principal:
    return Principal(
        lab.user_ids[Role.REVIEWER], "reviewer@lab.test", "Reviewer Person", Role.REVIEWER, "cli"
    )


def issue_as_before_signing(lab: Lab, session_id: int) -> str:
    """A certificate as camcal stored them before it signed: its forms rendered without a
    signature and stored as they are (what a database from then holds)."""
    reviewer = _reviewer(lab)
    settings = lab.client.app.state.settings  # type: ignore[attr-defined]
    identity = LabIdentity(
        settings.lab_name, settings.lab_address, settings.public_base_url, settings.lab_country
    )
    with lab.database.transaction() as db:
        session = get_session(db, session_id, for_update=True)
        result = require_independent(db, reviewer, session)
        issued_at = utcnow()
        number = numbering.base_number(issued_at.year, numbering.next_sequence(db, issued_at.year))
        content = build_content(
            db,
            session=session,
            result=result,
            authorizer=reviewer,
            lab=identity,
            number=number,
            base_number=number,
            revision=0,
            issued_at=issued_at,
            instruments=instruments_used(db, session),
            supersedes=None,
        )
        forms = render_forms(content)
        store_forms(db, reviewer, content, forms, session=session, result=result, supersedes=None)
    return number


def dcc_schema() -> xmlschema.XMLSchema:
    """The official schemas as shipped, loaded the way the README of shared/ prescribes."""
    return xmlschema.XMLSchema(
        str(DCC_XSD), locations=[(SI_NS, str(DSI_XSD)), (DS_NS, str(DS_XSD))], allow="local"
    )


def pdf_text(pdf: bytes, tmp_path: Path) -> str:
    path = tmp_path / "certificate.pdf"
    path.write_bytes(pdf)
    done = subprocess.run(
        ["pdftotext", "-layout", str(path), "-"], check=True, capture_output=True, text=True
    )
    return done.stdout
