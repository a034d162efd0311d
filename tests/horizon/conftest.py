"""Horizon records through the real app: helpers to register horizon cameras, write a
flight file from the independent forward model (tests/reductions/horizon_simulation.py),
import it and wait for the import to finish."""

from __future__ import annotations

import csv
import io
import math
import time
from typing import Any

import numpy as np

from app.auth.roles import Role
from tests.api.conftest import Lab, lab, sqlite_lab
from tests.pages.conftest import admin, page_lab, technician, viewer
from tests.reductions.horizon_simulation import (
    Flight,
    SimCamera,
    c_to_level,
    dip_rad,
    horizon_y,
    mount_axes,
)
from tests.reliability.conftest import live_server

# The fixtures this folder borrows from the API, page and reliability tests.
__all__ = ["admin", "lab", "live_server", "page_lab", "sqlite_lab", "technician", "viewer"]

ARCSEC = 3600.0
FORWARD_AFT = [
    SimCamera("forward", 100.0, 90.3, 0.5, -0.4),
    SimCamera("aft", 88.0, 269.6, -0.7, 0.6),
]


def register(lab: Lab, camera_id: int, cameras: list[SimCamera]) -> list[dict[str, Any]]:
    made = []
    for sim in cameras:
        response = lab.post(
            f"/api/v1/cameras/{camera_id}/horizon-cameras",
            {
                "label": sim.label,
                "serial": f"HC-{sim.label}",
                "focal_length_mm": sim.focal_length_mm,
                "mount_deg": {
                    "azimuth": sim.azimuth_deg,
                    "elevation": sim.elevation_deg,
                    "roll": sim.roll_deg,
                },
            },
        )
        assert response.status_code == 201, response.text
        made.append(response.json())
    return made


def _cell(value: float) -> str:
    return "" if math.isnan(value) else repr(float(value))


def flight_csv(
    flight: Flight,
    cameras: list[SimCamera],
    *,
    unit: str = "ft",
    heading: bool = True,
    comment: str | None = "# simulated flight",
) -> str:
    """The flight as a file of the documented format (frames F00001, F00002, …)."""
    n = len(flight.roll_deg)
    width = {c.label: flight.points_mm[c.label].shape[1] for c in cameras}
    header = ["frame", f"altitude_{unit}"] + (["heading_deg"] if heading else [])
    for c in cameras:
        for k in range(width[c.label]):
            header += [f"{c.label}.x{k + 1}_mm", f"{c.label}.y{k + 1}_mm"]
    out = io.StringIO()
    if comment:
        out.write(comment + "\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    altitude = flight.altitude_ft * (0.3048 if unit == "m" else 1.0)
    for i in range(n):
        row = [f"F{i + 1:05d}", _cell(altitude[i])]
        if heading:
            row.append(_cell(flight.heading_deg[i]))
        for c in cameras:
            for k in range(width[c.label]):
                x, y = flight.points_mm[c.label][i, k]
                row += [_cell(x), _cell(y)]
        writer.writerow(row)
    return out.getvalue()


def upload(
    lab: Lab,
    camera_id: int,
    content: str | bytes,
    *,
    role: Role = Role.TECHNICIAN,
    filename: str = "flight.csv",
    **fields: str,
) -> Any:
    data = {"flown_on": "2026-05-01", **fields}
    body = content.encode() if isinstance(content, str) else content
    return lab.client.post(
        f"/api/v1/cameras/{camera_id}/horizon-flights",
        headers=lab.auth(role),
        files={"file": (filename, body, "text/csv")},
        data=data,
    )


def wait_for(lab: Lab, location: str, timeout_s: float = 60.0) -> dict[str, Any]:
    """The import's final state (the import runs in a thread of the app)."""
    deadline = time.monotonic() + timeout_s
    while True:
        job: dict[str, Any] = lab.get(location).json()
        if job["status"] not in ("queued", "running"):
            return job
        if time.monotonic() > deadline:
            raise AssertionError(f"the import did not finish: {job}")
        time.sleep(0.05)


def import_flight(lab: Lab, camera_id: int, content: str, **fields: str) -> dict[str, Any]:
    response = upload(lab, camera_id, content, **fields)
    assert response.status_code == 202, response.text
    return wait_for(lab, response.headers["location"])


def stand(
    truth: SimCamera, k: int, rng: np.random.Generator, noise_mm: float = 0.0
) -> list[dict[str, Any]]:
    """A levelled stand set to k tilts; the horizon camera's two points on each."""
    roll = rng.uniform(-8.0, 8.0, k)
    pitch = rng.uniform(-8.0, 8.0, k)
    up_c = c_to_level(np.zeros(k), pitch, roll)[:, 2, :]
    u = up_c @ mount_axes(truth).T
    x = np.tile([-30.0, 0.0, 30.0], (k, 1))
    y = horizon_y(x, u[:, None, :], truth.focal_length_mm, dip_rad(np.full(k, 10_000.0))[:, None])
    x = x + rng.normal(0, noise_mm, x.shape) if noise_mm else x
    y = y + rng.normal(0, noise_mm, y.shape) if noise_mm else y
    return [
        {
            "id": f"S{i}",
            "altitude_ft": 10000.0,
            "roll_deg": float(roll[i]),
            "pitch_deg": float(pitch[i]),
            "points_mm": np.column_stack([x[i], y[i]]).tolist(),
        }
        for i in range(k)
    ]


def accept_calibration(lab: Lab, base: str, calibration_id: int) -> dict[str, Any]:
    """A second person (the reviewer) accepts a calibration: it becomes current."""
    response = lab.post(
        f"{base}/mount-calibrations/{calibration_id}/accept", {}, role=Role.REVIEWER
    )
    assert response.status_code == 200, response.text
    accepted: dict[str, Any] = response.json()
    return accepted


def _number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def as_spreadsheet(content: str, delimiter: str, decimal_comma: bool) -> str:
    """The comma file rewritten with another delimiter (and decimal commas), as a
    spreadsheet in a European locale saves it."""
    rows = list(csv.reader(io.StringIO(content)))
    out = io.StringIO()
    writer = csv.writer(out, delimiter=delimiter, lineterminator="\r\n")
    for row in rows:
        if row and row[0].startswith("#"):
            out.write(row[0] + "\r\n")
            continue
        writer.writerow([c.replace(".", ",") if decimal_comma and _number(c) else c for c in row])
    return out.getvalue()


def reduce_again(lab: Lab, flight_id: int, body: dict[str, Any]) -> dict[str, Any]:
    """Reduce a stored flight again (the job runs in a thread of the app) and wait for
    it: the job's final state, with the new set's number (``set``) if it succeeded."""
    response = lab.post(f"/api/v1/horizon-flights/{flight_id}/reductions", body)
    assert response.status_code == 202, response.text
    assert response.json()["status"] == "queued"
    return wait_for(lab, response.headers["location"])


def reduced_set(lab: Lab, flight_id: int, body: dict[str, Any]) -> dict[str, Any]:
    """The new result set of a re-reduction that must succeed, as the API lists it."""
    job = reduce_again(lab, flight_id, body)
    assert job["status"] == "succeeded", job
    sets = lab.get(f"/api/v1/horizon-flights/{flight_id}/reductions").json()["items"]
    made: dict[str, Any] = next(s for s in sets if s["id"] == job["reduction_id"])
    assert made["sequence"] == job["set"]
    return made
