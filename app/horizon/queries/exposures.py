"""The exposures table of a flight page: a page of the flight in order, the exposures
with one warning, or the page that holds a given frame."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.horizon.models.flights import (
    HorizonExposure,
    HorizonFlight,
    HorizonReduction,
    HorizonResult,
    HorizonResultWarning,
)
from app.horizon.queries.flights import exposures


@dataclass(frozen=True)
class Listing:
    rows: list[dict[str, Any]]
    offset: int
    total: int
    warning: str | None
    frame: str | None
    frame_error: str | None


def _warned_sequences(db: Session, reduction: HorizonReduction, code: str) -> list[int]:
    return list(
        db.scalars(
            select(HorizonExposure.sequence)
            .join(HorizonResult, HorizonResult.exposure_id == HorizonExposure.id)
            .join(HorizonResultWarning, HorizonResultWarning.result_id == HorizonResult.id)
            .where(HorizonResult.reduction_id == reduction.id, HorizonResultWarning.code == code)
            .distinct()
            .order_by(HorizonExposure.sequence)
        )
    )


def _runs(sequences: list[int]) -> list[tuple[int, int]]:
    runs: list[tuple[int, int]] = []
    for s in sequences:
        if runs and s == runs[-1][1] + 1:
            runs[-1] = (runs[-1][0], s)
        else:
            runs.append((s, s))
    return runs


def listing(
    db: Session,
    flight: HorizonFlight,
    reduction: HorizonReduction | None,
    offset: int,
    per_page: int,
    warning: str | None,
    frame: str | None,
) -> Listing:
    frame_error = None
    if frame:
        sequence = db.scalar(
            select(HorizonExposure.sequence).where(
                HorizonExposure.flight_id == flight.id, HorizonExposure.frame_id == frame
            )
        )
        if sequence is None:
            frame_error = f"this flight has no frame {frame!r}"
        else:
            warning = None
            offset = (sequence - 1) // per_page * per_page
    if warning and reduction is not None:
        sequences = _warned_sequences(db, reduction, warning)
        offset = max(0, min(offset, max(len(sequences) - 1, 0)))
        wanted = sequences[offset : offset + per_page]
        rows: list[dict[str, Any]] = []
        for first, last in _runs(wanted):
            rows += exposures(db, flight, reduction, first, last)
        return Listing(rows, offset, len(sequences), warning, frame, frame_error)
    offset = max(0, min(offset, max(flight.exposure_count - 1, 0)))
    rows = exposures(db, flight, reduction, offset + 1, offset + per_page)
    return Listing(rows, offset, flight.exposure_count, None, frame, frame_error)
