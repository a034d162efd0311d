"""Reading-set form parsing: signs applied once, plain messages, near/far pairs."""

from __future__ import annotations

from app.calculations.fiducial_schemas import NearFar
from app.sessions.pages import forms
from app.sessions.set_kinds import SetKind


def _fields(**extra: str) -> dict[str, str]:
    return {
        "orientation": "W",
        "unit": "div",
        "mode": "single",
        "value_N": "14.40",
        "value_W": "10.35",
        "value_S": "6.05",
        "value_E": "10.40",
        **extra,
    }


def test_a_clockwise_tick_makes_the_stored_reading_negative() -> None:
    parsed = forms.parse_plate_set(_fields(cw_S="on"), SetKind.MEASURING, revision=False)
    assert parsed.data is not None and parsed.data.readings is not None
    assert parsed.data.readings.S == -6.05
    assert parsed.data.readings.N == 14.40


def test_a_typed_minus_sign_is_refused_not_doubled() -> None:
    parsed = forms.parse_plate_set(
        _fields(value_S="-6.05", cw_S="on"), SetKind.MEASURING, revision=False
    )
    assert parsed.data is None
    assert "without a sign" in parsed.errors["value_S"]


def test_missing_marks_are_waited_for_not_refused() -> None:
    parsed = forms.parse_plate_set(
        _fields(value_W="", value_E=""), SetKind.MEASURING, revision=False
    )
    assert parsed.data is None and parsed.errors == {}
    assert parsed.missing == ["W", "E"]


def test_decimal_comma_and_bad_numbers() -> None:
    ok = forms.parse_plate_set(_fields(value_N="14,40"), SetKind.MEASURING, revision=False)
    assert ok.data is not None and ok.data.readings is not None and ok.data.readings.N == 14.4
    bad = forms.parse_plate_set(_fields(value_N="14.4.0"), SetKind.MEASURING, revision=False)
    assert bad.errors["value_N"].startswith("Enter a number")


def test_near_far_pairs_and_their_order() -> None:
    fields = {"orientation": "N", "unit": "div", "mode": "pair"}
    for mark, (near, far) in zip(
        "NWSE", [(12.85, 17.45), (12.0, 16.7), (4.8, 9.4), (5.5, 10.2)], strict=True
    ):
        fields[f"near_{mark}"], fields[f"far_{mark}"] = str(near), str(far)
    parsed = forms.parse_plate_set({**fields, "cw_W": "on"}, SetKind.CONTROL, revision=False)
    assert parsed.data is not None and parsed.data.readings is not None
    assert NearFar(near=-12.0, far=-16.7) == parsed.data.readings.W
    swapped = forms.parse_plate_set(
        {**fields, "near_E": "10.2", "far_E": "5.5"}, SetKind.CONTROL, revision=False
    )
    assert "far must be larger than near" in swapped.errors["far_E"]


def test_orientation_must_fit_the_step() -> None:
    parsed = forms.parse_plate_set(_fields(orientation="N"), SetKind.MEASURING, revision=False)
    assert "orientation" in parsed.errors


def test_a_revision_needs_a_reason() -> None:
    parsed = forms.parse_plate_set(_fields(), SetKind.MEASURING, revision=True)
    assert "reason" in parsed.errors
    parsed = forms.parse_plate_set(_fields(reason="misread W"), SetKind.MEASURING, revision=True)
    assert parsed.reason == "misread W" and parsed.data is not None


def test_a_stored_set_becomes_the_form_again() -> None:
    parsed = forms.parse_plate_set(_fields(cw_S="on"), SetKind.MEASURING, revision=False)
    assert parsed.data is not None
    import datetime as dt

    from app.sessions.schemas import ReadingSetRead

    read = ReadingSetRead(
        id=1,
        set_number=2,
        revision=1,
        replaces_id=None,
        reason=None,
        orientation=parsed.data.orientation,
        unit=parsed.data.unit,
        readings=parsed.data.readings.model_dump() if parsed.data.readings else None,
        coordinates_mm=None,
        current=True,
        created_by_id=1,
        created_at=dt.datetime.now(dt.UTC),
    )
    fields = forms.form_from_set(read)
    assert fields["value_S"] == "6.05" and fields["cw_S"] == "on"
    assert "cw_N" not in fields


def test_reduction_paths_map_to_form_fields() -> None:
    assert forms.form_field_for("sets[2].readings.N", 2, {}) == "value_N"
    assert forms.form_field_for("sets[2].readings[1]", 2, {"mode": "pair"}) == "near_W"
    assert forms.form_field_for("sets[2].readings[1].far", 2, {"mode": "pair"}) == "far_W"
    assert forms.form_field_for("sets[0].readings.N", 2, {}) is None
    assert forms.form_field_for("coordinates_mm[3]", 0, {}) == "x_E"


def test_comparator_coordinates() -> None:
    fields = {
        "x_N": "113.0",
        "y_N": "0.01",
        "x_W": "0",
        "y_W": "113",
        "x_S": "-113",
        "y_S": "0",
        "x_E": "0.02",
        "y_E": "-113",
    }
    parsed = forms.parse_coordinates(fields, revision=False)
    assert parsed.data is not None and parsed.data.coordinates_mm is not None
    assert parsed.data.coordinates_mm.S == (-113.0, 0.0)
    half = forms.parse_coordinates({**fields, "y_E": ""}, revision=False)
    assert half.errors["y_E"] == "Enter both coordinates of this mark."
