"""A camera cannot be edited while one of its sessions waits for review: the certificate
is assembled from the camera record when the session is approved, so an edit then would
certify what the reviewer never saw. On SQLite and PostgreSQL."""

from __future__ import annotations

from tests.api.conftest import Lab
from tests.certificates.conftest import approve, submitted_session


def test_a_camera_waiting_for_review_refuses_edits(lab: Lab) -> None:
    session = submitted_session(lab)
    camera_id = session["camera_id"]
    before = lab.get(f"/api/v1/cameras/{camera_id}").json()
    refused = lab.patch(f"/api/v1/cameras/{camera_id}", {"fiducial_distance_mm": 225.5})
    assert refused.status_code == 409
    problem = refused.json()
    assert problem["status"] == 409
    assert session["reference"] in problem["detail"] and "waits for review" in problem["detail"]
    assert lab.get(f"/api/v1/cameras/{camera_id}").json() == before
    approve(lab, session["id"])
    edited = lab.patch(f"/api/v1/cameras/{camera_id}", {"fiducial_distance_u_mm": 0.002})
    assert edited.status_code == 200, edited.text
    assert edited.json()["fiducial_distance_u_mm"] == 0.002
