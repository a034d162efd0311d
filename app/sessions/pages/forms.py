"""The reading-set forms of the session pages: posted fields → ReadingSetCreate.

The technician types every reading as a distance without a sign and ticks "clockwise
side" for an image found there; the sign is applied here, in one place, so a reading can
never be negated twice (a typed minus sign is refused with an explanation).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from app.calculations.fiducial_schemas import NearFar
from app.cameras.fiducial_numbering import MARK_NAMES
from app.errors import InvalidInput
from app.forms import FORM_ERROR, errors_by_field, validate
from app.reductions.fiducial import MARKS, Orientation, ReadingUnit
from app.sessions.schemas import ReadingSetCreate, ReadingSetRead
from app.sessions.set_kinds import ORIENTATIONS, SetKind

MODE_SINGLE = "single"
MODE_PAIR = "pair"
REASON = "reason"
NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)$")


def value_field(mark: str) -> str:
    return f"value_{mark}"


def near_field(mark: str) -> str:
    return f"near_{mark}"


def far_field(mark: str) -> str:
    return f"far_{mark}"


def clockwise_field(mark: str) -> str:
    return f"cw_{mark}"


def coordinate_field(mark: str, axis: str) -> str:
    return f"{axis}_{mark}"


@dataclass
class ParsedSet:
    """A reading-set form as far as it can be read.

    ``data`` is set when the readings are complete and valid, whatever else the form
    still lacks (a correction's reason): the preview reduces the readings on the screen,
    and saving refuses while ``errors`` holds anything. ``missing`` names the marks not yet
    entered (the live preview waits for them rather than complaining); ``errors`` maps
    form fields to plain-language messages.
    """

    data: ReadingSetCreate | None = None
    errors: dict[str, str] = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)
    reason: str | None = None
    pair: bool = False


def _number(fields: Mapping[str, str], name: str, errors: dict[str, str]) -> float | None:
    raw = fields.get(name, "")
    if raw == "":
        return None
    if not NUMBER.match(raw):
        errors[name] = "Enter a number, for example 14.35."
        return None
    return float(raw.replace(",", "."))


def _distance(fields: Mapping[str, str], name: str, errors: dict[str, str]) -> float | None:
    value = _number(fields, name, errors)
    if value is not None and value < 0:
        errors[name] = (
            "Type the distance without a sign. If the positive image lies on the clockwise "
            "side, tick “clockwise side” below: that makes the stored reading negative."
        )
        return None
    return value


def _orientation(
    fields: Mapping[str, str], kind: SetKind, errors: dict[str, str]
) -> Orientation | None:
    allowed = ORIENTATIONS[kind]
    raw = fields.get("orientation", "") or (allowed[0].value if len(allowed) == 1 else "")
    if raw not in {o.value for o in allowed}:
        errors["orientation"] = "Choose how the positive plate lies (one of the options)."
        return None
    return Orientation(raw)


def _unit(fields: Mapping[str, str], errors: dict[str, str]) -> ReadingUnit:
    raw = fields.get("unit", "") or ReadingUnit.DIV.value
    if raw not in {u.value for u in ReadingUnit}:
        errors["unit"] = "Choose divisions or millimetres."
        return ReadingUnit.DIV
    return ReadingUnit(raw)


def _reason(fields: Mapping[str, str], needed: bool, errors: dict[str, str]) -> str | None:
    if not needed:
        return None
    reason = fields.get(REASON, "")
    if len(reason) < 3:
        errors[REASON] = "Say why this set is corrected (a few words; it goes in the record)."
    return reason


def _plate_reading(
    fields: Mapping[str, str], mark: str, pair: bool, errors: dict[str, str]
) -> float | NearFar | None:
    sign = -1.0 if fields.get(clockwise_field(mark)) else 1.0
    if not pair:
        value = _distance(fields, value_field(mark), errors)
        return None if value is None else sign * value
    near = _distance(fields, near_field(mark), errors)
    far = _distance(fields, far_field(mark), errors)
    if near is None or far is None:
        return None
    if far <= near:
        errors[far_field(mark)] = (
            "The far edge is further from the negative image than the near edge, so far must "
            "be larger than near. If the dot covers the centre, read one value instead."
        )
        return None
    return NearFar(near=sign * near, far=sign * far)


def parse_plate_set(fields: Mapping[str, str], kind: SetKind, *, revision: bool) -> ParsedSet:
    """The four readings N, W, S, E, signed; as a single value or near/far edges."""
    errors: dict[str, str] = {}
    orientation = _orientation(fields, kind, errors)
    unit = _unit(fields, errors)
    pair = fields.get("mode", MODE_SINGLE) == MODE_PAIR
    beyond_readings: dict[str, str] = {}
    reason = _reason(fields, revision, beyond_readings)
    condition = condition_of(fields, errors)
    readings: dict[str, float | NearFar] = {}
    missing: list[str] = []
    for mark in MARKS:
        names = (near_field(mark), far_field(mark)) if pair else (value_field(mark),)
        if all(fields.get(n, "") == "" for n in names):
            missing.append(mark)
            continue
        value = _plate_reading(fields, mark, pair, errors)
        if value is not None:
            readings[mark] = value
    parsed = ParsedSet(errors=errors, missing=missing, reason=reason, pair=pair)
    if not (errors or missing or orientation is None):
        body = {"orientation": orientation, "unit": unit, "readings": readings}
        parsed.data = _validated(_with_condition(body, condition), parsed)
    parsed.errors.update(beyond_readings)
    return parsed


def still_needed(parsed: ParsedSet) -> list[str]:
    """What the form lacks before it can be saved, in plain words: said apart from the
    preview, which reduces whatever readings are already complete."""
    needed = []
    if parsed.missing:
        marks = ", ".join(parsed.missing)
        needed.append(f"The reading{'s' if len(parsed.missing) > 1 else ''} at {marks}")
    if REASON in parsed.errors:
        needed.append("The reason for the correction")
    if any(name != REASON for name in parsed.errors):
        needed.append("A valid value in each field with a message")
    return needed


POSITION = "position_deg"
POSITIONS = ("0", "90", "180", "270")
CONDITION = "condition"
CONDITIONS = (
    ("as_found", "As found — measured before the camera was adjusted"),
    ("as_left", "As left — measured after the adjustment"),
)
"""The form's choices; blank (the default) is a session of one condition, as left."""


def condition_of(fields: Mapping[str, str], errors: dict[str, str]) -> str | None:
    value = fields.get(CONDITION, "")
    if value == "":
        return None
    if value not in {v for v, _ in CONDITIONS}:
        errors[CONDITION] = "Choose as found, as left, or leave it blank (one condition)."
        return None
    return value


def _with_condition(body: dict[str, Any], condition: str | None) -> dict[str, Any]:
    return body if condition is None else {**body, "condition": condition}


def _blank_pairs(fields: Mapping[str, str], marks: Sequence[str]) -> set[str]:
    """The marks of a pair of lines left wholly blank while the other pair is typed: a
    camera with all eight marks may be measured on one pair alone."""
    pairs = [p for p in (MARK_NAMES[:4], MARK_NAMES[4:]) if all(m in marks for m in p)]
    blank = [
        p
        for p in pairs
        if all(fields.get(coordinate_field(m, a), "") == "" for m in p for a in "xy")
    ]
    if len(pairs) == 2 and len(blank) == 1:
        return set(blank[0])
    return set()


def parse_coordinates(
    fields: Mapping[str, str], *, revision: bool, marks: Sequence[str] = MARKS
) -> ParsedSet:
    """Comparator coordinates (x, y) in mm of the camera's marks, and the plate position;
    signs as the comparator gives them, so a minus sign is expected here."""
    errors: dict[str, str] = {}
    beyond_readings: dict[str, str] = {}
    reason = _reason(fields, revision, beyond_readings)
    coordinates: dict[str, tuple[float, float]] = {}
    missing: list[str] = []
    position = fields.get(POSITION, "") or "0"
    condition = condition_of(fields, errors)
    if position not in POSITIONS:
        errors[POSITION] = "Choose 0°, 90°, 180° or 270°."
    skipped = _blank_pairs(fields, marks)
    for mark in marks:
        if mark in skipped:
            continue
        names = (coordinate_field(mark, "x"), coordinate_field(mark, "y"))
        if all(fields.get(n, "") == "" for n in names):
            missing.append(mark)
            continue
        x, y = (_number(fields, n, errors) for n in names)
        for name, value in zip(names, (x, y), strict=True):
            if value is None and name not in errors:
                errors[name] = "Enter both coordinates of this mark."
        if x is not None and y is not None:
            coordinates[mark] = (x, y)
    parsed = ParsedSet(errors=errors, missing=missing, reason=reason)
    if not (errors or missing):
        body = {
            "unit": ReadingUnit.MM,
            "coordinates_mm": coordinates,
            "position_deg": int(position),
        }
        parsed.data = _validated(_with_condition(body, condition), parsed)
    parsed.errors.update(beyond_readings)
    return parsed


def _validated(body: dict[str, Any], parsed: ParsedSet) -> ReadingSetCreate | None:
    try:
        return validate(ReadingSetCreate, body)
    except InvalidInput as exc:
        parsed.errors.update(errors_by_field(exc, {"readings": FORM_ERROR}))
        return None


def form_from_set(reading_set: ReadingSetRead) -> dict[str, str]:
    """A stored set as form fields: what a correction starts from."""
    fields: dict[str, str] = {"unit": reading_set.unit.value}
    if reading_set.condition is not None:
        fields[CONDITION] = reading_set.condition.value
    if reading_set.orientation is not None:
        fields["orientation"] = reading_set.orientation.value
    if reading_set.coordinates_mm is not None:
        fields[POSITION] = str(reading_set.position_deg or 0)
        for mark, (x, y) in reading_set.coordinates_mm.items():
            fields[coordinate_field(mark, "x")] = f"{x:g}"
            fields[coordinate_field(mark, "y")] = f"{y:g}"
        return fields
    pair = any(isinstance(v, NearFar) for v in (reading_set.readings or {}).values())
    fields["mode"] = MODE_PAIR if pair else MODE_SINGLE
    for mark, value in (reading_set.readings or {}).items():
        if isinstance(value, NearFar):
            negative = value.near < 0 or value.far < 0
            fields[near_field(mark)] = f"{abs(value.near):g}"
            fields[far_field(mark)] = f"{abs(value.far):g}"
        else:
            negative = value < 0
            fields[value_field(mark)] = f"{abs(value):g}"
        if negative:
            fields[clockwise_field(mark)] = "on"
    return fields


READING_PATH = re.compile(r"^sets\[(\d+)\]\.readings(?:\.([NWSE])|\[(\d)\])(?:\.(near|far))?$")
COORDINATE_PATH = re.compile(
    r"^(?:coordinate_sets\[(\d+)\]\.)?coordinates_mm"
    r"(?:\.(NW|SW|SE|NE|N|W|S|E)(?:\[\d\])?|\[(\d)\])?$"
)


def form_field_for(path: str, set_index: int, fields: Mapping[str, str]) -> str | None:
    """The form field a reduction error is about, when it is about the set on the form.

    Reductions name fields like ``sets[2].readings.N`` or ``sets[2].readings[0].near``;
    the form has ``value_N``, ``near_N``, ``far_N`` and ``x_N``.
    """
    match = READING_PATH.match(path)
    if match:
        if int(match.group(1)) != set_index:
            return None
        mark = match.group(2) or MARKS[int(match.group(3))]
        if fields.get("mode") == MODE_PAIR:
            return far_field(mark) if match.group(4) == "far" else near_field(mark)
        return value_field(mark)
    match = COORDINATE_PATH.match(path)
    if match:
        if match.group(1) is not None and int(match.group(1)) != set_index:
            return None
        mark = match.group(2) or (MARKS[int(match.group(3))] if match.group(3) else None)
        return coordinate_field(mark, "x") if mark else FORM_ERROR
    return None
