"""The mark guides of the reading-set steps: the plate with the mark to read ringed, and
the microscope's field with its counterclockwise direction (the measured cross is
``app.cross``; the result's charts are ``charts.py``).

Pure functions: plain numbers in, an SVG string out; no database, no web framework.

Plate coordinates are those of ``app.reductions.plate``: x to the right, y up, marks N, W,
S, E counterclockwise with N on +x. SVG's y axis points down, so every point goes through
:func:`app.svg.plate_point` once, and nothing else flips signs.
"""

from __future__ import annotations

from app.reductions.fiducial import MARKS
from app.reductions.plate import (
    MARK_POSITION,
    Point,
    ccw_direction,
    clockwise_neighbour,
    reading_name,
    towards,
)
from app.svg import arc_path, arrow_document, circle, element, line, plate_point, text


def _frame_overview(mark: str, body: list[str]) -> None:
    """The plate with its four marks, this one ringed, its counterclockwise direction."""
    o, half = (96.0, 108.0), 62.0
    body.append(
        element(
            "rect",
            {
                "x": o[0] - half,
                "y": o[1] - half,
                "width": 2 * half,
                "height": 2 * half,
                "class": "plate",
            },
        )
    )
    for m in MARKS:
        here = m == mark
        body.append(
            circle(
                plate_point(MARK_POSITION[m], o, half - 9),
                5.5 if here else 3.5,
                class_="mark here" if here else "mark",
            )
        )
        at = plate_point(MARK_POSITION[m], o, half + 13)
        body.append(
            text(
                at[0],
                at[1] + 5,
                m,
                class_="label strong" if here else "label",
                text_anchor="middle",
            )
        )
    body.append(circle(o, 2.0, class_="centre"))
    body.append(text(o[0] + 5, o[1] + 14, "O", class_="small"))
    ring = plate_point(MARK_POSITION[mark], o, half - 9)
    ccw = ccw_direction(mark)
    body.append(circle(ring, 11.0, class_="ring"))
    tip = (ring[0] + ccw[0] * 30, ring[1] - ccw[1] * 30)
    body.append(line(ring, tip, class_="ccw-arrow", marker_end="url(#arrow)"))
    body.append(
        element(
            "path",
            {"d": arc_path(o, 26.0, -40.0, 220.0), "class": "sense", "marker-end": "url(#arrow)"},
        )
    )
    body.append(
        text(o[0], o[1] + half + 34, "counterclockwise:", class_="small", text_anchor="middle")
    )
    body.append(
        text(o[0], o[1] + half + 48, "N → W → S → E", class_="small strong", text_anchor="middle")
    )


def _dot_label(
    body: list[str], at: Point, lines: tuple[str, str], css: str, vertical: bool, above: bool
) -> None:
    """Two short lines beside a dot: to its right when the reading axis is vertical,
    above or below it when the axis is horizontal, so no two labels can meet."""
    if vertical:
        x, y, anchor = at[0] + 15, at[1] - 2, "start"
    else:
        x, anchor = at[0], "middle"
        y = at[1] - 28 if above else at[1] + 24
    body.append(text(x, y, lines[0], class_=f"small strong {css}", text_anchor=anchor))
    body.append(text(x, y + 12, lines[1], class_=f"small {css}", text_anchor=anchor))


def _microscope_field(mark: str, body: list[str], inverted: bool = False) -> None:
    """The view at this mark: negative image centred, the positive image a little
    counterclockwise (reading +), and the clockwise side (reading −) drawn faintly.
    An inverted microscope shows the plate turned through 180°, so the field is drawn so:
    what lies counterclockwise on the plate appears on the other side of the eyepiece."""
    o, r, offset = (318.0, 112.0), 88.0, 50.0
    ccw = ccw_direction(mark)
    if inverted:
        ccw = (-ccw[0], -ccw[1])
    q = reading_name(mark)
    vertical = ccw[0] == 0

    def along(d: float) -> Point:
        return (o[0] + ccw[0] * d, o[1] - ccw[1] * d)

    body.append(circle(o, r, class_="field"))
    body.append(line(along(-(r - 4)), along(r - 4), class_="axis"))
    body.append(line(o, along(offset - 12), class_="reading pos-ccw", marker_end="url(#arrow)"))
    body.append(line(o, along(-(offset - 12)), class_="reading pos-cw", marker_end="url(#arrow)"))
    body.append(circle(along(-offset), 9.0, class_="positive cw-ghost"))
    body.append(circle(along(offset), 9.0, class_="positive pos-ccw"))
    body.append(circle(o, 9.5, class_="negative"))
    _dot_label(body, along(offset), ("positive", f"{q} > 0"), "pos-ccw", vertical, True)
    _dot_label(body, along(-offset), ("clockwise", f"{q} < 0"), "cw-label", vertical, True)
    _dot_label(body, o, ("negative", mark), "", vertical, False)
    ahead, behind = towards(mark), clockwise_neighbour(mark)
    for sign, words, css in ((1, f"+ towards {ahead}", "strong"), (-1, f"− towards {behind}", "")):
        end = along(sign * (r + 10))
        if vertical:
            y = end[1] + (5 if end[1] > o[1] else 0)
            body.append(text(end[0], y, words, class_=f"label {css}", text_anchor="middle"))
        else:
            # Beside a horizontal axis there is no room: say it under the circle, on the
            # side it belongs to, and mark the axis ends with the sign alone.
            sign_at = along(sign * (r - 12))
            body.append(
                text(
                    sign_at[0],
                    sign_at[1] - 6,
                    "+" if sign > 0 else "−",
                    class_=f"label {css}",
                    text_anchor="middle",
                )
            )
            body.append(
                text(
                    o[0] + (end[0] - o[0]) * 0.55,
                    o[1] + r + 18,
                    words,
                    class_=f"label {css}",
                    text_anchor="middle",
                )
            )


def mark_guide_svg(mark: str, inverted: bool = False) -> str:
    """Where to look and which way to read at negative ``mark``.

    Left: the frame with the four marks, this one ringed, and the counterclockwise sense.
    Right: the microscope field at this mark: the negative image at the centre, the
    positive image a little counterclockwise of it, the reading direction (+), and, drawn
    faintly, the clockwise side where a reading counts negative (the page shows that image
    instead when the technician says the image was found there). With ``inverted`` the
    field is drawn as an inverting microscope shows it, turned through 180° (Barth's own
    figure is drawn so); the frame on the left is the plate itself and does not turn.
    """
    body: list[str] = []
    _frame_overview(mark, body)
    _microscope_field(mark, body, inverted)
    q, ccw = reading_name(mark), ccw_direction(mark)
    direction = {(0.0, 1.0): "+y", (-1.0, 0.0): "−x", (0.0, -1.0): "−y", (1.0, 0.0): "+x"}[
        (ccw[0] + 0.0, ccw[1] + 0.0)
    ]
    seen = (
        " This microscope's image is inverted: in the eyepiece the field is turned through "
        "180°, so the positive image appears on the opposite side to the plate's sense."
        if inverted
        else ""
    )
    return arrow_document(
        420,
        232,
        f"Reading {q} at negative {mark}",
        f"At negative {mark} the positive image should lie a little counterclockwise, "
        f"towards {towards(mark)} ({direction}). Read the distance from the centre of the "
        f"negative image to the positive image along that direction; an image found towards "
        f"{clockwise_neighbour(mark)} is on the clockwise side and its reading counts "
        f"negative.{seen}",
        body,
        f"guide guide-{mark}" + (" guide-inverted" if inverted else ""),
    )
