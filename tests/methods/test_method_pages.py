"""The method documents as pages: each renders with its anchors, only for people signed in,
within the CSP; and every help link of the wizard, the result and the certificate pages
leads to a section that exists."""

from __future__ import annotations

import re
from typing import Any

import pytest

from app.auth.roles import Role
from app.methods.documents import document, names
from app.methods.help import TOPICS
from tests.api.conftest import Lab
from tests.certificates.conftest import approve, submitted_session

METHOD_LINK = re.compile(r'href="(/methods/[^"#]*)(?:#([^"]*))?"')


def _page(lab: Lab, path: str, role: Role = Role.VIEWER) -> Any:
    return lab.client.get(path, headers={**lab.auth(role), "accept": "text/html"})


def test_every_method_document_renders_with_its_anchors(sqlite_lab: Lab) -> None:
    assert names() == ["fiducial", "fiducial-calibration", "horizon"]
    index = _page(sqlite_lab, "/methods")
    assert index.status_code == 200
    for name in names():
        assert f'href="/methods/{name}"' in index.text
        page = _page(sqlite_lab, f"/methods/{name}")
        assert page.status_code == 200, name
        html = page.text
        doc = document(name)
        assert doc.title.startswith("Method:") and "<h1 id=" in html
        for heading in doc.headings:
            assert f'id="{heading.anchor}"' in html, (name, heading)
            if heading.level == 2:
                assert f'href="#{heading.anchor}"' in html  # the contents
        # No markdown left over, nothing the CSP would refuse.
        article = html[html.index('<article class="card method-doc">') :]
        assert "**" not in article and "](" not in article and "\n## " not in article
        assert "<script" not in article and "style=" not in article and "<style" not in article
        assert "javascript:" not in article
    # A sibling document's link becomes its page.
    assert 'href="/methods/fiducial-calibration"' in _page(sqlite_lab, "/methods/fiducial").text


def test_the_method_pages_are_for_people_signed_in(sqlite_lab: Lab) -> None:
    stranger = sqlite_lab.client.get(
        "/methods/fiducial", headers={"accept": "text/html"}, follow_redirects=False
    )
    assert stranger.status_code == 303 and stranger.headers["location"].startswith("/login")
    assert sqlite_lab.client.get("/methods/fiducial").status_code == 401


@pytest.mark.parametrize("name", ["nothing", "..%2Fpyproject", "fiducial.md", "FIDUCIAL"])
def test_a_name_that_is_no_document_is_not_found(sqlite_lab: Lab, name: str) -> None:
    assert _page(sqlite_lab, f"/methods/{name}").status_code == 404


def test_every_help_topic_names_an_existing_section() -> None:
    for key, topic in TOPICS.items():
        assert topic.anchor in document(topic.document).anchors, key


def _links(html: str) -> list[tuple[str, str | None]]:
    return [(m.group(1), m.group(2)) for m in METHOD_LINK.finditer(html)]


def test_every_help_link_of_the_wizard_result_and_certificate_resolves(sqlite_lab: Lab) -> None:
    lab = sqlite_lab
    draft = lab.session()
    certified = submitted_session(lab)
    number = approve(lab, certified["id"])["number"]
    camera = draft["camera_id"]
    pages = [
        *(f"/sessions/new?camera_id={camera}&method={m}" for m in TOPIC_METHODS),
        f"/sessions/{draft['id']}",
        f"/sessions/{draft['id']}/sets/new?kind=control",
        f"/sessions/{draft['id']}/sets/new?kind=measuring",
        f"/sessions/{certified['id']}",
        f"/sessions/{certified['id']}/result",
        f"/certificates/{number}",
        f"/cameras/{camera}/horizon",
        f"/cameras/{camera}/horizon/import",
    ]
    walked: set[tuple[str, str | None]] = set()
    for path in pages:
        page = _page(lab, path, Role.TECHNICIAN)
        assert page.status_code == 200, (path, page.text[:300])
        links = [link for link in _links(page.text) if link[0] != "/methods"]
        assert links, f"{path} links to no method section"
        walked.update(links)
    sections: dict[str, str] = {}
    for target, anchor in sorted(walked, key=str):
        if target not in sections:
            answer = _page(lab, target)
            assert answer.status_code == 200, target
            sections[target] = answer.text
        assert anchor, f"{target} is linked without a section"
        assert f'id="{anchor}"' in sections[target], (target, anchor)
    # The readings' step links to the sign convention, the result to the decision rule.
    assert ("/methods/fiducial", "the-quantity-and-its-sign") in walked
    assert ("/methods/fiducial", TOPICS["decision_rules"].anchor) in walked


TOPIC_METHODS = ("superposition", "right_angle_master", "comparator")
