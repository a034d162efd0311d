"""The reading-set pages tell the truth about the readings on the screen: the preview
reduces them whatever else the form still lacks, the session page shows each set's own
value before submit, and a warning about one reading sits beside that reading."""

from __future__ import annotations

import re
from typing import Any

import lxml.html

from tests.api.conftest import Lab
from tests.pages.conftest import Browser
from tests.pages.test_session_pages import CONTROL, MEASURING, _set, _start

HTMX = {"HX-Request": "true"}


def _html(text: str) -> Any:
    return lxml.html.fromstring(text)


def _xpath(css: str) -> str:
    """The few selectors these tests use (``tag#id.class`` steps, descendants) as XPath."""
    steps = []
    for step in css.split():
        match = re.fullmatch(r"([a-z0-9]*)((?:[#.][\w-]+)*)", step)
        assert match, step
        tests = [
            f"@id='{name}'"
            if kind == "#"
            else f"contains(concat(' ', normalize-space(@class), ' '), ' {name} ')"
            for kind, name in re.findall(r"([#.])([\w-]+)", match[2])
        ]
        steps.append((match[1] or "*") + "".join(f"[{t}]" for t in tests))
    return "//" + "//".join(steps)


def _all(tree: Any, css: str) -> list[Any]:
    return list(tree.xpath(_xpath(css)))


def _one(tree: Any, css: str) -> Any:
    found = _all(tree, css)
    assert len(found) == 1, f"{len(found)} elements match {css}"
    return found[0]


def _text(tree: Any, css: str) -> str:
    found = _all(tree, css)
    assert found, f"nothing matches {css}"
    return " ".join(" ".join(e.text_content().split()) for e in found)


def _wrong_side_session(lab: Lab, tech: Browser) -> int:
    """A submitted session whose measuring set has S ticked "clockwise" by mistake."""
    session_id = _start(lab, tech)
    tech.post(f"/sessions/{session_id}/sets", _set("control", "N", CONTROL))
    tech.post(f"/sessions/{session_id}/sets", _set("measuring", "W", MEASURING, cw_S="on"))
    assert tech.post(f"/sessions/{session_id}/submit", {}).status_code == 303
    return session_id


def test_a_correction_is_previewed_before_its_reason_is_given(
    page_lab: Lab, technician: Browser
) -> None:
    session_id = _wrong_side_session(page_lab, technician)
    stored = _html(technician.get(f"/sessions/{session_id}/sets/2/revise").text)
    assert "+256.9″" in _text(stored, "#preview .figures")
    # The box unticked, no reason yet: the live preview shows what is on the screen.
    fields = _set("measuring", "W", MEASURING, revise="2")
    live = _html(
        technician.client.get(
            f"/sessions/{session_id}/sets/preview", params=fields, headers=HTMX
        ).text
    )
    assert "+6.2″" in _text(live, "#preview .figures")
    assert "+6.2″" in _text(live, "#preview .this-set .theta")
    assert "Pass" in _text(live, "#preview .figures .verdict-line")
    assert "The reason for the correction" in _text(live, "#preview .to-save")
    # While typing, the missing reason is not yet an error at its field.
    assert _one(live, "#err-reason").get("hidden") is not None
    # "Check without saving" (no JavaScript): the same figures, the form kept.
    checked = technician.post(
        f"/sessions/{session_id}/sets/2/revisions",
        _set("measuring", "W", MEASURING, intent="check"),
    )
    assert checked.status_code == 200
    page = _html(checked.text)
    assert "+6.2″" in _text(page, "#preview .figures")
    assert "+6.2″" in _text(page, "#preview .this-set")
    assert "+256.9″" not in _text(page, "#preview")
    assert "The reason for the correction" in _text(page, "#preview .to-save")
    assert _one(page, "#f-cw_S").get("checked") is None
    # Saving still needs the reason, and says so at its field.
    refused = technician.post(
        f"/sessions/{session_id}/sets/2/revisions", _set("measuring", "W", MEASURING)
    )
    assert refused.status_code == 422
    assert "Say why" in _text(_html(refused.text), "#err-reason")
    assert "+6.2″" in _text(_html(refused.text), "#preview .this-set")


