"""As found and as left in the browser, without JavaScript: the set form and the CSV
import mark the sets' condition (blank, the default, is one condition), the session shows
it, a correction keeps it, and the result page shows both reductions."""

from __future__ import annotations

import re

from tests.api.conftest import Lab
from tests.api.test_comparator_sessions import _csv
from tests.pages.conftest import Browser
from tests.pages.test_comparator_pages import _session, _typed


def test_sets_typed_and_imported_as_found_and_as_left(page_lab: Lab, technician: Browser) -> None:
    session_id = _session(page_lab, technician)
    form = technician.get(f"/sessions/{session_id}/sets/new?kind=coordinates").text
    assert (
        'name="condition"' in form and '<option value="">One condition (as left)</option>' in form
    )
    wrong = technician.post(f"/sessions/{session_id}/sets", {**_typed(0), "condition": "later"})
    assert wrong.status_code == 422
    assert re.search(r'id="err-condition">Choose as found, as left', wrong.text)
    found = _typed(0)
    found["x_N"] = f"{float(found['x_N']) + 0.008:.10f}"
    typed = technician.post(f"/sessions/{session_id}/sets", {**found, "condition": "as_found"})
    assert typed.status_code == 303, typed.text
    imported = technician.client.post(
        f"/sessions/{session_id}/sets/import",
        data={"csrf_token": technician.csrf, "position_deg": "0", "condition": "as_left"},
        files={"file": ("plate.csv", _csv((0, 180)), "text/csv")},
        follow_redirects=False,
    )
    assert imported.status_code == 303, imported.text
    sets = page_lab.get(f"/api/v1/sessions/{session_id}/reading-sets").json()
    assert [s["condition"] for s in sets] == ["as_found", "as_left", "as_left"]
    detail = technician.get(f"/sessions/{session_id}").text
    assert ", as found</td>" in detail and ", as left</td>" in detail

    edit = technician.get(f"/sessions/{session_id}/sets/1/revise").text
    assert '<option value="as_found" selected>' in edit
    assert technician.post(f"/sessions/{session_id}/submit", {}).status_code == 303
    page = technician.get(f"/sessions/{session_id}/result").text
    assert "as left (after adjustment)" in page and "As found (before adjustment)" in page
    result = page_lab.get(f"/api/v1/sessions/{session_id}/result").json()
    assert [s["position_deg"] for s in result["detail"]["coordinate_sets"]] == [0, 180]
    assert [s["position_deg"] for s in result["detail"]["as_found"]["coordinate_sets"]] == [0]
