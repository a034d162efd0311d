"""The rows of a flight's exposures, points and results, written by bulk inserts
(app.horizon.service.bulk) a chunk at a time, in the caller's transaction: columns of numbers
in, as few statements as there are tables out.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sqlalchemy import Table
from sqlalchemy.orm import Session

from app.db import Base
from app.horizon.flight_csv import FlightFile
from app.horizon.models.cameras import HorizonCamera
from app.horizon.models.flights import (
    HorizonCameraResult,
    HorizonExposure,
    HorizonPoint,
    HorizonResult,
    HorizonResultWarning,
)
from app.horizon.service.bulk import allocate_ids, insert_rows
from app.reductions import horizon

FloatArray = NDArray[np.float64]
CAMERA_RESULT_COLUMNS = (
    "omega_exact_deg",
    "kappa_exact_deg",
    "omega_paper_deg",
    "kappa_paper_deg",
    "roll_deg",
    "pitch_deg",
    "residual_rms_arcsec",
    "consistency_chi2",
)
BUDGET_SOURCES = ("film", "mount", "focal_length", "height", "refraction")


def _nullable(values: FloatArray) -> list[float | None]:
    """NaN (not computed, not given) as NULL; vectorised, these are long columns."""
    empty = np.isnan(values)
    if not empty.any():
        out: list[float | None] = values.tolist()
        return out
    cells = values.astype(object)
    cells[empty] = None
    listed: list[float | None] = cells.tolist()
    return listed


def insert_result_rows(
    db: Session,
    reduction_id: int,
    used: Sequence[tuple[int, str]],
    exposure_ids: list[int],
    result: horizon.HorizonBatchResult,
) -> None:
    result_ids = _insert_results(db, reduction_id, exposure_ids, result)
    _insert_camera_results(db, result_ids, used, result)
    _insert_warnings(db, result_ids, result)


def _table(model: type[Base]) -> Table:
    table = model.__table__
    assert isinstance(table, Table)
    return table


def _insert_columns(
    db: Session,
    model: type[Base],
    columns: Mapping[str, Sequence[Any]],
    ids: Sequence[int] | None = None,
) -> None:
    """Insert the rows whose columns are given as equally long sequences; with ``ids``
    as their primary keys, else numbered by the database."""
    if ids is None:
        insert_rows(db, _table(model), list(columns), zip(*columns.values(), strict=True))
        return
    names = ["id", *columns]
    insert_rows(db, _table(model), names, zip(ids, *columns.values(), strict=True))


def insert_exposures(db: Session, flight_id: int, parsed: FlightFile, before: int = 0) -> list[int]:
    """``parsed``'s exposures, numbered on from the ``before`` already stored."""
    n = len(parsed)
    ids = allocate_ids(db, _table(HorizonExposure), n)
    columns: dict[str, Sequence[Any]] = {
        "flight_id": [flight_id] * n,
        "sequence": range(before + 1, before + n + 1),
        "frame_id": parsed.frames,
        "source_line": parsed.lines,
        "altitude": _nullable(parsed.altitude),
        "heading_deg": _nullable(parsed.heading_deg),
        "asp_kappa_deg": _nullable(parsed.asp_kappa_deg),
        "altitude_u": _nullable(parsed.altitude_u),
        # Through the driver, so as JSON text (the ORM reads it back as a dict).
        "extra": [json.dumps(e, ensure_ascii=False) for e in parsed.extra]
        if parsed.extra_columns
        else [None] * n,
    }
    _insert_columns(db, HorizonExposure, columns, ids)
    return ids


