"""The review of flights in the browser: accepting mount calibrations, preparing and
approving reports, the flights' search, and the flight plot as an image. Forms post and
answer with a 303 redirect; a refusal re-renders the page with the reason beside the
button.

Approving a report and accepting or reinstating a mount calibration are signatures: each
asks for the reviewer's password (``app.auth.reauthentication``, throttled like sign-in);
a wrong one answers 422 naming the field, a throttled one 429 with Retry-After. The API
takes a token instead and refuses a signed-in browser (``review_api``)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Query, Request
from fastapi.responses import HTMLResponse, RedirectResponse, Response

from app.auth.dependencies import Reviewer, Technician, Viewer, client_address
from app.auth.principal import Principal
from app.auth.reauthentication import Reauthentication, confirm_password
from app.auth.throttle import policy_from
from app.deps import Db
from app.errors import Conflict, InvalidInput, NotFound, PermissionDenied
from app.forms import FormFields, discard_changes, validate
from app.horizon import flight_plot, flight_search, flight_series, mount_reviews, reports
from app.horizon.flights import get_flight
from app.horizon.pages import cameras_page, flight_page_with
from app.horizon.report_schemas import FlightReportCreate, MountReinstate
from app.horizon.result_sets import get_result_set
from app.pagination import PathId
from app.routing import api_router
from app.schemas import Text
from app.web import render

router = api_router(include_in_schema=False)

CALIBRATION = (
    "/cameras/{camera_id}/horizon/cameras/{horizon_camera_id}/calibrations/{calibration_id}"
)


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


def _refused_on_cameras_page(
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
        return _refused_on_cameras_page(request, db, actor, camera_id, calibration_id, refused)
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
        discard_changes(db)
        return cameras_page(
            request,
            db,
            actor,
            camera_id,
            review_errors={calibration_id: exc.detail},
            status_code=exc.status,
        )
    return RedirectResponse(
        f"/cameras/{camera_id}/horizon?saved=1#calibration-{calibration_id}", status_code=303
    )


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
    except InvalidInput:
        return cameras_page(
            request,
            db,
            actor,
            camera_id,
            review_errors={calibration_id: "say why it is made current again"},
            status_code=422,
        )
    refused = _password_refused(
        request,
        db,
        actor,
        fields.get("password", ""),
        "make the calibration current again",
        f"reinstate horizon_mount_calibration {calibration_id}",
    )
    if refused is not None:
        return _refused_on_cameras_page(request, db, actor, camera_id, calibration_id, refused)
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
        discard_changes(db)
        return cameras_page(
            request,
            db,
            actor,
            camera_id,
            review_errors={calibration_id: exc.detail},
            status_code=exc.status,
        )
    return RedirectResponse(
        f"/cameras/{camera_id}/horizon?saved=1#calibration-{calibration_id}", status_code=303
    )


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
        discard_changes(db)
        return flight_page_with(
            request, db, actor, flight_id, report_error=exc.detail, status_code=exc.status
        )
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
        discard_changes(db)
        return flight_page_with(
            request, db, actor, flight_id, report_error=exc.detail, status_code=exc.status
        )
    return RedirectResponse(
        f"/horizon/flights/{flight_id}?approved={number}#reports", status_code=303
    )


@router.get("/horizon/flights/{flight_id}/plot.svg")
def flight_plot_image(
    db: Db,
    _: Viewer,
    flight_id: PathId,
    set_: Annotated[int | None, Query(alias="set", ge=1)] = None,
    first: Annotated[int | None, Query(ge=1)] = None,
    last: Annotated[int | None, Query(ge=1)] = None,
    cameras: bool = False,
    tolerance_deg: Annotated[float, Query(gt=0, le=45)] = flight_series.DEFAULT_TILT_TOLERANCE_DEG,
) -> Response:
    """The flight plot as an SVG image: exposures ``first`` … ``last`` (numbers in flight
    order), each camera's own roll and pitch with ``cameras``."""
    flight = get_flight(db, flight_id)
    reduction = get_result_set(db, flight_id, set_)
    if reduction is None:
        raise NotFound(f"{flight.reference} has no results to plot.")
    series = flight_series.load_series(db, reduction, per_camera=cameras)
    image = flight_plot.flight_plot_svg(
        series,
        tolerance_deg,
        first=first,
        last=last,
        cameras=cameras,
        title=f"{flight.reference}: attitude",
    )
    return Response(image, media_type="image/svg+xml")


@router.get("/horizon/flights")
def flights_search(
    request: Request,
    db: Db,
    actor: Viewer,
    camera: Annotated[Text | None, Query(max_length=100)] = None,
    customer: Annotated[Text | None, Query(max_length=200)] = None,
    flown_from: Annotated[str | None, Query(max_length=10)] = None,
    flown_to: Annotated[str | None, Query(max_length=10)] = None,
    draft_report: bool = False,
) -> HTMLResponse:
    """Flights of every camera, newest first, found by camera, customer and date; with
    ``draft_report`` only those with a report awaiting approval."""
    query, errors = flight_search.parse(camera, customer, flown_from, flown_to, draft_report)
    found = [] if errors else flight_search.search(db, query)
    return render(
        request,
        "horizon/flights.html",
        {"query": query, "errors": errors, "found": found, "limit": flight_search.LIMIT},
        principal=actor,
        status_code=422 if errors else 200,
    )
