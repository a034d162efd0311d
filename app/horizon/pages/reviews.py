"""The review of flights in the browser: accepting mount calibrations (or making an
earlier one current again), preparing and approving reports. Forms post and answer with
a 303 redirect; a refusal re-renders the page with the reason beside the button.

Approving a report and accepting or reinstating a mount calibration are signatures: each
asks for the reviewer's password (``app.auth.reauthentication``, throttled like sign-in);
a wrong one answers 422 naming the field, a throttled one 429 with Retry-After. The API
takes a token instead and refuses a signed-in browser (``app.horizon.api.reviews``)."""

from __future__ import annotations

from fastapi import Request
from fastapi.responses import RedirectResponse, Response

from app.auth.dependencies import Reviewer, Technician, client_address
from app.auth.principal import Principal
from app.auth.reauthentication import Reauthentication, confirm_password
from app.auth.throttle import policy_from
from app.deps import Db
from app.errors import Conflict, DomainError, InvalidInput, PermissionDenied
from app.forms import FormFields, discard_changes, validate
from app.horizon.pages.cameras import cameras_page
from app.horizon.pages.flights import flight_page_with
from app.horizon.schemas.reviews import FlightReportCreate, MountReinstate
from app.horizon.service import mount_reviews, reports
from app.pagination import PathId
from app.routing import api_router

router = api_router(include_in_schema=False)

CALIBRATION = (
    "/cameras/{camera_id}/horizon/cameras/{horizon_camera_id}/calibrations/{calibration_id}"
)


def _mount_refused(
    request: Request,
    db: Db,
    actor: Principal,
    camera_id: int,
    calibration_id: int,
    exc: DomainError,
    message: str,
) -> Response:
    """The horizon cameras' page again, saying beside the calibration why not."""
    discard_changes(db)
    errors = {calibration_id: message}
    return cameras_page(request, db, actor, camera_id, review_errors=errors, status_code=exc.status)


def _password_refused(
    request: Request, db: Db, actor: Principal, password: str, what: str, purpose: str
) -> Reauthentication | None:
    """None when ``password`` is the actor's; else the refusal to show at the field. The
    attempt it records must commit: the caller answers with its page, not by raising."""
    if not password:
        return Reauthentication(f"Enter your password to {what}.")
    checked = confirm_password(
        db,
        actor,
        password,
        client_address(request),
        policy=policy_from(request.app.state.settings),
        purpose=purpose,
    )
    return None if checked.ok else checked


def _password_refused_on_cameras_page(
    request: Request,
    db: Db,
    actor: Principal,
    camera_id: int,
    calibration_id: int,
    refused: Reauthentication,
) -> Response:
    page = cameras_page(
        request,
        db,
        actor,
        camera_id,
        password_errors={calibration_id: refused.error or ""},
        status_code=refused.status_code,
    )
    page.headers.update(refused.headers)
    return page


def _mount_decided(camera_id: int, calibration_id: int) -> Response:
    return RedirectResponse(
        f"/cameras/{camera_id}/horizon?saved=1#calibration-{calibration_id}", status_code=303
    )


def _report_refused(
    request: Request, db: Db, actor: Principal, flight_id: int, exc: DomainError
) -> Response:
    """The flight's page again, saying beside its reports why not."""
    discard_changes(db)
    return flight_page_with(
        request, db, actor, flight_id, report_error=exc.detail, status_code=exc.status
    )


@router.post(f"{CALIBRATION}/accept")
def accept_mount_calibration(
    request: Request,
    db: Db,
    actor: Reviewer,
    camera_id: PathId,
    horizon_camera_id: PathId,
    calibration_id: PathId,
    fields: FormFields,
) -> Response:
    refused = _password_refused(
        request,
        db,
        actor,
        fields.get("password", ""),
        "accept the calibration",
        f"accept horizon_mount_calibration {calibration_id}",
    )
    if refused is not None:
        return _password_refused_on_cameras_page(
            request, db, actor, camera_id, calibration_id, refused
        )
    try:
        mount_reviews.accept_mount_calibration(
            db,
            actor,
            camera_id,
            horizon_camera_id,
            calibration_id,
            fields.get("comment", ""),
            signed_with_password=True,
        )
    except (PermissionDenied, Conflict) as exc:
        return _mount_refused(request, db, actor, camera_id, calibration_id, exc, exc.detail)
    return _mount_decided(camera_id, calibration_id)


@router.post(f"{CALIBRATION}/reinstate")
def reinstate_mount_calibration(
    request: Request,
    db: Db,
    actor: Reviewer,
    camera_id: PathId,
    horizon_camera_id: PathId,
    calibration_id: PathId,
    fields: FormFields,
) -> Response:
    try:
        data = validate(MountReinstate, {"reason": fields.get("reason", "")})
    except InvalidInput as exc:
        message = "say why it is made current again"
        return _mount_refused(request, db, actor, camera_id, calibration_id, exc, message)
    refused = _password_refused(
        request,
        db,
        actor,
        fields.get("password", ""),
        "make the calibration current again",
        f"reinstate horizon_mount_calibration {calibration_id}",
    )
    if refused is not None:
        return _password_refused_on_cameras_page(
            request, db, actor, camera_id, calibration_id, refused
        )
    try:
        mount_reviews.reinstate_mount_calibration(
            db,
            actor,
            camera_id,
            horizon_camera_id,
            calibration_id,
            data.reason,
            signed_with_password=True,
        )
    except Conflict as exc:
        return _mount_refused(request, db, actor, camera_id, calibration_id, exc, exc.detail)
    return _mount_decided(camera_id, calibration_id)


@router.post("/horizon/flights/{flight_id}/reports")
def create_flight_report(
    request: Request, db: Db, actor: Technician, flight_id: PathId, fields: FormFields
) -> Response:
    try:
        data = validate(
            FlightReportCreate,
            {
                k: v
                for k, v in {
                    "set": fields.get("set") or None,
                    "tilt_tolerance_deg": fields.get("tilt_tolerance_deg") or None,
                    "notes": fields.get("notes", ""),
                }.items()
                if v is not None
            },
        )
        report = reports.create_report(db, actor, flight_id, data)
    except (InvalidInput, Conflict) as exc:
        return _report_refused(request, db, actor, flight_id, exc)
    return RedirectResponse(
        f"/horizon/flights/{flight_id}?report={report.sequence}#reports", status_code=303
    )


@router.post("/horizon/flights/{flight_id}/reports/{number}/approve")
def approve_flight_report(
    request: Request,
    db: Db,
    actor: Reviewer,
    flight_id: PathId,
    number: PathId,
    fields: FormFields,
) -> Response:
    refused = _password_refused(
        request,
        db,
        actor,
        fields.get("password", ""),
        "approve the report",
        f"approve horizon_flight_report {flight_id}/{number}",
    )
    if refused is not None:
        page = flight_page_with(
            request,
            db,
            actor,
            flight_id,
            password_errors={number: refused.error or ""},
            status_code=refused.status_code,
        )
        page.headers.update(refused.headers)
        return page
    try:
        reports.approve_report(
            db, actor, flight_id, number, fields.get("comment", ""), signed_with_password=True
        )
    except (PermissionDenied, Conflict) as exc:
        return _report_refused(request, db, actor, flight_id, exc)
    return RedirectResponse(
        f"/horizon/flights/{flight_id}?approved={number}#reports", status_code=303
    )