def insert_points(
    db: Session, parsed: FlightFile, cameras: Sequence[HorizonCamera], exposure_ids: list[int]
) -> None:
    by_label = {c.label: c.id for c in cameras}
    ids = np.asarray(exposure_ids)
    exposure_col: list[int] = []
    camera_col: list[int] = []
    index_col: list[int] = []
    x_col: list[float] = []
    y_col: list[float] = []
    for label, points in parsed.points_mm.items():
        exposure, index = np.nonzero(~np.isnan(points[:, :, 0]))
        exposure_col += ids[exposure].tolist()
        camera_col += [by_label[label]] * len(exposure)
        index_col += index.tolist()
        x_col += points[exposure, index, 0].tolist()
        y_col += points[exposure, index, 1].tolist()
    columns: dict[str, Sequence[Any]] = {
        "exposure_id": exposure_col,
        "horizon_camera_id": camera_col,
        "point_index": index_col,
        "x_mm": x_col,
        "y_mm": y_col,
    }
    _insert_columns(db, HorizonPoint, columns)


def _insert_results(
    db: Session, reduction_id: int, exposure_ids: list[int], result: horizon.HorizonBatchResult
) -> list[int]:
    n = len(exposure_ids)
    ids = allocate_ids(db, _table(HorizonResult), n)
    columns: dict[str, Sequence[Any]] = {
        "reduction_id": [reduction_id] * n,
        "exposure_id": exposure_ids,
        "roll_deg": _nullable(result.roll_deg),
        "pitch_deg": _nullable(result.pitch_deg),
        "tilt_deg": _nullable(result.tilt_deg),
        "vertical_x": _nullable(result.vertical[:, 0]),
        "vertical_y": _nullable(result.vertical[:, 1]),
        "vertical_z": _nullable(result.vertical[:, 2]),
        "roll_u_arcsec": _nullable(result.roll_u_arcsec),
        "pitch_u_arcsec": _nullable(result.pitch_u_arcsec),
        "asp_omega_deg": _nullable(result.asp_omega_deg),
        "asp_phi_deg": _nullable(result.asp_phi_deg),
        "asp_kappa_deg": _nullable(result.asp_kappa_deg),
        "disagreement_deg": _nullable(result.disagreement_deg),
        "residual_rms_arcsec": _nullable(result.residual_rms_arcsec),
        "dip_arcsec": _nullable(result.dip_arcsec),
        "dip_u_arcsec": _nullable(result.dip_u_arcsec),
        "dip_estimated": [bool(v) for v in result.dip_estimated.tolist()],
        "n_points": result.n_points.tolist(),
    }
    for source in BUDGET_SOURCES:
        columns[f"roll_u_{source}_arcsec"] = _nullable(result.budget_roll_arcsec[source])
        columns[f"pitch_u_{source}_arcsec"] = _nullable(result.budget_pitch_arcsec[source])
    _insert_columns(db, HorizonResult, columns, ids)
    return ids


def _insert_camera_results(
    db: Session,
    result_ids: list[int],
    used: Sequence[tuple[int, str]],
    result: horizon.HorizonBatchResult,
) -> None:
    columns: dict[str, list[Any]] = {
        name: []
        for name in (
            "result_id",
            "reduction_camera_id",
            "n_points",
            *CAMERA_RESULT_COLUMNS,
            "up_x",
            "up_y",
            "up_z",
        )
    }
    ids = np.asarray(result_ids)
    for camera_id, label in used:
        own = result.per_camera[label]
        present = np.flatnonzero(own.n_points > 0)
        columns["result_id"] += ids[present].tolist()
        columns["reduction_camera_id"] += [camera_id] * len(present)
        columns["n_points"] += own.n_points[present].tolist()
        for name in CAMERA_RESULT_COLUMNS:
            columns[name] += _nullable(getattr(own, name)[present])
        for k, axis in enumerate("xyz"):
            columns[f"up_{axis}"] += _nullable(own.up[present, k])
    _insert_columns(db, HorizonCameraResult, columns)


def _insert_warnings(
    db: Session, result_ids: list[int], result: horizon.HorizonBatchResult
) -> None:
    found = [
        (result_ids[i], str(w.code), w.camera, w.message)
        for i, warnings in enumerate(result.warnings)
        for w in warnings
    ]
    columns: dict[str, Sequence[Any]] = {
        "result_id": [f[0] for f in found],
        "code": [f[1] for f in found],
        "camera_label": [f[2] for f in found],
        "message": [f[3] for f in found],
    }
    _insert_columns(db, HorizonResultWarning, columns)
