"""The refraction coefficient's uncertainty u(k) stated at the first import, as a
reduction again may state it: by the API and on the import page, refused beside its
field when out of range; and the reduce-again form's settings in the browser."""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from tests.api.conftest import Lab
from tests.horizon.conftest import FORWARD_AFT, flight_csv, import_flight, register, wait_for
from tests.horizon.test_pages import _finished, _upload
from tests.pages.conftest import Browser
from tests.reductions.horizon_simulation import simulate_flight


def _file(seed: int) -> str:
    flight = simulate_flight(
        np.random.default_rng(seed), 20, FORWARD_AFT, points=(2, 3), min_span_mm=30.0
    )
    return flight_csv(flight, FORWARD_AFT)


def _sets(lab: Lab, flight_id: int) -> list[dict[str, Any]]:
    items: list[dict[str, Any]] = lab.get(f"/api/v1/horizon-flights/{flight_id}/reductions").json()[
        "items"
    ]
    return sorted(items, key=lambda s: s["sequence"])


def test_the_api_import_states_u_k_for_the_first_set(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    stated = import_flight(lab, camera["id"], _file(1), refraction_k_u="0.05")
    assert stated["status"] == "succeeded", stated
    (first,) = _sets(lab, stated["flight_id"])
    assert first["refraction_k_u"] == 0.05
    plain = import_flight(lab, camera["id"], _file(2))
    (unstated,) = _sets(lab, plain["flight_id"])
    assert unstated["refraction_k_u"] is None
    assert first["inputs_sha256"] != unstated["inputs_sha256"]


def test_the_import_page_states_u_k_and_refuses_it_beside_its_field(
    page_lab: Lab, technician: Browser
) -> None:
    camera = page_lab.camera()
    register(page_lab, camera["id"], FORWARD_AFT)
    form = technician.get(f"/cameras/{camera['id']}/horizon/import")
    assert 'name="refraction_k_u"' in form.text

    refused = _upload(technician, camera["id"], _file(3), refraction_k_u="2")
    assert refused.status_code == 422
    assert re.search(r'id="err-refraction_k_u"[^>]*>[^<]*less than 1', refused.text)
    assert page_lab.get(f"/api/v1/cameras/{camera['id']}/horizon-flights").json()["items"] == []

    response = _upload(technician, camera["id"], _file(3), refraction_k_u="0.07")
    assert response.status_code == 303, response.text
    fragment = _finished(technician, response.headers["location"])
    flight_id = int(re.search(r'href="/horizon/flights/(\d+)"', fragment)[1])  # type: ignore[index]
    (first,) = _sets(page_lab, flight_id)
    assert first["refraction_k_u"] == 0.07


def test_reduce_again_in_the_browser_with_its_settings(page_lab: Lab, technician: Browser) -> None:
    camera = page_lab.camera()
    register(page_lab, camera["id"], FORWARD_AFT)
    job = import_flight(page_lab, camera["id"], _file(4))
    flight_id = job["flight_id"]
    page = technician.get(f"/horizon/flights/{flight_id}")
    assert 'name="refraction_k_u"' in page.text and 'name="point_u_mm"' in page.text

    refused = technician.post(
        f"/horizon/flights/{flight_id}/reductions",
        {"reason": "k stated", "point_u_mm": "5", "refraction_k_u": "0.1"},
    )
    assert refused.status_code == 422
    assert re.search(r'id="err-point_u_mm"[^>]*>[^<]*less than 1', refused.text)
    assert 'value="k stated"' in refused.text, "what was typed stays in the form"
    assert len(_sets(page_lab, flight_id)) == 1, "nothing was stored"

    response = technician.post(
        f"/horizon/flights/{flight_id}/reductions", {"reason": "k stated", "refraction_k_u": "0.1"}
    )
    assert response.status_code == 303, response.text
    job_id = int(response.headers["location"].rsplit("/", 1)[1])
    assert wait_for(page_lab, f"/api/v1/horizon-reductions/{job_id}")["status"] == "succeeded"
    first, second = _sets(page_lab, flight_id)
    assert first["refraction_k_u"] is None
    assert second["refraction_k_u"] == 0.1 and second["reason"] == "k stated"
    assert second["point_u_mm"] == first["point_u_mm"], "a blank setting is the newest set's"
