"""Characters no record may hold are refused at the edge, by field, on every kind of input:
JSON bodies (nested too), form posts, path and query strings — never a 500."""

from __future__ import annotations

from typing import Any
from urllib.parse import quote

import pytest

from app.auth.roles import Role
from app.calculations.horizon_schemas import T4_REQUEST
from tests.api.conftest import Lab

# XML 1.0 forbids all of these; PostgreSQL refuses the first.
FORBIDDEN = ["\x00", "\x01", "\x08", "\x0b", "\x1b", "\x1f", "\ufffe", "\uffff"]
BIDI = ["\u202a", "\u202e", "\u2066", "\u2069"]


def _fields(response: Any) -> list[str]:
    return [e["field"] for e in response.json()["errors"]]


def _camera_body(**overrides: Any) -> dict[str, Any]:
    return {
        "make": "Wild",
        "model": "RC8",
        "serial": "RC8-1001",
        "lens_make": "Wild",
        "lens_model": "Aviogon",
        "lens_serial": "AV-77",
        "format_width_mm": 230.0,
        "format_height_mm": 230.0,
        "fiducial_layout": "side",
        "fiducial_distance_mm": 226.0,
        **overrides,
    }


@pytest.mark.parametrize("char", FORBIDDEN)
def test_a_forbidden_character_in_a_body_is_refused_by_field(lab: Lab, char: str) -> None:
    response = lab.post("/api/v1/cameras", _camera_body(lens_model=f"Avio{char}gon"))
    assert response.status_code == 422, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    assert _fields(response) == ["lens_model"]
    assert f"U+{ord(char):04X}" in response.json()["errors"][0]["message"]


def test_nested_strings_are_checked_too(lab: Lab) -> None:
    exposure = {**T4_REQUEST["exposures"][0], "id": "04\x0021"}
    body = {**T4_REQUEST, "exposures": [exposure]}
    response = lab.post("/api/v1/reductions/horizon", body, role=Role.VIEWER)
    assert response.status_code == 422, response.text
    assert _fields(response) == ["exposures[0].id"]


@pytest.mark.parametrize("char", BIDI)
def test_bidi_controls_are_refused_in_identifiers_only(lab: Lab, char: str) -> None:
    refused = lab.post("/api/v1/cameras", _camera_body(serial=f"RC8{char}-1001"))
    assert refused.status_code == 422, refused.text
    assert _fields(refused) == ["serial"]
    # Free text may hold them: right-to-left writing needs them.
    kept = lab.post("/api/v1/cameras", _camera_body(serial=f"RC8-{ord(char)}", make=f"W{char}ld"))
    assert kept.status_code == 201, kept.text
    session_fields = {"negative_plate_id": f"NEG{char}1"}
    camera = kept.json()
    response = lab.post(
        "/api/v1/sessions",
        {
            "camera_id": camera["id"],
            "method": "superposition",
            "instrument_id": lab.microscope(serial=f"M{ord(char)}")["id"],
            "specification_id": lab.specification_id(),
            **session_fields,
        },
    )
    assert response.status_code == 422, response.text
    assert _fields(response) == ["negative_plate_id"]


@pytest.mark.parametrize("char", ["\x00", "\x01", "\u202e"])
@pytest.mark.parametrize(
    ("method", "path", "anonymous"),
    [
        ("GET", "/api/v1/verify/{}", True),
        ("POST", "/api/v1/verify/{}", True),
        ("GET", "/verify/{}", True),
        ("GET", "/verify?number={}", True),
        ("GET", "/api/v1/certificates/{}", False),
        ("GET", "/api/v1/certificates/{}/csv", False),
        ("GET", "/api/v1/certificates?camera_serial={}", False),
        ("GET", "/certificates/{}", False),
        ("GET", "/certificates?camera_serial={}", False),
        ("GET", "/cameras?q={}", False),
        ("GET", "/sessions?camera={}", False),
        ("GET", "/login?next=/{}", True),
    ],
)
def test_paths_and_queries_are_refused_not_failed(
    lab: Lab, char: str, method: str, path: str, anonymous: bool
) -> None:
    if char == "\u202e" and "login" in path:
        pytest.skip("the next path is not an identifier")
    url = path.format(quote(f"CAL-{char}2026", safe=""))
    headers = {} if anonymous else lab.auth(Role.VIEWER)
    files = {"file": ("c.pdf", b"%PDF-1.7", "application/pdf")} if method == "POST" else None
    response = lab.client.request(method, url, headers=headers, files=files)
    assert response.status_code == 422, (url, response.status_code, response.text[:300])


def test_sign_in_with_nul_is_refused_not_failed(lab: Lab) -> None:
    page = lab.client.get("/login")
    csrf = page.cookies.get("camcal_login_csrf") or next(iter(page.cookies.values()), "")
    response = lab.client.post(
        "/login",
        data={"email": "technician\x00@lab.test", "password": "x", "csrf_token": csrf},
        headers={"Accept": "text/html"},
    )
    assert response.status_code == 422, response.text[:300]
    assert "text/html" in response.headers["content-type"]


def test_a_form_post_with_a_control_character_names_the_field(lab: Lab) -> None:
    response = lab.client.post(
        "/cameras",
        data={k: str(v) for k, v in _camera_body(serial="RC8\x01").items()},
        headers={**lab.auth(Role.TECHNICIAN), "Accept": "text/html"},
        follow_redirects=False,
    )
    assert response.status_code == 422, response.text[:300]
    assert "serial" in response.text and "U+0001" in response.text
    assert lab.get("/api/v1/cameras").json()["items"] == []
