"""Frame labels that a spreadsheet would run as formulas reach the results CSV as text,
and the figures beside them stay numbers — on SQLite and PostgreSQL."""

from __future__ import annotations

import csv
import io

import numpy as np

from tests.api.conftest import Lab
from tests.horizon.conftest import FORWARD_AFT, flight_csv, import_flight, register
from tests.reductions.horizon_simulation import simulate_flight

LABELS = ['=HYPERLINK("http://evil.test","open")', "+cmd|' /C calc'!A0", "@SUM(1)", "-2+3"]


def test_formula_frame_labels_are_neutralised(lab: Lab) -> None:
    flight = simulate_flight(np.random.default_rng(7), len(LABELS), FORWARD_AFT, points=(2, 3))
    rows = list(csv.reader(io.StringIO(flight_csv(flight, FORWARD_AFT, comment=None))))
    for row, label in zip(rows[1:], LABELS, strict=True):
        row[0] = label
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows(rows)
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    job = import_flight(lab, camera["id"], out.getvalue())
    assert job["status"] == "succeeded", job
    text = lab.get(f"/api/v1/horizon-flights/{job['flight_id']}/results.csv").text
    results = list(csv.DictReader(io.StringIO(text)))
    assert [r["frame"] for r in results] == ["'" + label for label in LABELS]
    assert all(float(r["roll_deg"]) == float(r["roll_deg"]) for r in results)
    assert any(r["roll_deg"].startswith("-") for r in results) or any(
        r["pitch_deg"].startswith("-") for r in results
    )
