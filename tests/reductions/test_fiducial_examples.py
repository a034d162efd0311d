"""The specification's worked examples, the input checks and the warnings."""

from __future__ import annotations

import dataclasses
import math

import pytest

from app.reductions.conformity import DecisionRule, Verdict
from app.reductions.fiducial import (
    ALGORITHM_VERSION,
    FiducialInput,
    FiducialInputError,
    FiducialResult,
    Method,
    Orientation,
    Reading,
    ReadingSet,
    ReadingUnit,
    reduce_fiducial,
)

SET_1 = (15.15, 14.35, 7.10, 7.85)
SET_2 = (14.40, 10.35, 6.05, 10.40)


def reading_set(
    orientation: str,
    values: tuple[float, ...] | tuple[Reading, ...],
    unit: ReadingUnit = ReadingUnit.DIV,
    label: str = "",
) -> ReadingSet:
    readings = tuple(v if isinstance(v, Reading) else Reading(value=v) for v in values)
    return ReadingSet(
        Orientation(orientation), unit, (readings[0], readings[1], readings[2], readings[3]), label
    )


def paper(**changes: object) -> FiducialInput:
    inp = FiducialInput(
        method=Method.SUPERPOSITION,
        sets=(reading_set("N", SET_1, label="set 1"), reading_set("W", SET_2, label="set 2")),
        s_mm=226.0,
        division_mm=0.0454,
    )
    return dataclasses.replace(inp, **changes)  # type: ignore[arg-type]


def codes(result: FiducialResult) -> list[str]:
    return [w.code for w in result.warnings]


def test_set_1_control_is_minus_one_second() -> None:
    control = reduce_fiducial(paper()).controls[0]
    assert control.is_control and control.orientation is Orientation.N
    assert control.signed_sum_mm == pytest.approx(-0.00227, abs=1e-12)
    assert round(control.theta_arcsec, 1) == -1.0
    assert round(control.theta_rad * 1e6, 1) == -5.0
    assert control.theta_rad == pytest.approx(-0.00227 / 452.0, rel=1e-12)


def test_set_2_is_plus_six_point_two_seconds_and_passes() -> None:
    result = reduce_fiducial(paper())
    (measured,) = result.sets
    assert measured.orientation is Orientation.W and not measured.is_control
    assert measured.signed_sum_mm == pytest.approx(0.01362, abs=1e-12)
    assert round(result.theta_arcsec, 1) == 6.2
    assert round(result.theta_rad * 1e6, 1) == 30.1
    assert result.theta_rad == pytest.approx(0.01362 / 452.0, rel=1e-12)
    assert result.first_quadrant_dms == "89° 59′ 53.8″"
    assert result.verdict is Verdict.PASS
    assert result.coverage_factor == 2.0
    assert result.algorithm_version == ALGORITHM_VERSION == "fiducial-1.0.0"
    assert result.tolerance_arcsec == 60.0
    assert not result.diagonal_correction_applied
    assert result.rotation_offset_arcmin == pytest.approx(
        sum(SET_2) * 0.0454 / 452.0 * 180 * 60 / math.pi
    )


def test_default_uncertainty_of_one_set() -> None:
    result = reduce_fiducial(paper())
    # Four readings with u = 0.05/√12 division: u(ϑ) = u_q / s (spec: eq. 17).
    u_q = 0.05 / math.sqrt(12.0) * 0.0454
    assert result.standard_uncertainty_rad == pytest.approx(u_q / 226.0, rel=1e-12)
    assert result.expanded_uncertainty_arcsec == pytest.approx(1.196, abs=0.001)
    assert result.sets[0].expanded_uncertainty_arcsec == pytest.approx(1.196, abs=0.001)
    # The control (−1.04″) lies inside its own ±1.2″: no warning about it.
    assert codes(result) == []
    assert {c.name for c in result.budget} >= {"reading of the micrometer"}


