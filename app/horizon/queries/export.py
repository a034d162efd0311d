"""A flight's results as CSV: one row per exposure, every figure at full precision."""

from __future__ import annotations

import io
from typing import Any

from sqlalchemy.orm import Session

from app.horizon.models.flights import HorizonFlight, HorizonReduction
from app.horizon.queries.flights import CAMERA_COLUMNS, RESULT_COLUMNS, exposures
from app.reductions.horizon_records import BUDGET_SOURCES
from app.spreadsheet_csv import SpreadsheetWriter

# Exposures read per query: bounded memory per step, few round trips.
CHUNK = 5000
# The CSV's columns are the JSON results' fields, in the same order.
EXPOSURE_FIELDS = RESULT_COLUMNS
CAMERA_FIELDS = CAMERA_COLUMNS


def _number(value: float | None) -> str:
    # repr: the shortest text that reads back as the same double.
    return "" if value is None else repr(value)


BUDGET_FIELDS = tuple(
    f"{angle}_u_{source}_arcsec" for source in BUDGET_SOURCES for angle in ("roll", "pitch")
)


def header(flight: HorizonFlight, labels: list[str]) -> list[str]:
    return [
        "frame",
        *(flight.extra_columns or []),
        f"altitude_{flight.altitude_unit}",
        "heading_deg",
        "asp_kappa_given_deg",
        *EXPOSURE_FIELDS[:3],
        "vertical_x",
        "vertical_y",
        "vertical_z",
        *EXPOSURE_FIELDS[3:],
        "dip_estimated",
        *BUDGET_FIELDS,
        "roll_expanded_arcsec",
        "pitch_expanded_arcsec",
        "coverage_factor",
        *[f"{label}.{name}" for label in labels for name in CAMERA_FIELDS],
        "warnings",
        "algorithm_version",
    ]


def row(flight: HorizonFlight, item: dict[str, Any], labels: list[str], version: str) -> list[str]:
    """One exposure (as app.horizon.queries.flights.exposures gives it) as CSV cells."""
    altitude = item[f"altitude_{flight.altitude_unit}"]
    out = [item["id"], *(item["extra"].get(n, "") for n in flight.extra_columns or [])]
    out += [_number(altitude), _number(item["heading_deg"])]
    out.append(_number(item["asp_kappa_deg"]))
    result = item["result"]
    if result is None:
        return out + [""] * (len(header(flight, labels)) - len(out) - 1) + [version]
    vertical = result["vertical"] or [None, None, None]
    out += [_number(result[name]) for name in EXPOSURE_FIELDS[:3]]
    out += [_number(v) for v in vertical]
    out += [_number(result[name]) for name in EXPOSURE_FIELDS[3:]]
    out.append("true" if result["dip_estimated"] else "false")
    budget = result.get("uncertainty")
    if budget is None:
        out += [""] * (len(BUDGET_FIELDS) + 3)
    else:
        lines = {line["source"]: line for line in budget["lines"]}
        for source in BUDGET_SOURCES:
            out += [_number(lines[source][f"{angle}_arcsec"]) for angle in ("roll", "pitch")]
        out += [_number(budget["roll_expanded_arcsec"]), _number(budget["pitch_expanded_arcsec"])]
        out.append(_number(budget["coverage_factor"]))
    for label in labels:
        own = result["per_camera"].get(label)
        out += [_number(None if own is None else own[name]) for name in CAMERA_FIELDS]
    warnings = result["warnings"]
    out.append(
        ";".join(f"{w['code']}({w['camera']})" if w["camera"] else w["code"] for w in warnings)
    )
    out.append(version)
    return out


def results_csv(db: Session, flight: HorizonFlight, reduction: HorizonReduction | None) -> str:
    labels = [] if reduction is None else [c.label for c in reduction.cameras]
    version = "" if reduction is None else reduction.algorithm_version
    buffer = io.StringIO()
    writer = SpreadsheetWriter(buffer, lineterminator="\n")
    writer.writerow(header(flight, labels))
    for first in range(1, flight.exposure_count + 1, CHUNK):
        for item in exposures(db, flight, reduction, first, first + CHUNK - 1):
            writer.writerow(row(flight, item, labels, version))
    return buffer.getvalue()
