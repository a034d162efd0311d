"""REST routes of a flight's review: reports for the customer (prepared by a technician,
approved by a second person, as PDF and CSV) and mount calibrations' acceptance."""

from __future__ import annotations

from typing import Any

from fastapi import Request, Response, status

from app.auth.dependencies import Reviewer, Technician, Viewer
from app.auth.principal import Principal
from app.deps import Db
from app.errors import PermissionDenied
from app.horizon.pages import report_document
from app.horizon.schemas.cameras import HorizonCameraRead, MountCalibrationRead
from app.horizon.schemas.reviews import (
    FlightReportApprove,
    FlightReportCreate,
    FlightReportList,
    FlightReportRead,
    MountAcceptanceCreate,
    MountReinstate,
)
from app.horizon.service import cameras, mount_reviews, mounts, reports
from app.laboratory.service import effective_laboratory
from app.pagination import PathId
from app.routing import api_router

router = api_router(prefix="/api/v1", tags=["horizon"])

CALIBRATION = "/cameras/{camera_id}/horizon-cameras/{horizon_camera_id}/mount-calibrations"
REPORTS = "/horizon-flights/{flight_id}/reports"


def _require_token(actor: Principal, where: str, what: str) -> None:
    """A signature in the browser is given on its page, with the reviewer's password; the
    API signs with a token, its own proof of who acts. A signed-in browser is refused here
    (403), so that a page's script or a forged request cannot sign without the password."""
    if actor.via == "cookie":
        raise PermissionDenied(
            f"In the browser, {what} on {where}, which asks for your password; the API "
            f"{what}s with a token."
        )


def _responses(media_type: str) -> dict[int | str, dict[str, Any]]:
    return {
        200: {
            "description": "The report as it stands (marked DRAFT until approved).",
            "content": {media_type: {"schema": {"type": "string", "format": "binary"}}},
        }
    }


@router.post(f"{CALIBRATION}/{{calibration_id}}/accept")
def accept_mount_calibration(
    camera_id: PathId,
    horizon_camera_id: PathId,
    calibration_id: PathId,
    data: MountAcceptanceCreate,
    db: Db,
    actor: Reviewer,
) -> MountCalibrationRead:
    """Accept a mount calibration someone else made: it becomes the camera's mount (a new
    revision of the camera). Whoever made it cannot accept it.

    With a token; in a browser on the camera's horizon page, which asks for the reviewer's
    password (a signed-in browser session is refused here, 403)."""
    _require_token(actor, f"the camera's horizon page (/cameras/{camera_id}/horizon)", "accept")
    acceptance = mount_reviews.accept_mount_calibration(
        db, actor, camera_id, horizon_camera_id, calibration_id, data.comment
    )
    record = mounts.get_mount_calibration(db, camera_id, horizon_camera_id, calibration_id)
    return mounts.read_mount_calibration(record, record.id, acceptance)


@router.post(f"{CALIBRATION}/{{calibration_id}}/reinstate")
def reinstate_mount_calibration(
    camera_id: PathId,
    horizon_camera_id: PathId,
    calibration_id: PathId,
    data: MountReinstate,
    db: Db,
    actor: Reviewer,
) -> HorizonCameraRead:
    """Make an earlier accepted calibration the camera's mount again, saying why. With a
    token; in a browser on the camera's horizon page, with the reviewer's password (403
    here)."""
    _require_token(actor, f"the camera's horizon page (/cameras/{camera_id}/horizon)", "reinstate")
    camera = mount_reviews.reinstate_mount_calibration(
        db, actor, camera_id, horizon_camera_id, calibration_id, data.reason
    )
    return cameras.read_horizon_camera(camera)


@router.post(REPORTS, status_code=status.HTTP_201_CREATED)
def create_flight_report(
    flight_id: PathId, data: FlightReportCreate, db: Db, actor: Technician
) -> FlightReportRead:
    """Prepare a report of a result set (the newest unless ``set`` names one). It is a
    draft, marked so on every page, until a second person approves it."""
    return reports.read_report(db, reports.create_report(db, actor, flight_id, data))


@router.get(REPORTS)
def list_flight_reports(flight_id: PathId, db: Db, _: Viewer) -> FlightReportList:
    items = [reports.read_report(db, r) for r in reports.list_reports(db, flight_id)]
    return FlightReportList(items=items)


@router.get(f"{REPORTS}/{{number}}")
def get_flight_report(flight_id: PathId, number: PathId, db: Db, _: Viewer) -> FlightReportRead:
    return reports.read_report(db, reports.get_report(db, flight_id, number))


@router.post(f"{REPORTS}/{{number}}/approve")
def approve_flight_report(
    flight_id: PathId, number: PathId, data: FlightReportApprove, db: Db, actor: Reviewer
) -> FlightReportRead:
    """Approve a draft report. Whoever imported the flight, reduced the reported set or
    prepared the report cannot approve it.

    With a token; in a browser on the flight's page, which asks for the reviewer's
    password (a signed-in browser session is refused here, 403)."""
    _require_token(actor, f"the flight's page (/horizon/flights/{flight_id})", "approve")
    report = reports.approve_report(db, actor, flight_id, number, data.comment)
    return reports.read_report(db, report)


@router.get(
    f"{REPORTS}/{{number}}/pdf", response_class=Response, responses=_responses("application/pdf")
)
def flight_report_pdf(
    flight_id: PathId, number: PathId, request: Request, db: Db, _: Viewer
) -> Response:
    report = reports.get_report(db, flight_id, number)
    lab = effective_laboratory(db, request.app.state.settings)
    content = report_document.report_content(db, report, lab.name, lab.address)
    pdf = report_document.render_pdf(content)
    name = report_document.filename(report, "pdf")
    return Response(
        pdf.data,
        media_type="application/pdf",
        headers={"Content-Disposition": f'attachment; filename="{name}"'},
    )


@router.get(f"{REPORTS}/{{number}}/csv", response_class=Response, responses=_responses("text/csv"))
def flight_report_csv(flight_id: PathId, number: PathId, db: Db, _: Viewer) -> Response:
    report = reports.get_report(db, flight_id, number)
    name = report_document.filename(report, "csv")
    return Response(
        report_document.report_csv(db, report),
        media_type="text/csv; charset=utf-8",
        headers={"Content-Disposition": f'attachment; filename="{name}"'},
    )