def test_near_far_pairs_reduce_to_their_means() -> None:
    pairs = tuple(Reading(near=q - 2.3, far=q + 2.3) for q in SET_2)
    result = reduce_fiducial(paper(sets=(reading_set("N", SET_1), reading_set("W", pairs))))
    assert result.theta_rad == pytest.approx(0.01362 / 452.0, rel=1e-9)
    assert result.sets[0].dot_diameters_mm == pytest.approx((4.6 * 0.0454,) * 4)
    # With the default (rounding to the step) the two edges' errors are not independent, so
    # a pair counts as one reading; with a stated, random, reading uncertainty as two.
    single = reduce_fiducial(paper())
    assert result.sets[0].expanded_uncertainty_arcsec == pytest.approx(
        single.sets[0].expanded_uncertainty_arcsec
    )
    stated = reduce_fiducial(
        paper(sets=(reading_set("N", SET_1), reading_set("W", pairs)), reading_u_div=0.03)
    )
    assert stated.sets[0].expanded_uncertainty_arcsec == pytest.approx(
        2 * 0.03 * 0.0454 / 226.0 / math.sqrt(2.0) * 206264.80624709636
    )


def test_readings_in_mm_need_no_division_constant() -> None:
    mm = tuple(q * 0.0454 for q in SET_2)
    result = reduce_fiducial(
        paper(sets=(reading_set("E", mm, ReadingUnit.MM),), division_mm=None, reading_u_mm=0.001)
    )
    assert result.theta_rad == pytest.approx(0.01362 / 452.0, rel=1e-9)
    assert result.standard_uncertainty_rad == pytest.approx(0.001 / 226.0, rel=1e-12)
    assert codes(result) == ["no_control_set"]


def test_guard_band_verdicts() -> None:
    big = tuple(q + d for q, d in zip(SET_2, (0.0, 0.55, 0.0, 0.5), strict=True))
    result = reduce_fiducial(
        paper(
            tolerance_arcsec=30.0,
            decision_rule=DecisionRule.GUARD_BAND,
            sets=(reading_set("W", big),),
            reading_u_div=0.3,
        )
    )
    assert 30.0 - result.expanded_uncertainty_arcsec < abs(result.theta_arcsec) <= 30.0
    assert result.verdict is Verdict.CONDITIONAL_PASS
    simple = reduce_fiducial(paper(tolerance_arcsec=30.0, sets=(reading_set("W", big),)))
    assert simple.verdict is Verdict.PASS


def test_right_angle_master_adds_its_deviation() -> None:
    result = reduce_fiducial(
        paper(method=Method.RIGHT_ANGLE_MASTER, master_deviation_arcsec=2.0, master_u_arcsec=0.5)
    )
    # Every set measures, whatever its orientation; eq. 18 has s, not 2s.
    assert [s.index for s in result.sets] == [0, 1] and result.controls == ()
    expected = ((-0.00227 + 0.01362) / 2 / 226.0) * 206264.806 + 2.0
    assert result.theta_arcsec == pytest.approx(expected, abs=1e-4)
    assert result.rotation_offset_rad is None
    master = next(c for c in result.budget if c.name == "right-angle master")
    assert master.standard_uncertainty_arcsec == pytest.approx(0.5)
    assert "no_control_set" not in codes(result)


def test_comparator_result() -> None:
    theta = 30.0 / 206264.80624709636
    xy = (
        (113.0, 0.0),
        (113.0 * math.sin(theta), 113.0 * math.cos(theta)),
        (-113.0, 0.0),
        (-113.0 * math.sin(theta), -113.0 * math.cos(theta)),
    )
    result = reduce_fiducial(FiducialInput(Method.COMPARATOR, coordinates_mm=xy))
    assert result.theta_arcsec == pytest.approx(30.0, abs=1e-9)
    assert result.s_ac_mm == pytest.approx(226.0) and result.s_bd_mm == pytest.approx(226.0)
    assert result.standard_uncertainty_rad == pytest.approx(2 * 0.001 / 226.0)
    assert result.sets == () and result.controls == ()


