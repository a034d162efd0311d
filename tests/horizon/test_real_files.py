"""Flight files as real spreadsheets write them, through the import API on SQLite and
PostgreSQL: semicolons with decimal commas, tabs, extra columns kept as each exposure's
metadata, every error of a file in one pass, and the height uncertainty in the budget."""

from __future__ import annotations

import csv
import io

import numpy as np

from app.auth.roles import Role
from app.horizon.queries import flights
from tests.api.conftest import Lab
from tests.horizon.conftest import (
    FORWARD_AFT,
    as_spreadsheet,
    flight_csv,
    import_flight,
    register,
)
from tests.reductions.horizon_simulation import simulate_flight


def _with_extra_columns(content: str) -> str:
    """time, strip and photo columns added between the others, as a logger writes them."""
    lines = content.splitlines()
    out = []
    for line in lines:
        if line.startswith("#"):
            out.append(line)
        elif line.startswith("frame"):
            out.append("time," + line + ",strip,photo no")
        else:
            i = len(out)
            out.append(f"10:{i // 60:02d}:{i % 60:02d}," + line + f",S{1 + i // 10},{100 + i}")
    return "\n".join(out) + "\n"


def _results(lab: Lab, flight_id: int) -> list[dict[str, object]]:
    items: list[dict[str, object]] = lab.get(f"/api/v1/horizon-flights/{flight_id}/results").json()[
        "items"
    ]
    return items


def test_semicolons_with_decimal_commas_and_tabs_read_as_commas_do(lab: Lab) -> None:
    rng = np.random.default_rng(4)
    flight = simulate_flight(rng, 25, FORWARD_AFT, points=(2, 3), noise_mm=0.002)
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    plain = flight_csv(flight, FORWARD_AFT, unit="m")
    reference = _results(lab, import_flight(lab, camera["id"], plain)["flight_id"])
    for delimiter, comma in ((";", True), ("\t", False), (";", False)):
        content = as_spreadsheet(plain, delimiter, comma)
        job = import_flight(lab, camera["id"], content, allow_duplicate="true")
        assert job["status"] == "succeeded", job["errors"]
        items = _results(lab, job["flight_id"])
        assert [e["result"] for e in items] == [e["result"] for e in reference]
        assert [e["points_mm"] for e in items] == [e["points_mm"] for e in reference]


