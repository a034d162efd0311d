"""Walk every operation of the OpenAPI document: anonymous gets 401, a role below the
route's gets 403, and the route's own role gets past the door. On both databases."""

from __future__ import annotations

import re
from typing import Any

import pytest

from app.auth.roles import Role
from app.main import ACCESS_KEY
from tests.api.conftest import Lab

# Deliberately public API operations: the health check and certificate verification.
PUBLIC_BY_DESIGN = {
    ("GET", "/health"),
    ("GET", "/api/v1/verify/{number}"),
    ("POST", "/api/v1/verify/{number}"),
}
ROLE_NAMES = [r.value for r in Role]


def _operations(lab: Lab) -> list[tuple[str, str, str]]:
    spec: dict[str, Any] = lab.client.get("/openapi.json").json()
    ops = []
    for path, methods in spec["paths"].items():
        for method, operation in methods.items():
            ops.append((method.upper(), path, operation[ACCESS_KEY]))
    return ops


def _concrete(path: str) -> str:
    # Ids that exist nowhere: walking the table must not change the records it relies on.
    return re.sub(r"\{[^}]+\}", "999999", path)


def _call(lab: Lab, method: str, path: str, headers: dict[str, str]) -> int:
    kwargs: dict[str, Any] = {"headers": headers}
    if method in ("POST", "PATCH", "PUT"):
        kwargs["json"] = {}
    return int(lab.client.request(method, _concrete(path), **kwargs).status_code)


def test_every_operation_declares_its_access(lab: Lab) -> None:
    ops = _operations(lab)
    assert len(ops) > 20
    for method, path, access in ops:
        if (method, path) in PUBLIC_BY_DESIGN:
            assert access == "public"
        else:
            assert access.split(",")[0] in ROLE_NAMES, (method, path, access)


def test_the_permission_table(lab: Lab) -> None:
    walked = 0
    for method, path, access in _operations(lab):
        if access == "public":
            assert (method, path) in PUBLIC_BY_DESIGN
            assert _call(lab, method, path, {}) not in (401, 403)
            continue
        minimum = Role(access.split(",")[0])
        assert _call(lab, method, path, {}) == 401, (method, path, "anonymous")
        for role in Role:
            status = _call(lab, method, path, lab.auth(role))
            if role.at_least(minimum):
                assert status not in (401, 403), (method, path, role, status)
            else:
                assert status == 403, (method, path, role, status)
        walked += 1
    assert walked > 20


@pytest.mark.parametrize(
    "header",
    ["Bearer ccl_not-a-real-token", "Basic YWRtaW46YWRtaW4=", "Bearer ", "Token x"],
)
def test_forged_or_malformed_credentials_get_401(lab: Lab, header: str) -> None:
    response = lab.client.get("/api/v1/cameras", headers={"Authorization": header})
    assert response.status_code == 401
    assert response.headers["content-type"].startswith("application/problem+json")


def test_stateless_reductions_need_a_token_unless_opened(lab: Lab) -> None:
    response = lab.client.post("/api/v1/reductions/fiducial", json={})
    assert response.status_code == 401
    response = lab.post("/api/v1/reductions/fiducial", {}, role=Role.VIEWER)
    assert response.status_code == 422


def test_no_route_changes_or_deletes_audit_events(lab: Lab) -> None:
    for method in ("PUT", "PATCH", "DELETE"):
        for path in ("/api/v1/audit-events", "/api/v1/audit-events/1"):
            status = lab.client.request(method, path, headers=lab.auth(Role.ADMIN)).status_code
            assert status in (404, 405), (method, path, status)


def test_the_page_permission_table(lab: Lab) -> None:
    """The browser routes (not in OpenAPI) obey the same table, for cookies and tokens."""
    pages = [r for r in lab.client.app.state.access_rules if not r.in_openapi]  # type: ignore[attr-defined]
    assert len(pages) > 20
    for rule in pages:
        if rule.access == "public":
            assert _call(lab, rule.method, rule.path, {}) not in (401, 403), rule
            continue
        minimum = Role(rule.access.split(",")[0])
        assert _call(lab, rule.method, rule.path, {}) == 401, (rule, "anonymous")
        for role in Role:
            status = _call(lab, rule.method, rule.path, lab.auth(role))
            if role.at_least(minimum):
                assert status not in (401, 403), (rule, role, status)
            else:
                assert status == 403, (rule, role, status)