def test_comparator_coordinates_give_the_diagonals_for_superposition() -> None:
    xy = ((113.3, 0.0), (0.0, 112.9), (-113.2, 0.0), (0.0, -112.8))
    result = reduce_fiducial(paper(coordinates_mm=xy))
    assert result.diagonal_correction_applied
    assert result.s_ac_mm == pytest.approx(226.5) and result.s_bd_mm == pytest.approx(225.7)
    explicit = reduce_fiducial(paper(coordinates_mm=xy, s_ac_mm=226.0, s_bd_mm=226.2))
    assert explicit.s_ac_mm == 226.0 and explicit.s_bd_mm == 226.2


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"division_mm": None}, "division_mm"),
        ({"division_mm": 0.0}, "division_mm"),
        ({"division_mm": -0.0454}, "division_mm"),
        ({"s_mm": None}, "s_mm"),
        ({"s_mm": 0.0}, "s_mm"),
        ({"s_mm": float("nan")}, "s_mm"),
        ({"s_ac_mm": 226.0}, "s_bd_mm"),
        ({"s_bd_mm": 226.0, "s_mm": None}, "s_ac_mm"),
        ({"s_u_mm": -1.0}, "s_u_mm"),
        ({"tolerance_arcsec": 0.0}, "tolerance_arcsec"),
        ({"tolerance_arcsec": float("inf")}, "tolerance_arcsec"),
        ({"reading_u_div": float("nan")}, "reading_u_div"),
        ({"division_u_mm": -0.001}, "division_u_mm"),
        ({"master_deviation_arcsec": 1.0}, "master_deviation_arcsec"),
        ({"sets": ()}, "sets"),
        ({"sets": (reading_set("N", SET_1), reading_set("S", SET_1))}, "sets"),
        ({"method": "plumb-line"}, "method"),
        ({"decision_rule": "lenient"}, "decision_rule"),
        ({"coordinates_mm": ((0.0, 0.0),)}, "coordinates_mm"),
        (
            {"coordinates_mm": ((1.0, 0.0), (0.0, 1.0), (-1.0, float("inf")), (0.0, -1.0))},
            "coordinates_mm[2]",
        ),
    ],
)
def test_input_errors_name_the_field(changes: dict[str, object], field: str) -> None:
    with pytest.raises(FiducialInputError) as caught:
        reduce_fiducial(paper(**changes))
    assert caught.value.field == field
    assert str(caught.value) == caught.value.message and caught.value.message


@pytest.mark.parametrize(
    ("reading", "field"),
    [
        (Reading(), "sets[1].readings[2]"),
        (Reading(value=1.0, near=0.5, far=1.5), "sets[1].readings[2]"),
        (Reading(near=0.5), "sets[1].readings[2]"),
        (Reading(value=float("nan")), "sets[1].readings[2]"),
        (Reading(near=0.5, far=float("inf")), "sets[1].readings[2].far"),
    ],
)
def test_bad_readings_name_their_place(reading: Reading, field: str) -> None:
    values: tuple[Reading, ...] = (
        Reading(value=1.0),
        Reading(value=1.0),
        reading,
        Reading(value=1.0),
    )
    with pytest.raises(FiducialInputError) as caught:
        reduce_fiducial(paper(sets=(reading_set("N", SET_1), reading_set("W", values))))
    assert caught.value.field == field


def test_missing_and_extra_readings() -> None:
    short = ReadingSet(Orientation.W, ReadingUnit.DIV, (Reading(value=1.0),) * 3)  # type: ignore[arg-type]
    with pytest.raises(FiducialInputError) as caught:
        reduce_fiducial(paper(sets=(short,)))
    assert caught.value.field == "sets[0].readings"
    holey = ReadingSet(
        Orientation.W,
        ReadingUnit.DIV,
        (Reading(value=1.0), None, Reading(value=1.0), Reading(value=1.0)),  # type: ignore[arg-type]
    )
    with pytest.raises(FiducialInputError) as caught:
        reduce_fiducial(paper(sets=(holey,)))
    assert caught.value.field == "sets[0].readings[1]"


