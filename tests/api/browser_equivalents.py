"""Every write of the REST API and how a signed-in person does the same in the browser:
a lab does all of its work in its pages, and needs no API call to get unstuck.

``EQUIVALENTS`` maps each API write (method, path) to the page route that does it and the
use case both call (``module:function``); ``MACHINE_ONLY`` lists, with the reason, the
writes that are machine-to-machine by nature. tests/api/test_browser_equivalents.py walks
every API write and fails on one in neither, on a page route that does not exist or asks
for another role, and on a page or API route that does not reach the declared use case.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Equivalent:
    page: tuple[str, str]
    """The page route (method, path) that does the same for a person of the same role."""
    service: str
    """The use case both routes call, ``module:function``: the logic is never repeated."""
    page_service: str | None = None
    """Where the page reaches the same end through another use case, that one."""
    why: str = ""
    """Why the page differs, where it does (a use case, or the role it asks for)."""
    page_access: str | None = None
    """The page's access rule where it differs from the API's (``why`` says why)."""


HORIZON_CAMERA = "/cameras/{camera_id}/horizon/cameras/{horizon_camera_id}"
MOUNT = "/api/v1/cameras/{camera_id}/horizon-cameras/{horizon_camera_id}"

EQUIVALENTS: dict[tuple[str, str], Equivalent] = {
    ("POST", "/api/v1/cameras"): Equivalent(
        ("POST", "/cameras"), "app.cameras.service:create_camera"
    ),
    ("PATCH", "/api/v1/cameras/{camera_id}"): Equivalent(
        ("POST", "/cameras/{camera_id}"), "app.cameras.service:update_camera"
    ),
    ("POST", "/api/v1/cameras/{camera_id}/horizon-cameras"): Equivalent(
        ("POST", "/cameras/{camera_id}/horizon/cameras"),
        "app.horizon.service.cameras:create_horizon_camera",
    ),
    ("PATCH", MOUNT): Equivalent(
        ("POST", HORIZON_CAMERA), "app.horizon.service.cameras:update_horizon_camera"
    ),
    ("POST", MOUNT + "/retire"): Equivalent(
        ("POST", HORIZON_CAMERA + "/retire"), "app.horizon.service.cameras:retire_horizon_camera"
    ),
    ("POST", MOUNT + "/mount-calibrations"): Equivalent(
        ("POST", HORIZON_CAMERA + "/calibrations"),
        "app.horizon.service.mounts:create_mount_calibration",
    ),
    ("POST", MOUNT + "/mount-calibrations/{calibration_id}/accept"): Equivalent(
        ("POST", HORIZON_CAMERA + "/calibrations/{calibration_id}/accept"),
        "app.horizon.service.mount_reviews:accept_mount_calibration",
    ),
    ("POST", MOUNT + "/mount-calibrations/{calibration_id}/reinstate"): Equivalent(
        ("POST", HORIZON_CAMERA + "/calibrations/{calibration_id}/reinstate"),
        "app.horizon.service.mount_reviews:reinstate_mount_calibration",
    ),
    ("POST", "/api/v1/cameras/{camera_id}/horizon-flights"): Equivalent(
        ("POST", "/cameras/{camera_id}/horizon/import"), "app.horizon.service.jobs:create_job"
    ),
    ("POST", "/api/v1/horizon-flights/{flight_id}/reductions"): Equivalent(
        ("POST", "/horizon/flights/{flight_id}/reductions"),
        "app.horizon.service.reduction_jobs:create_job",
    ),
    ("POST", "/api/v1/horizon-flights/{flight_id}/reports"): Equivalent(
        ("POST", "/horizon/flights/{flight_id}/reports"),
        "app.horizon.service.reports:create_report",
    ),
    ("POST", "/api/v1/horizon-flights/{flight_id}/reports/{number}/approve"): Equivalent(
        ("POST", "/horizon/flights/{flight_id}/reports/{number}/approve"),
        "app.horizon.service.reports:approve_report",
    ),
    ("POST", "/api/v1/certificates/{number}/amend"): Equivalent(
        ("POST", "/certificates/{number}/amend"),
        "app.certificates.service.amendments:amend_certificate",
    ),
    ("POST", "/api/v1/certificates/{number}/revoke"): Equivalent(
        ("POST", "/certificates/{number}/revoke"),
        "app.certificates.service.revocation:revoke_certificate",
    ),
    ("POST", "/api/v1/customers"): Equivalent(
        ("POST", "/customers"), "app.customers.service:create_customer"
    ),
    ("PATCH", "/api/v1/customers/{customer_id}"): Equivalent(
        ("POST", "/customers/{customer_id}"), "app.customers.service:update_customer"
    ),
    ("POST", "/api/v1/instruments"): Equivalent(
        ("POST", "/instruments"), "app.instruments.service:create_instrument"
    ),
    ("PATCH", "/api/v1/instruments/{instrument_id}"): Equivalent(
        ("POST", "/instruments/{instrument_id}"), "app.instruments.service:update_instrument"
    ),
    ("POST", "/api/v1/instruments/{instrument_id}/calibrations"): Equivalent(
        ("POST", "/instruments/{instrument_id}/calibrations"),
        "app.instruments.calibrations:record_calibration",
    ),
    ("PUT", "/api/v1/instruments/{instrument_id}/calibrations/{calibration_id}/file"): Equivalent(
        ("POST", "/instruments/{instrument_id}/calibrations/{calibration_id}/file"),
        "app.instruments.calibrations:attach_file",
    ),
    ("PUT", "/api/v1/laboratory"): Equivalent(
        ("POST", "/laboratory"), "app.laboratory.service:update_laboratory"
    ),
    ("PUT", "/api/v1/laboratory/logo"): Equivalent(
        ("POST", "/laboratory"), "app.laboratory.service:set_logo"
    ),
    ("DELETE", "/api/v1/laboratory/logo"): Equivalent(
        ("POST", "/laboratory"), "app.laboratory.service:set_logo"
    ),
    ("POST", "/api/v1/me/password"): Equivalent(
        ("POST", "/account/password"), "app.auth.service:change_password"
    ),
    ("POST", "/api/v1/tokens"): Equivalent(
        ("POST", "/account/tokens"), "app.auth.service:create_token"
    ),
    ("DELETE", "/api/v1/tokens/{token_id}"): Equivalent(
        ("POST", "/account/tokens/{token_id}/revoke"), "app.auth.service:revoke_token"
    ),
    ("POST", "/api/v1/users"): Equivalent(
        ("POST", "/people"),
        "app.auth.service:create_user",
        page_service="app.auth.password_links:invite_user",
        why="in the browser an admin invites the person, who sets their own password from "
        "a one-time link: an admin never knows it. The API's client sends one it chose.",
    ),
    ("PATCH", "/api/v1/users/{user_id}"): Equivalent(
        ("POST", "/people/{user_id}"), "app.auth.service:update_user"
    ),
    ("POST", "/api/v1/sessions"): Equivalent(
        ("POST", "/sessions"), "app.sessions.service.drafts:create_session"
    ),
    ("PATCH", "/api/v1/sessions/{session_id}"): Equivalent(
        ("POST", "/sessions/{session_id}"), "app.sessions.service.drafts:update_session"
    ),
    ("POST", "/api/v1/sessions/{session_id}/reading-sets"): Equivalent(
        ("POST", "/sessions/{session_id}/sets"), "app.sessions.service.reading_sets:add_reading_set"
    ),
    ("POST", "/api/v1/sessions/{session_id}/reading-sets/csv"): Equivalent(
        ("POST", "/sessions/{session_id}/sets/import"),
        "app.sessions.service.coordinate_imports:import_coordinates",
    ),
    ("POST", "/api/v1/sessions/{session_id}/reading-sets/{set_number}/revisions"): Equivalent(
        ("POST", "/sessions/{session_id}/sets/{set_number}/revisions"),
        "app.sessions.service.reading_sets:revise_reading_set",
    ),
    ("POST", "/api/v1/sessions/{session_id}/preview"): Equivalent(
        ("GET", "/sessions/{session_id}"),
        "app.sessions.queries.records:preview",
        page_service="app.sessions.pages.preview:preview_stored",
        page_access="viewer",
        why="it stores nothing (a POST only so that a client may ask for it at will): the "
        "session's page shows the same reduction of the stored sets to anyone signed in, "
        "as the API shows the session itself to a viewer.",
    ),
    ("POST", "/api/v1/sessions/{session_id}/submit"): Equivalent(
        ("POST", "/sessions/{session_id}/submit"), "app.sessions.service.submission:submit_session"
    ),
    ("POST", "/api/v1/sessions/{session_id}/approve"): Equivalent(
        ("POST", "/reviews/{session_id}/approve"),
        "app.certificates.service.decisions:approve_session",
    ),
    ("POST", "/api/v1/sessions/{session_id}/return"): Equivalent(
        ("POST", "/reviews/{session_id}/return"),
        "app.certificates.service.decisions:return_session",
    ),
    ("POST", "/api/v1/sessions/{session_id}/corrections"): Equivalent(
        ("POST", "/sessions/{session_id}/corrections"),
        "app.certificates.service.corrections:open_correction",
    ),
    ("POST", "/api/v1/specifications"): Equivalent(
        ("POST", "/specifications"), "app.specifications.service:create_specification"
    ),
    ("PATCH", "/api/v1/specifications/{specification_id}"): Equivalent(
        ("POST", "/specifications/{specification_id}"),
        "app.specifications.service:update_specification",
    ),
    ("POST", "/api/v1/verify/{number}"): Equivalent(
        ("POST", "/verify/{number}"), "app.certificates.queries.verifications:digest_of"
    ),
}

MACHINE_ONLY: dict[tuple[str, str], str] = {
    ("POST", "/api/v1/reductions/fiducial"): (
        "a stateless reduction: readings in, ϑ and its uncertainty out, nothing stored or "
        "audited. It serves programs that check their own numbers against the lab's; a "
        "person reduces readings by entering them in a session, whose pages reduce them "
        "as they are typed (the live preview)."
    ),
    ("POST", "/api/v1/reductions/horizon"): (
        "a stateless reduction of a whole flight file sent as JSON (up to 256 MiB), "
        "nothing stored or audited: for programs of the survey company. A person imports "
        "the flight file on the camera's horizon page, which stores and reduces it."
    ),
}
