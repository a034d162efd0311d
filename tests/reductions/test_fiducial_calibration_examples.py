"""The fiducial calibration on the specification's worked check, and its checks and verdicts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.reductions import fiducial
from app.reductions.conformity import DecisionRule, Verdict
from app.reductions.fiducial_calibration import (
    ALGORITHM_VERSION,
    ComparatorCalibration,
    CoordinateSet,
    FiducialCalibrationInputError,
    FiducialLimits,
    Pair,
    reduce_fiducial_calibration,
)
from app.validation import comparator_plates as plates

WORKED = {
    "N": (112.006, 0.021),
    "W": (-0.021, 112.031),
    "S": (-111.994, -0.009),
    "E": (0.018, -111.987),
}
ARCSEC = math.pi / 648000.0


def square_plate(centre_mm: tuple[float, float] = (0.0, 0.0), theta_arcsec: float = 0.0) -> dict:
    made = plates.make_plates(
        theta_arcsec * ARCSEC,
        -theta_arcsec * ARCSEC,
        [centre_mm],
        [centre_mm],
        [[224.0, 224.0, 300.0, 300.0]],
        [[0.5, 0.5, 0.5, 0.5]],
    )
    return {m: tuple(map(float, made.marks_mm[0, j])) for j, m in enumerate(plates.MARK_ORDER)}


def test_worked_check_to_its_printed_digits() -> None:
    r = reduce_fiducial_calibration([CoordinateSet(WORKED)])
    assert round(r.theta_arcsec, 3) == -8.285
    assert r.first_quadrant_dms == "90° 00′ 08.3″"
    assert round(-r.theta_arcsec, 2) == 8.28
    assert {k: round(v, 4) for k, v in r.distances_mm.items()} == {"N-S": 224.0, "W-E": 224.018}
    assert r.fiducial_centre_mm is not None
    assert [round(c, 4) for c in r.fiducial_centre_mm] == [-0.0015, 0.0060]
    assert round(r.centre_offset_radial_um, 1) == 6.2
    assert r.corner is None and r.corner_theta_arcsec is None and r.corner_centre_mm is None
    assert r.centre_difference is None
    assert r.algorithm_version == ALGORITHM_VERSION
    assert r.verdict is None and r.criteria == ()


def test_worked_check_uncertainties_follow_the_spec() -> None:
    r = reduce_fiducial_calibration([CoordinateSet(WORKED)], coordinate_u_mm=0.001)
    # Each component of X has u ≈ u_xy/√2 for nearly perpendicular lines through the middle.
    ux, uy = r.centre_offset.expanded_u_um
    assert ux / 2 == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-3)
    assert uy / 2 == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-3)
    assert r.centre_offset_expanded_u_um == pytest.approx(2.0 / math.sqrt(2.0), rel=1e-3)
    # Method C's u(ϑ) = u_xy·√(2/s_ac² + 2/s_bd²).
    s_ac, s_bd = r.distances_mm["N-S"], r.distances_mm["W-E"]
    expected = 2.0 * 0.001 * math.sqrt(2.0 / s_ac**2 + 2.0 / s_bd**2) / ARCSEC
    assert r.expanded_uncertainty_arcsec == pytest.approx(expected, rel=1e-12)
    with_point = reduce_fiducial_calibration(
        [CoordinateSet(WORKED)], principal_point_mm=(0.002, -0.001), principal_point_u_mm=0.001
    )
    assert with_point.centre_offset_um == pytest.approx((-1.4972 - 2.0, 5.9990 + 1.0), abs=1e-3)
    # The principal point's own u adds in quadrature.
    assert with_point.centre_offset_expanded_u_um == pytest.approx(
        2.0 * math.sqrt(0.5 + 1.0), rel=1e-3
    )
    lines = {line.name: line for line in with_point.centre_offset.budget}
    assert lines["principal point"].standard_uncertainty_um == pytest.approx(1.0)


def test_same_theta_and_u_as_method_c_for_the_same_four_marks() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        coordinates = {
            m: (x + rng.normal(0, 0.01), y + rng.normal(0, 0.01)) for m, (x, y) in WORKED.items()
        }
        u = float(rng.uniform(0.0005, 0.003))
        new = reduce_fiducial_calibration([CoordinateSet(coordinates)], coordinate_u_mm=u)
        old = fiducial.reduce_fiducial(
            fiducial.FiducialInput(
                fiducial.Method.COMPARATOR,
                coordinates_mm=tuple(coordinates[m] for m in "NWSE"),
                reading_u_mm=u,
            )
        )
        assert new.theta_rad == old.theta_rad
        assert new.expanded_uncertainty_arcsec == pytest.approx(
            old.expanded_uncertainty_arcsec, rel=1e-12
        )
        assert (new.distances_mm["N-S"], new.distances_mm["W-E"]) == (old.s_ac_mm, old.s_bd_mm)


def test_corners_only_state_the_corner_pair() -> None:
    marks = square_plate((0.003, -0.004), theta_arcsec=5.0)
    corners = {m: marks[m] for m in ("NW", "SW", "SE", "NE")}
    r = reduce_fiducial_calibration([CoordinateSet(corners)])
    assert r.midside is None and r.corner is not None
    assert r.theta_arcsec == r.corner_theta_arcsec == pytest.approx(-5.0, abs=1e-9)
    assert set(r.distances_mm) == {"NW-SE", "SW-NE"}
    assert r.centre_offset.pair is Pair.CORNER
    assert r.centre_offset_um == pytest.approx((3.0, -4.0), abs=1e-9)
    assert r.centre_offset_radial_um == pytest.approx(5.0, abs=1e-9)
    assert r.fiducial_centre_mm is None


def test_all_eight_marks_give_both_pairs_and_their_difference() -> None:
    marks = square_plate(theta_arcsec=12.0)
    marks = {**marks, **{m: (x + 0.010, y) for m, (x, y) in marks.items() if len(m) == 2}}
    r = reduce_fiducial_calibration([CoordinateSet(marks)])
    assert r.midside is not None and r.corner is not None
    assert r.midside.theta_arcsec == pytest.approx(12.0, abs=1e-9)
    assert r.corner.theta_arcsec == pytest.approx(-12.0, abs=1e-9)
    assert r.centre_offset.pair is Pair.MIDSIDE
    assert r.centre_difference is not None
    assert r.centre_difference.difference_um == pytest.approx((-10.0, 0.0), abs=1e-6)
    assert r.centre_difference.significant
    assert "centres_differ" in [w.code for w in r.warnings]
    assert [m.name for m in r.marks] == list(plates.MARK_ORDER)


def test_each_criterion_has_its_verdict_and_the_worst_decides() -> None:
    marks = square_plate((0.0245, 0.0), theta_arcsec=10.0)
    limits = FiducialLimits(
        midside_theta_arcsec=30.0, corner_theta_arcsec=30.0, centre_radial_um=25.0
    )
    simple = reduce_fiducial_calibration([CoordinateSet(marks)], limits=limits)
    assert [(c.name, c.verdict) for c in simple.criteria] == [
        ("midside_theta", Verdict.PASS),
        ("corner_theta", Verdict.PASS),
        ("centre_offset_radial", Verdict.PASS),
    ]
    assert simple.verdict is Verdict.PASS
    guarded = reduce_fiducial_calibration(
        [CoordinateSet(marks)], limits=limits, decision_rule=DecisionRule.GUARD_BAND
    )
    radial = guarded.criteria[2]
    assert (radial.value, radial.tolerance, radial.unit) == (pytest.approx(24.5), 25.0, "um")
    assert radial.verdict is Verdict.CONDITIONAL_PASS
    assert guarded.verdict is Verdict.CONDITIONAL_PASS
    tight = reduce_fiducial_calibration(
        [CoordinateSet(marks)],
        limits=FiducialLimits(corner_theta_arcsec=5.0, centre_radial_um=25.0),
    )
    assert [c.verdict for c in tight.criteria] == [Verdict.FAIL, Verdict.PASS]
    assert tight.verdict is Verdict.FAIL


def test_a_criterion_without_its_marks_is_not_judged_and_says_so() -> None:
    r = reduce_fiducial_calibration(
        [CoordinateSet(WORKED)], limits=FiducialLimits(corner_theta_arcsec=30.0)
    )
    assert r.criteria == () and r.verdict is None
    assert [w.code for w in r.warnings if w.code == "criterion_not_applicable"] == [
        "criterion_not_applicable"
    ]


def test_an_unstated_squareness_that_the_positions_do_not_cancel_is_warned() -> None:
    one = reduce_fiducial_calibration([CoordinateSet(WORKED)])
    assert "comparator_squareness_unstated" in [w.code for w in one.warnings]
    stated = reduce_fiducial_calibration(
        [CoordinateSet(WORKED)], comparator=ComparatorCalibration(squareness_u_arcsec=1.0)
    )
    assert "comparator_squareness_unstated" not in [w.code for w in stated.warnings]
    turned = {m: (-y, x) for m, (x, y) in WORKED.items()}
    both = reduce_fiducial_calibration(
        [CoordinateSet(WORKED), CoordinateSet(turned, position_deg=90)]
    )
    assert "comparator_squareness_unstated" not in [w.code for w in both.warnings]


def test_sets_referred_to_different_origins_are_warned() -> None:
    moved = {m: (x + 0.5, y) for m, (x, y) in WORKED.items()}
    r = reduce_fiducial_calibration([CoordinateSet(WORKED), CoordinateSet(moved)])
    assert "origin_moved" in [w.code for w in r.warnings]
    again = reduce_fiducial_calibration([CoordinateSet(WORKED), CoordinateSet(WORKED)])
    assert "origin_moved" not in [w.code for w in again.warnings]
    assert not any(s.flagged for s in again.sets)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"sets": []}, "sets"),
        ({"sets": [CoordinateSet({**WORKED, "X": (0.0, 0.0)})]}, "sets[0].coordinates_mm.X"),
        ({"sets": [CoordinateSet({k: WORKED[k] for k in "NWS"})]}, "sets[0].coordinates_mm.E"),
        ({"sets": [CoordinateSet({"NW": (1.0, 1.0)})]}, "sets[0].coordinates_mm.SW"),
        ({"sets": [CoordinateSet({**WORKED, "N": (math.nan, 0.0)})]}, "sets[0].coordinates_mm.N"),
        ({"sets": [CoordinateSet({**WORKED, "N": (1.0,)})]}, "sets[0].coordinates_mm.N"),
        ({"sets": [CoordinateSet(WORKED, position_deg=45)]}, "sets[0].position_deg"),
        ({"sets": [CoordinateSet(WORKED, position_deg=90)]}, "sets[0].position_deg"),
        (
            {"sets": [CoordinateSet({**WORKED, "W": WORKED["E"], "E": WORKED["W"]})]},
            "sets[0].coordinates_mm",
        ),
        (
            {
                "sets": [
                    CoordinateSet(WORKED),
                    CoordinateSet({k: v for k, v in square_plate().items() if len(k) == 2}),
                ]
            },
            "sets[1].coordinates_mm",
        ),
        ({"coordinate_u_mm": -0.001}, "coordinate_u_mm"),
        ({"principal_point_mm": (0.0, math.inf)}, "principal_point_mm"),
        ({"principal_point_u_mm": -1.0}, "principal_point_u_mm"),
        ({"comparator": ComparatorCalibration(scale_error_ppm=2e4)}, "comparator.scale_error_ppm"),
        (
            {"comparator": ComparatorCalibration(squareness_u_arcsec=-1.0)},
            "comparator.squareness_u_arcsec",
        ),
        ({"limits": FiducialLimits(centre_radial_um=0.0)}, "limits.centre_radial_um"),
        ({"decision_rule": "lenient"}, "decision_rule"),
    ],
)
def test_bad_input_is_refused_naming_the_field(kwargs: dict, field: str) -> None:
    arguments = {"sets": [CoordinateSet(WORKED)], **kwargs}
    sets = arguments.pop("sets")
    with pytest.raises(FiducialCalibrationInputError) as caught:
        reduce_fiducial_calibration(sets, **arguments)
    assert caught.value.field == field
    assert str(caught.value)
    assert isinstance(caught.value, fiducial.FiducialInputError)


def test_misnamed_corners_are_refused() -> None:
    marks = square_plate()
    shifted = {**marks, "NW": marks["SW"], "SW": marks["SE"], "SE": marks["NE"], "NE": marks["NW"]}
    with pytest.raises(FiducialCalibrationInputError, match="corner marks lie turned"):
        reduce_fiducial_calibration([CoordinateSet(shifted)])