def test_comparator_errors() -> None:
    with pytest.raises(FiducialInputError) as caught:
        reduce_fiducial(FiducialInput(Method.COMPARATOR))
    assert caught.value.field == "coordinates_mm"
    mirrored = ((113.0, 0.0), (0.0, -113.0), (-113.0, 0.0), (0.0, 113.0))
    with pytest.raises(FiducialInputError, match="counterclockwise") as caught:
        reduce_fiducial(FiducialInput(Method.COMPARATOR, coordinates_mm=mirrored))
    with pytest.raises(FiducialInputError) as caught:
        reduce_fiducial(
            FiducialInput(
                Method.COMPARATOR,
                coordinates_mm=((1.0, 0.0), (0.0, 1.0), (1.0, 0.0), (0.0, -1.0)),
            )
        )
    with pytest.raises(FiducialInputError) as caught:
        square = ((113.0, 0.0), (0.0, 113.0), (-113.0, 0.0), (0.0, -113.0))
        reduce_fiducial(paper(method=Method.COMPARATOR, coordinates_mm=square))
    assert caught.value.field == "sets"


def test_negative_reading_names_set_and_mark() -> None:
    values = (14.40, 10.35, -0.30, 10.40)
    result = reduce_fiducial(
        paper(sets=(reading_set("N", SET_1), reading_set("W", values, label="set 2")))
    )
    (warning,) = [w for w in result.warnings if w.code == "negative_reading"]
    assert "Set 2" in warning.message and " S " in warning.message
    assert "not turned far enough" in warning.message


def test_large_rotation_offset() -> None:
    # ε = Σq / 2s; 30′ at s = 226 mm is Σq ≈ 3.95 mm ≈ 87 divisions.
    values = (30.0, 26.0, 22.0, 26.0)
    result = reduce_fiducial(paper(sets=(reading_set("N", SET_1), reading_set("E", values))))
    assert result.rotation_offset_arcmin is not None and result.rotation_offset_arcmin > 30.0
    (warning,) = [w for w in result.warnings if w.code == "large_rotation_offset"]
    assert "diagonals" in warning.message


def test_dot_diameter_mismatch() -> None:
    good = tuple(Reading(near=q - 2.3, far=q + 2.3) for q in SET_2)
    bad = (good[0], good[1], Reading(near=6.05 - 2.3, far=6.05 + 2.7), good[3])
    result = reduce_fiducial(
        paper(sets=(reading_set("N", SET_1), reading_set("W", bad, label="set 2")))
    )
    (warning,) = [w for w in result.warnings if w.code == "dot_diameter_mismatch"]
    assert "at S" in warning.message and "Set 2" in warning.message
    small = (good[0], good[1], Reading(near=6.05 - 2.3, far=6.05 + 2.35), good[3])
    quiet = reduce_fiducial(paper(sets=(reading_set("N", SET_1), reading_set("W", small))))
    assert "dot_diameter_mismatch" not in codes(quiet)


def test_control_set_nonzero_and_no_control_set() -> None:
    off = (15.15, 14.35, 7.10, 8.35)
    result = reduce_fiducial(paper(sets=(reading_set("N", off), reading_set("W", SET_2))))
    assert "control_set_nonzero" in codes(result)
    alone = reduce_fiducial(paper(sets=(reading_set("W", SET_2),)))
    assert codes(alone) == ["no_control_set"]


def test_unequal_diagonals_against_a_master() -> None:
    master = paper(method=Method.RIGHT_ANGLE_MASTER, s_mm=None, s_ac_mm=226.8, s_bd_mm=225.6)
    result = reduce_fiducial(master)
    assert "unequal_diagonals_uncorrected" in codes(result)
    assert not result.diagonal_correction_applied
    equal = reduce_fiducial(dataclasses.replace(master, s_ac_mm=226.01, s_bd_mm=226.0))
    assert "unequal_diagonals_uncorrected" not in codes(equal)


def test_scatter_of_sets() -> None:
    other = (14.40, 10.35, 6.05, 11.40)
    result = reduce_fiducial(
        paper(sets=(reading_set("N", SET_1), reading_set("W", SET_2), reading_set("E", other)))
    )
    assert "set_scatter_large" in codes(result)
    scatter = next(c for c in result.budget if c.kind == "A")
    reading = next(c for c in result.budget if c.name == "reading of the micrometer")
    assert scatter.included and not reading.included
    thetas = [s.theta_rad for s in result.sets]
    assert result.theta_rad == pytest.approx(sum(thetas) / 2)
    assert result.standard_uncertainty_rad == pytest.approx(abs(thetas[0] - thetas[1]) / 2)