def test_an_incomplete_new_set_says_what_it_lacks(page_lab: Lab, technician: Browser) -> None:
    session_id = _start(page_lab, technician)
    fields = _set("control", "N", {k: v for k, v in CONTROL.items() if k != "value_E"})
    live = _html(
        technician.client.get(
            f"/sessions/{session_id}/sets/preview", params=fields, headers=HTMX
        ).text
    )
    assert "The reading at E" in _text(live, "#preview .to-save")
    complete = _html(
        technician.client.get(
            f"/sessions/{session_id}/sets/preview",
            params=_set("control", "N", CONTROL),
            headers=HTMX,
        ).text
    )
    assert not _all(complete, "#preview .to-save")


def test_the_session_page_shows_each_sets_value_before_submit(
    page_lab: Lab, technician: Browser
) -> None:
    session_id = _start(page_lab, technician)
    technician.post(f"/sessions/{session_id}/sets", _set("control", "N", CONTROL))
    # A control set alone: its own value and the check against zero, before any measuring set.
    alone = _html(technician.get(f"/sessions/{session_id}").text)
    row = _text(alone, "table.set-values #set-value-1")
    assert "−1.0″" in row and "within its U of zero" in row
    assert "−1.0″" in _text(alone, ".control-value")
    # A control set that is off: said before submitting.
    off = dict(CONTROL, value_E="9.85")
    technician.post(f"/sessions/{session_id}/sets", _set("control", "N", off))
    technician.post(f"/sessions/{session_id}/sets", _set("measuring", "W", MEASURING))
    page = _html(technician.get(f"/sessions/{session_id}").text)
    assert "within its U of zero" in _text(page, "#set-value-1")
    assert "not within its U of zero" in _text(page, "#set-value-2")
    measuring = _text(page, "#set-value-3")
    assert "measuring" in measuring and "+6.2″" in measuring
    # Named as the reading sets below name them: a positive plate over the negative's N.
    assert "(positive W over negative N)" in measuring
    assert "(positive N over negative N)" in _text(page, "#set-value-1")
    assert page.xpath("//form[contains(@action, '/submit')]//button")  # not yet submitted


def test_a_misread_edge_is_shown_at_its_field(page_lab: Lab, technician: Browser) -> None:
    session_id = _start(page_lab, technician)
    technician.post(f"/sessions/{session_id}/sets", _set("control", "N", CONTROL))
    edges = {
        "near_N": "14.30",
        "far_N": "14.50",
        "near_W": "10.25",
        "far_W": "10.45",
        "near_S": "5.95",
        "far_S": "6.15",
        "near_E": "10.10",
        "far_E": "10.90",
    }
    fields = {**_set("measuring", "W", {}), "mode": "pair", **edges}
    live = _html(
        technician.client.get(
            f"/sessions/{session_id}/sets/preview", params=fields, headers=HTMX
        ).text
    )
    assert "most likely at E" in _text(live, "#preview .warnings")
    beside = _one(live, "#warn-near_E")
    assert beside.get("hx-swap-oob") == "true" and beside.get("hidden") is None
    assert "most likely at E" in beside.text_content()
    assert _one(live, "#warn-near_N").get("hidden") is not None
    # Without JavaScript: the whole page, the field described by the warning.
    page = _html(
        technician.post(f"/sessions/{session_id}/sets", {**fields, "intent": "check"}).text
    )
    field = _one(page, "#f-far_E")
    assert "warn-far_E" in field.get("aria-describedby").split()
    assert "most likely at E" in _text(page, "#warn-far_E")
    assert _one(page, "#warn-far_W").get("hidden") is not None
