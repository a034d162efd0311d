"""Every error is problem+json on the API and the error page in a browser, with the
request's correlation id in the body, the X-Request-ID header and the server's log line;
an unreadable body is a 400 that says what is wrong. On both databases."""

from __future__ import annotations

import logging
from collections.abc import Iterator

import pytest

from app.auth.dependencies import Public
from app.auth.roles import Role
from app.request_ids import HEADER
from tests.api.conftest import Lab, make_lab
from tests.conftest import DatabaseUnderTest


class Boom(RuntimeError):
    pass


@pytest.fixture
def boom_lab(database: DatabaseUnderTest) -> Iterator[Lab]:
    """The real app with two routes of the test's own that fail unexpectedly."""
    for lab in make_lab(database):
        app = lab.client.app

        async def explode() -> None:
            raise Boom("a bug nobody foresaw")

        for path in ("/api/v1/test-boom", "/test-boom"):
            app.router.add_api_route(path, explode, dependencies=[Public])  # type: ignore[attr-defined]
        yield lab


def test_an_unexpected_error_is_a_500_problem_with_its_id_in_the_log(
    boom_lab: Lab, caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.ERROR, logger="camcal.errors"):
        response = boom_lab.client.get("/api/v1/test-boom")
    assert response.status_code == 500
    assert response.headers["content-type"].startswith("application/problem+json")
    body = response.json()
    request_id = response.headers[HEADER]
    assert body["request_id"] == request_id and len(request_id) == 32
    assert body["status"] == 500 and "logged" in body["detail"]
    assert "a bug nobody foresaw" not in response.text  # no internals to the client
    logged = [r for r in caplog.records if request_id in r.getMessage()]
    assert logged and logged[0].exc_info is not None
    assert isinstance(logged[0].exc_info[1], Boom)
    # The security headers are on the 500 too.
    assert response.headers["x-content-type-options"] == "nosniff"


def test_the_browser_gets_the_error_page_with_the_id(boom_lab: Lab) -> None:
    response = boom_lab.client.get(
        "/test-boom", headers={"Accept": "text/html", HEADER: "proxy-7f3a.42"}
    )
    assert response.status_code == 500
    assert response.headers["content-type"].startswith("text/html")
    assert response.headers[HEADER] == "proxy-7f3a.42"
    assert "proxy-7f3a.42" in response.text and "Something went wrong" in response.text


def test_a_sane_request_id_is_kept_and_anything_else_replaced(lab: Lab) -> None:
    viewer = lab.auth(Role.VIEWER)
    kept = lab.client.get("/api/v1/cameras/999999", headers={**viewer, HEADER: "abc-123"})
    assert kept.status_code == 404
    assert kept.headers[HEADER] == "abc-123" and kept.json()["request_id"] == "abc-123"
    for forged in ("a b", "x" * 300, "id\twith-tab", "-leading"):
        replaced = lab.client.get("/api/v1/cameras", headers={**viewer, HEADER: forged})
        assert replaced.headers[HEADER] != forged and len(replaced.headers[HEADER]) == 32
    first, second = lab.get("/api/v1/cameras"), lab.get("/api/v1/cameras")
    assert first.headers[HEADER] != second.headers[HEADER]


def test_malformed_json_is_a_400_that_says_so(lab: Lab) -> None:
    response = lab.client.post(
        "/api/v1/customers",
        content=b'{"name": "Aero',
        headers={**lab.auth(Role.TECHNICIAN), "content-type": "application/json"},
    )
    assert response.status_code == 400
    assert response.headers["content-type"].startswith("application/problem+json")
    body = response.json()
    assert body["title"] == "The request body is not valid JSON"
    assert "character" in body["detail"] and body["request_id"] == response.headers[HEADER]


def test_a_method_the_path_does_not_take_is_a_405_naming_those_it_takes(lab: Lab) -> None:
    # RFC 9110 §15.5.6: a 405 carries Allow; the problem handler once dropped it.
    for path, accept in (("/api/v1/cameras/1", "application/json"), ("/login", "text/html")):
        response = lab.client.request("TRACE", path, headers={"Accept": accept})
        assert response.status_code == 405, (path, response.text)
        allowed = {m.strip() for m in response.headers["allow"].split(",")}
        assert "GET" in allowed and "TRACE" not in allowed, (path, allowed)
    problem = lab.client.delete("/health")
    assert problem.status_code == 405 and problem.json()["status"] == 405
    assert "GET" in problem.headers["allow"]
