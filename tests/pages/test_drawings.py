"""The SVG geometry against spec/fiducial.md: the counterclockwise direction table, the
positive marks over each negative mark, and drawings that parse and carry their text."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from app import cross
from app.reductions import plate
from app.sessions.pages import charts, guides

SVG = "{http://www.w3.org/2000/svg}"


def test_counterclockwise_directions_are_the_spec_table() -> None:
    # q1 at N along +y, q2 at W along −x, q3 at S along −y, q4 at E along +x.
    assert plate.ccw_direction("N") == (0.0, 1.0)
    assert plate.ccw_direction("W") == (-1.0, 0.0)
    assert plate.ccw_direction("S") == (0.0, -1.0)
    assert plate.ccw_direction("E") == (1.0, 0.0)
    assert [plate.reading_name(m) for m in "NWSE"] == ["q1", "q2", "q3", "q4"]
    assert [plate.towards(m) for m in "NWSE"] == ["W", "S", "E", "N"]


def test_marks_lie_counterclockwise_with_n_on_plus_x() -> None:
    assert plate.MARK_POSITION["N"] == (1.0, 0.0)
    for mark in "NWSE":
        x, y = plate.MARK_POSITION[mark]
        dx, dy = plate.ccw_direction(mark)
        # The reading direction is the tangent of a counterclockwise turn: z of p × d > 0.
        assert x * dy - y * dx == 1.0
        nx, ny = plate.MARK_POSITION[plate.towards(mark)]
        assert (dx, dy) == (nx, ny)


def test_positive_marks_after_a_counterclockwise_quarter_turn_follow_figure_3() -> None:
    # With positive E over negative N: positive N over W, W over S, S over E.
    over = {m: plate.positive_over("E", m) for m in "NWSE"}
    assert over == {"N": "E", "W": "N", "S": "W", "E": "S"}
    assert {m: plate.positive_over("N", m) for m in "NWSE"} == {m: m for m in "NWSE"}
    assert plate.positive_over("W", "N") == "W"


@pytest.mark.parametrize("mark", list("NWSE"))
def test_mark_guide_is_valid_svg_with_its_reading(mark: str) -> None:
    svg = guides.mark_guide_svg(mark)
    root = ET.fromstring(svg)
    assert root.tag == SVG + "svg"
    assert root.get("role") == "img"
    title = root.find(SVG + "title")
    assert (
        title is not None and title.text == f"Reading {plate.reading_name(mark)} at negative {mark}"
    )
    texts = " ".join(t.text or "" for t in root.iter(SVG + "text"))
    assert f"+ towards {plate.towards(mark)}" in texts
    assert f"− towards {plate.clockwise_neighbour(mark)}" in texts


def _positive_circle(mark: str, inverted: bool = False) -> tuple[float, float]:
    root = ET.fromstring(guides.mark_guide_svg(mark, inverted))
    circles = [c for c in root.iter(SVG + "circle") if "pos-ccw" in (c.get("class") or "")]
    negative = next(c for c in root.iter(SVG + "circle") if c.get("class") == "negative")
    (positive,) = circles
    dx = float(positive.get("cx", 0)) - float(negative.get("cx", 0))
    dy = float(positive.get("cy", 0)) - float(negative.get("cy", 0))
    return dx, -dy  # back to plate coordinates: SVG's y points down


@pytest.mark.parametrize("mark", list("NWSE"))
def test_positive_image_is_drawn_counterclockwise_of_the_negative(mark: str) -> None:
    dx, dy = _positive_circle(mark)
    ex, ey = plate.ccw_direction(mark)
    assert dx * ex + dy * ey > 0
    assert abs(dx * ey - dy * ex) < 1e-6


@pytest.mark.parametrize("mark", list("NWSE"))
def test_an_inverted_microscope_shows_the_field_turned_through_180_degrees(mark: str) -> None:
    # In the eyepiece of an inverting microscope the plate's counterclockwise side
    # appears opposite: the sketch draws what the technician sees.
    dx, dy = _positive_circle(mark, inverted=True)
    ex, ey = plate.ccw_direction(mark)
    assert dx * ex + dy * ey < 0
    assert abs(dx * ey - dy * ex) < 1e-6
    svg = guides.mark_guide_svg(mark, inverted=True)
    root = ET.fromstring(svg)
    desc = root.find(SVG + "desc")
    assert desc is not None and "inverted" in (desc.text or "")
    texts = " ".join(t.text or "" for t in root.iter(SVG + "text"))
    assert f"+ towards {plate.towards(mark)}" in texts
    # The frame overview is the plate itself: the ringed mark does not move.
    plain = ET.fromstring(guides.mark_guide_svg(mark))
    ring = [c.attrib for c in plain.iter(SVG + "circle") if "field" not in (c.get("class") or "")]
    assert ring[0] == next(
        c.attrib for c in root.iter(SVG + "circle") if "field" not in (c.get("class") or "")
    )


def test_cross_leans_the_right_way() -> None:
    def w_end(theta: float) -> float:
        root = ET.fromstring(cross.screen_cross_svg(theta, "x"))
        measured = next(
            line for line in root.iter(SVG + "line") if "measured" in (line.get("class") or "")
        )
        return float(measured.get("x2", 0)) - float(measured.get("x1", 0))

    # ϑ > 0 closes the first quadrant: the W arm leans towards N (+x).
    assert w_end(6.2) > 0
    assert w_end(-6.2) < 0


def test_exaggeration_is_a_round_factor() -> None:
    assert cross.exaggeration_for(6.2) == 5000
    assert cross.exaggeration_for(0.0) == 1
    assert cross.nice_factor(7.3) == 5
    assert cross.nice_factor(19.0) == 10


def test_history_chart_shows_every_session() -> None:
    points = [
        charts.HistoryPoint("2024-01-10", 5.0, 3.0, 30.0, "pass"),
        charts.HistoryPoint("2025-02-11", -70.0, 5.0, 60.0, "fail"),
    ]
    root = ET.fromstring(charts.history_svg(points))
    bands = [r for r in root.iter(SVG + "rect") if r.get("class") == "band"]
    assert len(bands) == 2
    # The 30″ band is narrower than the 60″ one.
    assert float(bands[0].get("height", 0)) < float(bands[1].get("height", 0))
    values = [c for c in root.iter(SVG + "circle") if "value" in (c.get("class") or "")]
    assert values[1].get("class") == "value fail"
    assert ET.fromstring(charts.history_svg([])).find(SVG + "title") is not None


def test_text_is_escaped() -> None:
    svg = charts.history_svg([charts.HistoryPoint("<b>&", 1.0, 1.0, 60.0, "pass")])
    assert "<b>" not in svg
    ET.fromstring(svg)
