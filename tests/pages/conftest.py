"""Page tests: the real app on a real SQLite file, driven as a browser without JavaScript
would drive it — form posts with the CSRF token, 303 redirects, HTML back."""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.auth.roles import Role
from tests.api.conftest import PASSWORD, Lab, make_lab
from tests.conftest import IssuingKey

CSRF = re.compile(r'name="csrf_token" value="([^"]+)"')


@dataclass
class Browser:
    """One signed-in person: a cookie jar, and the CSRF token of their session."""

    client: TestClient
    csrf: str

    def get(self, path: str, **kw: Any) -> Any:
        return self.client.get(path, headers={"Accept": "text/html"}, **kw)

    def post(self, path: str, data: dict[str, str], **kw: Any) -> Any:
        return self.client.post(
            path,
            data={**data, "csrf_token": self.csrf},
            headers={"Accept": "text/html"},
            follow_redirects=False,
            **kw,
        )


def sign_in(lab: Lab, role: Role) -> Browser:
    # A client of its own per person, sharing the running app (and its database).
    client = TestClient(lab.client.app, raise_server_exceptions=True)
    page = client.get("/login")
    token = CSRF.search(page.text)
    assert token, page.text
    response = client.post(
        "/login",
        data={"email": f"{role.value}@lab.test", "password": PASSWORD, "csrf_token": token[1]},
        follow_redirects=False,
    )
    assert response.status_code == 303, response.text
    home = client.get("/")
    assert home.status_code == 200, home.text
    csrf = CSRF.search(home.text)
    assert csrf
    return Browser(client, csrf[1])


@pytest.fixture
def page_lab(sqlite_database: Any, issuing_key: IssuingKey) -> Iterator[Lab]:
    yield from make_lab(sqlite_database, issuing_key)


@pytest.fixture
def technician(page_lab: Lab) -> Browser:
    return sign_in(page_lab, Role.TECHNICIAN)


@pytest.fixture
def admin(page_lab: Lab) -> Browser:
    return sign_in(page_lab, Role.ADMIN)


@pytest.fixture
def viewer(page_lab: Lab) -> Browser:
    return sign_in(page_lab, Role.VIEWER)
