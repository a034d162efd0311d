"""The OpenAPI document tells the truth: it validates, declares how to authenticate and
where Idempotency-Key is honoured, lists the public operations, and each operation's
error responses are the ones it can give. On both databases where the app answers."""

from __future__ import annotations

import re
from typing import Any

from openapi_spec_validator import validate

from app.auth.roles import Role
from app.openapi import BEARER, COOKIE
from tests.api.conftest import PAPER_MEASURING, Lab


def _spec(lab: Lab) -> dict[str, Any]:
    response = lab.client.get("/openapi.json")
    assert response.status_code == 200
    spec: dict[str, Any] = response.json()
    return spec


def _errors(operation: dict[str, Any]) -> set[int]:
    return {int(code) for code in operation["responses"] if code[0] in "45"}


def test_the_document_validates_and_declares_both_credentials(sqlite_lab: Lab) -> None:
    spec = _spec(sqlite_lab)
    validate(spec)
    schemes = spec["components"]["securitySchemes"]
    assert schemes[BEARER]["type"] == "http" and schemes[BEARER]["scheme"] == "bearer"
    assert "camcal create-token" in schemes[BEARER]["description"]
    assert schemes[COOKIE] == {**schemes[COOKIE], "type": "apiKey", "in": "cookie"}
    assert "X-CSRF-Token" in schemes[COOKIE]["description"]
    me = spec["paths"]["/api/v1/me"]["get"]
    assert me["security"] == [{BEARER: []}, {COOKIE: []}]


def test_public_operations_are_listed_and_need_no_credential(sqlite_lab: Lab) -> None:
    paths = _spec(sqlite_lab)["paths"]
    health = paths["/health"]["get"]
    assert health["security"] == []
    assert not _errors(health) & {401, 403, 409, 404, 422}
    for method in ("get", "post"):
        verify = paths["/api/v1/verify/{number}"][method]
        assert verify["security"] == []
        assert not _errors(verify) & {401, 403}
    opened = paths["/api/v1/reductions/fiducial"]["post"]
    assert {} in opened["security"] and {BEARER: []} in opened["security"]


def test_idempotency_key_is_declared_exactly_where_it_is_honoured(sqlite_lab: Lab) -> None:
    paths = _spec(sqlite_lab)["paths"]

    def declares(path: str, method: str) -> bool:
        parameters = paths[path][method].get("parameters", [])
        return any(p["name"] == "Idempotency-Key" and p["in"] == "header" for p in parameters)

    assert declares("/api/v1/customers", "post")
    assert declares("/api/v1/sessions/{session_id}/submit", "post")
    assert declares("/api/v1/cameras/{camera_id}/horizon-flights", "post")
    assert not declares("/api/v1/sessions/{session_id}/preview", "post")  # writes nothing
    assert not declares("/api/v1/verify/{number}", "post")  # public
    assert not declares("/api/v1/reductions/fiducial", "post")  # no transaction
    assert not declares("/api/v1/customers/{customer_id}", "patch")
    assert not any(
        declares(path, method) for path, ops in paths.items() for method in ops if method == "get"
    )


def test_error_responses_follow_the_operation(sqlite_lab: Lab) -> None:
    paths = _spec(sqlite_lab)["paths"]
    assert _errors(paths["/api/v1/cameras"]["get"]) == {401, 422, 503}
    assert _errors(paths["/api/v1/users"]["get"]) == {401, 403, 422, 503}
    assert 404 in _errors(paths["/api/v1/cameras/{camera_id}"]["get"])
    assert 404 not in _errors(paths["/api/v1/cameras"]["post"])
    assert {400, 409, 413, 422} <= _errors(paths["/api/v1/cameras"]["post"])
    assert 409 not in _errors(paths["/api/v1/sessions/{session_id}/preview"]["post"])
    for ops in paths.values():
        for operation in ops.values():
            for code in _errors(operation):
                content = operation["responses"][str(code)]["content"]
                schema = content["application/problem+json"]["schema"]
                assert schema == {"$ref": "#/components/schemas/Problem"}


def test_the_declared_errors_of_an_operation_can_all_be_had(lab: Lab) -> None:
    """Every error status declared on adding a reading set, called for real (503, the
    database going away, is in tests/reliability)."""
    path = "/api/v1/sessions/{session_id}/reading-sets"
    declared = _errors(_spec(lab)["paths"][path]["post"])
    sid = lab.session()["id"]
    url = path.format(session_id=sid)
    tech = lab.auth(Role.TECHNICIAN)
    got = {
        400: lab.client.post(
            url, content=b'{"set_number": ', headers={**tech, "content-type": "application/json"}
        ),
        401: lab.client.post(url, json=PAPER_MEASURING),
        403: lab.post(url, PAPER_MEASURING, role=Role.VIEWER),
        404: lab.post(path.format(session_id=999999), PAPER_MEASURING),
        413: lab.client.post(
            url, content=b" " * (2 * 2**20), headers={**tech, "content-type": "application/json"}
        ),
        422: lab.post(url, {**PAPER_MEASURING, "readings": {}}),
    }
    assert lab.post(url, PAPER_MEASURING).status_code == 201
    assert lab.post(f"/api/v1/sessions/{sid}/submit", {}).status_code == 200
    got[409] = lab.post(url, PAPER_MEASURING)
    assert declared - {503} == set(got)
    for status, response in got.items():
        assert response.status_code == status, (status, response.text)
        assert response.headers["content-type"].startswith("application/problem+json")


def test_every_answer_of_the_permission_walk_is_declared(sqlite_lab: Lab) -> None:
    """Anonymous and admin calls with an empty body on ids that do not exist: whatever
    error comes back is among the operation's declared responses."""
    for path, ops in _spec(sqlite_lab)["paths"].items():
        concrete = re.sub(r"\{[^}]+\}", "999999", path)
        for method, operation in ops.items():
            kwargs: dict[str, Any] = {"json": {}} if method in ("post", "patch") else {}
            for headers in ({}, sqlite_lab.auth(Role.ADMIN)):
                status = sqlite_lab.client.request(
                    method, concrete, headers=headers, **kwargs
                ).status_code
                if status >= 400:
                    assert status in _errors(operation), (method, path, headers, status)
