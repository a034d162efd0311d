"""The flight file parser on its own: what it accepts, and where it says a file is wrong."""

from __future__ import annotations

import numpy as np
import pytest

from app.horizon.flight_csv import MAX_PROBLEMS, FlightFileError, parse_flight

LABELS = ["forward", "aft"]
HEADER = "frame,altitude_m,forward.x1_mm,forward.y1_mm,forward.x2_mm,forward.y2_mm"


def problems(text: str | bytes) -> list[tuple[int | None, int | None, str]]:
    content = text.encode() if isinstance(text, str) else text
    with pytest.raises(FlightFileError) as caught:
        parse_flight(content, LABELS)
    return [(p.line, p.column, p.message) for p in caught.value.problems]


def test_accepts_bom_crlf_quotes_comments_and_blank_lines() -> None:
    text = (
        "\ufeff# exported by the comparator\r\n"
        "\r\n"
        f"{HEADER},heading_deg\r\n"
        '"0421",3048,-25.0,1.039217,25.0,0.091212,37\r\n'
        "# a remark between rows\r\n"
        "0422,,-2.5e1,+1.0,25,.5,\r\n"
    )
    parsed = parse_flight(text.encode(), LABELS)
    assert parsed.frames == ["0421", "0422"]
    assert parsed.lines == [4, 6]
    assert parsed.altitude_unit == "m"
    np.testing.assert_array_equal(parsed.altitude, [3048.0, np.nan])
    np.testing.assert_array_equal(parsed.heading_deg, [37.0, np.nan])
    assert np.all(np.isnan(parsed.asp_kappa_deg))
    np.testing.assert_array_equal(parsed.points_mm["forward"][1], [[-25.0, 1.0], [25.0, 0.5]])
    assert "aft" not in parsed.points_mm
    batch = parsed.batch()
    assert batch.altitude_m[0] == 3048.0


def test_feet_are_converted_for_the_reduction() -> None:
    text = HEADER.replace("altitude_m", "altitude_ft") + "\nA,10000,-25,1,25,0.1\n"
    parsed = parse_flight(text.encode(), LABELS)
    assert parsed.altitude_unit == "ft"
    assert parsed.batch().altitude_m[0] == pytest.approx(3048.0)


def test_numbers_must_be_plain_decimals() -> None:
    for cell in ("nan", "inf", "1_000", "0x10", "1,5", "--1"):
        text = f'{HEADER}\nA,10,-25,"{cell}",25,0.1\n'
        [(line, column, message)] = problems(text)
        assert (line, column) == (2, 4), cell
        assert "is not a number" in message


def test_ranges() -> None:
    text = f"{HEADER}\nA,40000,-25,1,25,0.1\nB,10,-1250,1,25,0.1\n"
    found = problems(text)
    assert [(line, column) for line, column, _ in found] == [(2, 2), (3, 3)]


def test_broken_text() -> None:
    assert problems(b"frame\xff\n")[0][:2] == (1, None)
    assert "NUL" in problems(f"{HEADER}\nA,1,2\x00,3,4,5\n")[0][2]
    assert "no header" in problems("# only a comment\n\n")[0][2]
    assert "no exposures" in problems(HEADER + "\n")[0][2]
    assert "not valid CSV" in problems(f'{HEADER}\nA,1,"2,3,4,5\n')[0][2]


def test_many_problems_are_capped_but_counted() -> None:
    rows = "".join(f"R{i},x,-25,1,25,0.1\n" for i in range(80))
    with pytest.raises(FlightFileError) as caught:
        parse_flight(f"{HEADER}\n{rows}".encode(), LABELS)
    assert len(caught.value.problems) == MAX_PROBLEMS
    assert caught.value.total == 80


def test_locates_the_reductions_fields() -> None:
    text = f"# c\n{HEADER}\nA,10,-25,1,25,0.1\nB,10,-25,1,25,0.1\n"
    parsed = parse_flight(text.encode(), LABELS)
    point = parsed.locate("exposures[1].points_mm.forward[1]", "bad")
    assert (point.line, point.column, point.column_name) == (4, 5, "forward.x2_mm")
    altitude = parsed.locate("exposures[0].altitude_m", "bad")
    assert (altitude.line, altitude.column, altitude.column_name) == (3, 2, "altitude_m")
    row = parsed.locate("exposures[0].points_mm", "too few")
    assert (row.line, row.column) == (3, None)
    assert parsed.locate("point_u_mm", "x").line is None


def test_progress_is_reported() -> None:
    rows = "".join(f"R{i},10,-25,1,25,0.1\n" for i in range(2500))
    seen: list[int] = []
    parse_flight(f"{HEADER}\n{rows}".encode(), LABELS, progress=seen.append)
    assert seen == [1000, 2000]


def test_frame_ids_may_not_hold_control_or_bidi_characters() -> None:
    text = f"{HEADER}\nA\x01,1,-25,1,25,0.1\nB\u202e,1,-25,1,25,0.1\nC,1,-25,1,25,0.1\n"
    found = problems(text)
    assert [(line, column) for line, column, _ in found] == [(2, 1), (3, 1)]
    assert "U+0001" in found[0][2] and "U+202E" in found[1][2]


def test_film_coordinates_beyond_300_mm_are_refused() -> None:
    found = problems(f"{HEADER}\nA,40,-25,1,25,0.1\nB,10,-301,1,25,0.1\n")
    assert [(line, column) for line, column, _ in found] == [(3, 3)]


def test_semicolons_with_decimal_commas_tabs_and_extra_columns() -> None:
    comma = (
        "frame,altitude_ft,forward.x1_mm,forward.y1_mm,forward.x2_mm,forward.y2_mm\n"
        "A1,10000,-25,1.039217,25,0.091212\n"
    )
    semicolon = (
        "time;frame;altitude_ft;forward.x1_mm;forward.y1_mm;forward.x2_mm;forward.y2_mm;strip\r\n"
        "10:00:01;A1;10000;-25;1,039217;25;0,091212;S1\r\n"
    )
    tab = comma.replace(",", "\t")
    reference = parse_flight(comma.encode(), ["forward"])
    for content, read_as in (
        (semicolon, "semicolon-separated, decimal commas"),
        (tab, "tab-separated, decimal points"),
    ):
        parsed = parse_flight(content.encode(), ["forward"])
        assert parsed.read_as() == read_as
        assert np.array_equal(parsed.points_mm["forward"], reference.points_mm["forward"])
        assert parsed.altitude.tolist() == [10000.0]
    parsed = parse_flight(semicolon.encode(), ["forward"])
    assert parsed.extra_columns == ["time", "strip"]
    assert parsed.extra == [{"time": "10:00:01", "strip": "S1"}]
    assert parsed.time_column == "time"


def test_a_misspelt_column_is_refused_not_kept() -> None:
    content = "frame,altitude_ft,forward.x1_mm,forward.y1_mm,forward.x2_mm,forward.y2mm\n"
    with pytest.raises(FlightFileError) as caught:
        parse_flight((content + "A1,1,2,3,4,5\n").encode(), ["forward"])
    assert any(p.column_name == "forward.y2mm" for p in caught.value.problems)