def test_a_semicolon_file_that_mixes_decimal_marks_says_what_it_found(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = (
        "frame;altitude_ft;forward.x1_mm;forward.y1_mm;forward.x2_mm;forward.y2_mm\r\n"
        "A1;10000;-25;1,039217;25;0,091212\r\n"
        "A2;10000;-25;1,039217;25;0.091212\r\n"
    )
    job = import_flight(lab, camera["id"], content)
    assert job["status"] == "failed"
    # Mixed marks: the file is read with decimal points, and the commas are named.
    assert (job["errors"][0]["line"], job["errors"][0]["column"]) == (2, 4)
    assert "use a point for decimals" in job["errors"][0]["message"]
    one_column = "frame|altitude_ft|forward.x1_mm\nA1|1|2\n"
    job = import_flight(lab, camera["id"], one_column)
    assert "read as comma-separated, decimal points" in job["errors"][0]["message"]


def test_extra_columns_are_kept_shown_and_exported(lab: Lab) -> None:
    rng = np.random.default_rng(6)
    flight = simulate_flight(rng, 12, FORWARD_AFT, points=(2, 2))
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = _with_extra_columns(flight_csv(flight, FORWARD_AFT, comment=None))
    job = import_flight(lab, camera["id"], as_spreadsheet(content, ";", True))
    assert job["status"] == "succeeded", job["errors"]
    record = lab.get(f"/api/v1/horizon-flights/{job['flight_id']}").json()
    assert record["extra_columns"] == ["time", "strip", "photo no"]
    assert record["time_column"] == "time"
    items = _results(lab, job["flight_id"])
    assert items[0]["extra"] == {"time": "10:00:01", "strip": "S1", "photo no": "101"}
    assert items[11]["extra"]["strip"] == "S2"
    csv_text = lab.get(f"/api/v1/horizon-flights/{job['flight_id']}/results.csv").text
    header = next(csv.reader(io.StringIO(csv_text)))
    assert {"time", "strip", "photo no"} <= set(header)
    page = lab.client.get(
        f"/horizon/flights/{job['flight_id']}", headers=lab.auth(Role.VIEWER)
    ).text
    assert "10:00:01" in page and "photo no" in page


def test_every_error_of_a_file_in_one_pass_capped_with_a_count(lab: Lab) -> None:
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    rows = ["frame;altitude_ft;forward.x1_mm;forward.y1_mm;forward.x2_mm;forward.y2_mm"]
    for i in range(40):
        rows.append(f"A{i};10000;-25;1,0x;25;0,09")  # unreadable
        rows.append(f"B{i};10000;-25;1,03;;")  # one point only
    job = import_flight(lab, camera["id"], "\n".join(rows) + "\n")
    assert job["status"] == "failed"
    assert job["error_count"] == 80
    assert len(job["errors"]) == 50
    kinds = {e["message"].split(" ")[0] for e in job["errors"]}
    assert any("at least 2 horizon points" in e["message"] for e in job["errors"])
    assert any("is not a number" in e["message"] for e in job["errors"])
    assert kinds
    page = lab.client.get(f"/horizon/imports/{job['id']}", headers=lab.auth(Role.VIEWER)).text
    assert "and 30 more" in page


def test_a_height_uncertainty_column_reaches_the_budget(lab: Lab) -> None:
    rng = np.random.default_rng(9)
    flight = simulate_flight(rng, 8, FORWARD_AFT, points=(2, 2))
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    lines = flight_csv(flight, FORWARD_AFT, comment=None).splitlines()
    lines = [lines[0] + ",altitude_u_ft"] + [line + ",100" for line in lines[1:]]
    job = import_flight(lab, camera["id"], "\n".join(lines) + "\n")
    assert job["status"] == "succeeded", job["errors"]
    items = _results(lab, job["flight_id"])
    assert items[0]["altitude_u_ft"] == 100.0
    result = items[0]["result"]
    assert isinstance(result, dict)
    lines_by_source = {line["source"]: line for line in result["uncertainty"]["lines"]}
    assert lines_by_source["height"]["stated"] is True
    assert lines_by_source["height"]["pitch_arcsec"] > 0.0
    assert lines_by_source["mount"]["stated"] is False
    assert result["uncertainty"]["coverage_factor"] == 2.0
    assert result["uncertainty"]["roll_expanded_arcsec"] == 2.0 * result["roll_u_arcsec"]


def test_the_time_column_is_there_for_a_plot(lab: Lab) -> None:
    rng = np.random.default_rng(7)
    flight = simulate_flight(rng, 5, FORWARD_AFT, points=(2, 2))
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    content = _with_extra_columns(flight_csv(flight, FORWARD_AFT, comment=None))
    job = import_flight(lab, camera["id"], content)
    with lab.database.transaction(write=False) as db:
        times = flights.exposure_times(db, flights.get_flight(db, job["flight_id"]))
    assert times == [f"10:00:0{i}" for i in range(1, 6)]


def test_a_flight_with_times_is_plotted_along_time(lab: Lab) -> None:
    rng = np.random.default_rng(8)
    flight = simulate_flight(rng, 5, FORWARD_AFT, points=(2, 2))
    camera = lab.camera()
    register(lab, camera["id"], FORWARD_AFT)
    timed = import_flight(
        lab, camera["id"], _with_extra_columns(flight_csv(flight, FORWARD_AFT, comment=None))
    )
    untimed = import_flight(
        lab, camera["id"], flight_csv(flight, FORWARD_AFT, comment=None), allow_duplicate="true"
    )
    plots = {
        name: lab.client.get(
            f"/horizon/flights/{job['flight_id']}/plot.svg", headers=lab.auth(Role.VIEWER)
        )
        for name, job in (("timed", timed), ("untimed", untimed))
    }
    assert plots["timed"].status_code == 200, plots["timed"].text
    assert "time since the first exposure (s)" in plots["timed"].text
    assert "exposures in flight order" in plots["untimed"].text


def test_times_read_as_seconds_from_the_first_exposure() -> None:
    from app.horizon.flight_series import seconds_along

    assert seconds_along(["10:00:01", "10:00:02.5", "10:01:00"]).tolist() == [0.0, 1.5, 59.0]
    # Past midnight a time of day starts again from zero.
    assert seconds_along(["23:59:59", "00:00:01"]).tolist() == [0.0, 2.0]
    assert seconds_along(["12,5", "13,0"]).tolist() == [0.0, 0.5]
    iso = seconds_along(["2026-06-01T10:00:00Z", "2026-06-01T10:00:03+00:00"])
    assert iso is not None and iso.tolist() == [0.0, 3.0]
    # One time that is no time, or none at all: the plot runs along the frames.
    assert seconds_along(["10:00:01", "soon"]) is None
    assert seconds_along(["10:00:01", None]) is None
    assert seconds_along([]) is None
