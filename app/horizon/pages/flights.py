"""A flight in the browser: its page with one result set (the attitude plot, the
summary, the exposures), the plot alone as an image, and the search
across camera bodies.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import Query, Request
from fastapi.responses import HTMLResponse, Response
from markupsafe import Markup

from app import display  # noqa: F401  (registers the template filters)
from app.auth.dependencies import Viewer
from app.auth.principal import Principal
from app.deps import Db
from app.errors import NotFound
from app.horizon import flight_series
from app.horizon.models.flights import HorizonFlight, HorizonReduction
from app.horizon.pages import flight_plot, forms, plots
from app.horizon.queries import exposures, flights, search
from app.horizon.queries.series import load_series
from app.horizon.service import jobs, mount_reviews, reduction_jobs, reports, result_sets
from app.horizon.service.cameras import camera_body
from app.pagination import Offset, PathId
from app.routing import api_router
from app.schemas import IdentifierText, Text
from app.web import render

router = api_router(include_in_schema=False)

RESULTS_PER_PAGE = 100
# The tolerance a plot marks, in degrees of tilt.
TiltToleranceDeg = Annotated[float, Query(gt=0, le=45)]


@dataclass(frozen=True)
class FlightView:
    """What the flight page was asked to show: the plot's range, cameras and tolerance,
    and the exposures' filter."""

    offset: int = 0
    set_: int | None = None
    first: int | None = None
    last: int | None = None
    cameras: bool = False
    tolerance_deg: float = flight_series.DEFAULT_TILT_TOLERANCE_DEG
    warning: str | None = None
    frame: str | None = None


def _attitude(
    db: Db, flight: HorizonFlight, reduction: HorizonReduction, view: FlightView
) -> tuple[flight_series.FlightSeries, str]:
    """The result set along the flight and its attitude plot (SVG) as ``view`` asks: the
    flight page and the plot's own image draw it the same way."""
    series = load_series(db, reduction, per_camera=view.cameras)
    image = flight_plot.flight_plot_svg(
        series,
        view.tolerance_deg,
        first=view.first,
        last=view.last,
        cameras=view.cameras,
        title=f"{flight.reference}: attitude",
    )
    return series, image


def flight_page_with(
    request: Request,
    db: Db,
    actor: Principal,
    flight_id: int,
    *,
    view: FlightView | None = None,
    reduced: bool = False,
    reduce_errors: Mapping[str, str] | None = None,
    reduce_values: Mapping[str, str] | None = None,
    report_error: str | None = None,
    password_errors: Mapping[int, str] | None = None,
    status_code: int = 200,
) -> HTMLResponse:
    view = view or FlightView()
    flight = flights.get_flight(db, flight_id)
    reduction = result_sets.get_result_set(db, flight_id, view.set_)
    newest = result_sets.newest_sequence(db, flight_id)
    report_list = [reports.read_report(db, r) for r in reports.list_reports(db, flight_id)]
    report_people: set[int | None] = {r.created_by_id for r in report_list}
    report_people |= {r.approved_by_id for r in report_list}
    listing = exposures.listing(
        db, flight, reduction, view.offset, RESULTS_PER_PAGE, view.warning, view.frame
    )
    context: dict[str, Any] = {
        "flight": flight,
        "camera": camera_body(db, flight.camera_id),
        "reduction": reduction,
        "newest_set": newest,
        "sets": result_sets.list_result_sets(db, flight_id),
        "set_query": ""
        if reduction is None or reduction.sequence == newest
        else f"&set={reduction.sequence}",
        "reduced": reduced,
        "reduce_errors": reduce_errors or {},
        "reduce_values": reduce_values or {},
        "reducing": [
            j
            for j in (reduction_jobs.read_job(r) for r in reduction_jobs.list_jobs(db, flight_id))
            if j.status in jobs.UNFINISHED
        ],
        "report_error": report_error,
        "password_errors": password_errors or {},
        "view": view,
        "listing": listing,
        "offset": listing.offset,
        "per_page": RESULTS_PER_PAGE,
        "advice": forms.WARNING_ADVICE,
        "rows": listing.rows,
        "reports": report_list,
        "people": mount_reviews.people(db, report_people),
    }
    if reduction is not None:
        s = flights.series(db, reduction)
        series, image = _attitude(db, flight, reduction, view)
        context |= {
            "changed_since": result_sets.changed_since(db, reduction),
            "flight_plot": Markup(image),
            "summary": flight_series.summarise(series, view.tolerance_deg),
            "disagreement_plot": Markup(
                plots.disagreement_svg(s.sequence, s.frames, s.disagreement_deg)
            ),
            "disagreement": flight_series.disagreement(s.disagreement_deg),
            "computed": sum(1 for v in s.roll_deg if v is not None),
            "warning_counts": flights.warning_counts(db, reduction),
            "per_camera": flights.per_camera_summary(db, reduction),
            "uncertainty": flights.uncertainty_summary(db, reduction),
        }
    return render(
        request,
        "horizon/flight.html",
        context,
        principal=actor,
        block="results",
        status_code=status_code,
    )


@router.get("/horizon/flights/{flight_id}")
def flight_page(
    request: Request,
    db: Db,
    actor: Viewer,
    flight_id: PathId,
    offset: Offset = 0,
    set_: Annotated[int | None, Query(alias="set", ge=1)] = None,
    reduced: bool = False,
    first: Annotated[int | None, Query(ge=1)] = None,
    last: Annotated[int | None, Query(ge=1)] = None,
    cameras: bool = False,
    tolerance_deg: TiltToleranceDeg = flight_series.DEFAULT_TILT_TOLERANCE_DEG,
    warning: Annotated[IdentifierText | None, Query(max_length=40)] = None,
    frame: Annotated[IdentifierText | None, Query(max_length=40)] = None,
) -> HTMLResponse:
    """The flight with one result set: the newest, or set N with ``?set=N``; the plot of
    exposures ``first`` … ``last``, with each camera's own traces with ``cameras``; the
    exposures with one ``warning``, or the page holding ``frame``."""
    view = FlightView(
        offset, set_, first, last, cameras, tolerance_deg, warning or None, frame or None
    )
    return flight_page_with(request, db, actor, flight_id, view=view, reduced=reduced)


@router.get("/horizon/flights/{flight_id}/plot.svg")
def flight_plot_image(
    db: Db,
    _: Viewer,
    flight_id: PathId,
    set_: Annotated[int | None, Query(alias="set", ge=1)] = None,
    first: Annotated[int | None, Query(ge=1)] = None,
    last: Annotated[int | None, Query(ge=1)] = None,
    cameras: bool = False,
    tolerance_deg: TiltToleranceDeg = flight_series.DEFAULT_TILT_TOLERANCE_DEG,
) -> Response:
    """The flight plot as an SVG image: exposures ``first`` … ``last`` (numbers in flight
    order), each camera's own roll and pitch with ``cameras``."""
    flight = flights.get_flight(db, flight_id)
    reduction = result_sets.get_result_set(db, flight_id, set_)
    if reduction is None:
        raise NotFound(f"{flight.reference} has no results to plot.")
    view = FlightView(
        set_=set_, first=first, last=last, cameras=cameras, tolerance_deg=tolerance_deg
    )
    image = _attitude(db, flight, reduction, view)[1]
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
    query, errors = search.parse(camera, customer, flown_from, flown_to, draft_report)
    found = [] if errors else search.search(db, query)
    return render(
        request,
        "horizon/flights.html",
        {"query": query, "errors": errors, "found": found, "limit": search.LIMIT},
        principal=actor,
        status_code=422 if errors else 200,
    )
