"""The laboratory's settings through the API, and the issuing gate they open: on SQLite
and PostgreSQL."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from app.auth.roles import Role
from app.laboratory.service import is_loopback_url
from tests.api.conftest import Lab
from tests.certificates.conftest import approval, approve, pdf_text, submitted_session
from tests.laboratory.conftest import COMPLETE, png

API = "/api/v1/laboratory"


def put(lab: Lab, body: dict[str, Any], role: Role = Role.ADMIN) -> Any:
    return lab.client.put(API, json=body, headers=lab.auth(role))


def audit(lab: Lab, entity_type: str) -> list[dict[str, Any]]:
    response = lab.get("/api/v1/audit-events", params={"entity_type": entity_type})
    assert response.status_code == 200, response.text
    return list(response.json()["items"])


def test_unset_laboratory_refuses_approval_and_writes_nothing(unset_lab: Lab) -> None:
    lab = unset_lab
    shown = lab.get(API).json()
    assert shown["missing_for_issuing"] == ["name", "address", "public_base_url"]
    assert shown["sources"]["name"] == "unset"
    session = submitted_session(lab)
    events_before = len(audit(lab, "calibration_session"))

    refused = lab.post(
        f"/api/v1/sessions/{session['id']}/approve",
        approval(lab, session["id"]),
        role=Role.REVIEWER,
    )

    assert refused.status_code == 409, refused.text
    assert refused.headers["content-type"].startswith("application/problem+json")
    problem = refused.json()
    assert problem["missing"] == ["name", "address", "public_base_url"]
    assert problem["type"].endswith("/laboratory-incomplete")
    assert "Laboratory page" in problem["detail"]
    assert lab.get(f"/api/v1/sessions/{session['id']}").json()["status"] == "submitted"
    assert lab.get("/api/v1/certificates").json()["items"] == []
    assert lab.get(f"/api/v1/sessions/{session['id']}/reviews").json() == []
    assert len(audit(lab, "calibration_session")) == events_before


def test_a_set_laboratory_is_named_on_the_certificate(unset_lab: Lab, tmp_path: Path) -> None:
    lab = unset_lab
    saved = put(lab, COMPLETE)
    assert saved.status_code == 200, saved.text
    assert saved.json()["missing_for_issuing"] == []
    assert saved.json()["sources"]["name"] == "laboratory"
    session = submitted_session(lab)

    certificate = approve(lab, session["id"])

    number = certificate["number"]
    verify_link = certificate["links"]["verify"]
    assert verify_link.startswith(f"{COMPLETE['public_base_url']}/verify/{number}?code=")
    code = verify_link.split("?code=", 1)[1]
    pdf = lab.get(f"/api/v1/certificates/{number}/pdf")
    text = pdf_text(pdf.content, tmp_path)
    assert COMPLETE["name"] in text
    assert "Messweg 4" in text
    assert "Accredited: DAkkS D-K-12345-01-00" in text
    verified = lab.client.get(f"/api/v1/verify/{number}", params={"code": code}).json()
    assert verified["laboratory"] == COMPLETE["name"]
    xml = lab.get(f"/api/v1/certificates/{number}/xml").text
    assert "<dcc:countryCodeISO3166_1>DE</dcc:countryCodeISO3166_1>" in xml


def test_every_change_is_audited_with_before_and_after(unset_lab: Lab) -> None:
    lab = unset_lab
    assert put(lab, COMPLETE).status_code == 200
    assert put(lab, {**COMPLETE, "name": "Renamed laboratory"}).status_code == 200
    assert put(lab, {**COMPLETE, "name": "Renamed laboratory"}).status_code == 200  # no change

    events = audit(lab, "laboratory")

    assert [e["action"] for e in events] == ["update", "create"]  # newest first
    update, create = events
    assert create["after"]["name"] == COMPLETE["name"]
    assert update["before"] == {"name": COMPLETE["name"]}
    assert update["after"] == {"name": "Renamed laboratory"}
    assert update["actor_user_id"] == lab.user_ids[Role.ADMIN]


def test_environment_defaults_stand_until_the_page_sets_a_field(lab: Lab) -> None:
    shown = lab.get(API).json()
    assert shown["name"] == "Test calibration laboratory"
    assert shown["sources"]["name"] == "environment"
    assert shown["missing_for_issuing"] == []
    saved = put(lab, {"name": "Own name"}).json()
    assert saved["name"] == "Own name"
    assert saved["sources"] == {
        "name": "laboratory",
        "address": "environment",
        "country": "environment",
        "public_base_url": "environment",
        "accreditation_body": "unset",
        "accreditation_number": "unset",
    }


def test_a_loopback_public_url_is_refused_for_issuing_unless_confirmed(unset_lab: Lab) -> None:
    lab = unset_lab
    loopback = {**COMPLETE, "public_base_url": "http://127.0.0.1:8000"}
    assert put(lab, loopback).json()["missing_for_issuing"] == ["loopback_confirmed"]
    session = submitted_session(lab)

    refused = lab.post(
        f"/api/v1/sessions/{session['id']}/approve",
        approval(lab, session["id"]),
        role=Role.REVIEWER,
    )

    assert refused.status_code == 409, refused.text
    assert refused.json()["missing"] == ["loopback_confirmed"]
    assert "loopback" in refused.json()["detail"]
    confirmed = put(lab, {**loopback, "loopback_confirmed": True}).json()
    assert confirmed["missing_for_issuing"] == []
    certificate = approve(lab, session["id"])
    assert certificate["links"]["verify"].startswith("http://127.0.0.1:8000/verify/")


@pytest.mark.parametrize(
    ("url", "loopback"),
    [
        ("http://127.0.0.1:8000", True),
        ("http://127.8.9.10", True),
        ("http://[::1]:8000/", True),
        ("http://localhost:8000", True),
        ("http://LocalHost.", True),
        ("http://app.localhost", True),
        ("https://cal.example.org", False),
        ("http://10.0.0.5:8000", False),
        ("http://128.0.0.1", False),
    ],
)
def test_loopback_addresses(url: str, loopback: bool) -> None:
    assert is_loopback_url(url) is loopback


def test_amendment_is_refused_while_the_laboratory_is_incomplete(unset_lab: Lab) -> None:
    lab = unset_lab
    put(lab, COMPLETE)
    certificate = approve(lab, submitted_session(lab)["id"])
    put(lab, {**COMPLETE, "address": None})

    refused = lab.post(
        f"/api/v1/certificates/{certificate['number']}/amend",
        {"reason": "Customer's address corrected"},
        role=Role.REVIEWER,
    )

    assert refused.status_code == 409, refused.text
    assert refused.json()["missing"] == ["address"]
    current = lab.get(f"/api/v1/certificates/{certificate['number']}").json()
    assert current["status"] == "valid"


@pytest.mark.parametrize(
    ("field", "value", "rule"),
    [
        ("country", "Deutschland", "string_pattern_mismatch"),
        ("public_base_url", "ftp://files.example.org", "value_error"),
        ("public_base_url", "https://cal.example.org/?x=1", "value_error"),
        ("name", "x" * 201, "string_too_long"),
        ("colour", "blue", "extra_forbidden"),
    ],
)
def test_bad_settings_are_refused_naming_the_field(
    sqlite_lab: Lab, field: str, value: str, rule: str
) -> None:
    refused = put(sqlite_lab, {**COMPLETE, field: value})
    assert refused.status_code == 422, refused.text
    errors = refused.json()["errors"]
    assert [(e["field"], e["rule"]) for e in errors] == [(field, rule)]
    assert audit(sqlite_lab, "laboratory") == []


def test_access(lab: Lab) -> None:
    assert lab.client.get(API).status_code == 401
    assert lab.client.put(API, json=COMPLETE).status_code == 401
    assert lab.get(API, role=Role.VIEWER).status_code == 200
    for role in (Role.VIEWER, Role.TECHNICIAN, Role.REVIEWER):
        assert put(lab, COMPLETE, role=role).status_code == 403
    assert put(lab, COMPLETE, role=Role.ADMIN).status_code == 200


def test_the_logo_through_the_api(lab: Lab, tmp_path: Path) -> None:
    logo = png(30, 10)
    admin = {**lab.auth(Role.ADMIN), "Content-Type": "image/png"}
    assert lab.client.get(f"{API}/logo").status_code == 401
    assert (
        lab.client.put(f"{API}/logo", content=logo, headers=lab.auth(Role.TECHNICIAN)).status_code
        == 403
    )
    assert lab.get(f"{API}/logo").status_code == 404

    saved = lab.client.put(f"{API}/logo", content=logo, headers=admin)

    assert saved.status_code == 200, saved.text
    assert saved.json()["has_logo"] is True
    shown = lab.get(f"{API}/logo")
    assert shown.content == logo
    assert shown.headers["content-type"] == "image/png"
    assert "sandbox" in shown.headers["content-security-policy"]
    [event] = audit(lab, "laboratory")
    assert event["after"]["logo_media_type"] == "image/png"
    assert len(event["after"]["logo_sha256"]) == 64
    assert (
        lab.client.delete(f"{API}/logo", headers=lab.auth(Role.ADMIN)).json()["has_logo"] is False
    )
    assert lab.get(f"{API}/logo").status_code == 404


@pytest.mark.parametrize(
    ("body", "rule"),
    [
        (b"", "empty"),
        (b"GIF89a....", "image_type"),
        (b'<svg xmlns="http://www.w3.org/2000/svg"><script>x()</script></svg>', "unsafe_svg"),
        (b"\x89PNG\r\n\x1a\n" + b"\0" * (256 * 1024), "max_size"),
    ],
)
def test_a_bad_logo_is_refused_by_the_api(sqlite_lab: Lab, body: bytes, rule: str) -> None:
    refused = sqlite_lab.client.put(
        f"{API}/logo", content=body, headers=sqlite_lab.auth(Role.ADMIN)
    )
    assert refused.status_code == 422, refused.text
    assert [e["rule"] for e in refused.json()["errors"]] == [rule]
    assert sqlite_lab.get(API).json()["has_logo"] is False
