"""The same flight file is not imported twice for one camera by mistake: the second
upload is refused with 409 naming the earlier flight, unless the user says it is
intended — through the API and the page, on SQLite and PostgreSQL."""

from __future__ import annotations

from typing import Any

import numpy as np
from sqlalchemy import func, select

from app.auth.roles import Role
from app.horizon.models.flights import HorizonFlight
from app.horizon.models.imports import HorizonImportJob
from tests.api.conftest import Lab
from tests.horizon.conftest import FORWARD_AFT, flight_csv, import_flight, register, upload
from tests.reductions.horizon_simulation import simulate_flight


def _file() -> str:
    return flight_csv(simulate_flight(np.random.default_rng(12), 5, FORWARD_AFT), FORWARD_AFT)


def _count(lab: Lab, model: type) -> int:
    with lab.database.transaction(write=False) as db:
        return int(db.scalar(select(func.count()).select_from(model)) or 0)


def test_a_file_imported_before_is_refused_naming_the_flight(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = _file()
    first = import_flight(lab, camera["id"], content, label="sortie 1")
    assert first["status"] == "succeeded", first
    reference = f"HF-{first['flight_id']:06d}"
    jobs_before = _count(lab, HorizonImportJob)

    again = upload(lab, camera["id"], content, label="sortie 1 again")
    assert again.status_code == 409, again.text
    problem = again.json()
    assert reference in problem["detail"] and "allow_duplicate" in problem["detail"]
    assert [e["field"] for e in problem["errors"]] == ["file"]
    assert _count(lab, HorizonImportJob) == jobs_before

    # A changed file is another file.
    assert upload(lab, camera["id"], content + "\n# re-exported\n").status_code == 202

    # On purpose: allowed, and stored as a flight of its own.
    intended = lab.client.post(
        f"/api/v1/cameras/{camera['id']}/horizon-flights?allow_duplicate=true",
        headers=lab.auth(Role.TECHNICIAN),
        files={"file": ("flight.csv", content.encode(), "text/csv")},
        data={"flown_on": "2026-05-01"},
    )
    assert intended.status_code == 202, intended.text


def test_another_camera_may_import_the_same_file(lab: Lab) -> None:
    content = _file()
    for serial in ("RC8-1", "RC8-2"):
        camera = lab.camera(serial=serial)
        register(lab, camera["id"], FORWARD_AFT)
        assert import_flight(lab, camera["id"], content)["status"] == "succeeded"
    assert _count(lab, HorizonFlight) == 2


def test_the_import_page_refuses_a_duplicate_unless_ticked(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = _file()
    assert import_flight(lab, camera["id"], content)["status"] == "succeeded"

    def post(**extra: str) -> Any:
        return lab.client.post(
            f"/cameras/{camera['id']}/horizon/import",
            headers={**lab.auth(Role.TECHNICIAN), "Accept": "text/html"},
            files={"file": ("flight.csv", content.encode(), "text/csv")},
            data={"flown_on": "2026-05-01", "film_orientation": "negative", **extra},
            follow_redirects=False,
        )

    refused = post()
    assert refused.status_code == 409, refused.text[:500]
    assert "imported for this camera already" in refused.text
    assert 'name="allow_duplicate"' in refused.text
    accepted = post(allow_duplicate="on")
    assert accepted.status_code == 303, accepted.text[:500]
