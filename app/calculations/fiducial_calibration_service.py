"""Between the comparator request and app.reductions.fiducial_calibration.

A comparator request reduces the fiducial calibration (fiducial-calibration.md): corners,
distances, the fiducial centre and a verdict per criterion. A request of one set of the
four midside marks without the comparator's calibration is what the comparator method
always took: its ϑ, budget and warnings stay those of Method C
(:mod:`app.reductions.fiducial`), the calibration's fields are added beside them.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any

from app.calculations.fiducial_schemas import COMPARATOR_FIELDS, FiducialReductionRequest
from app.errors import FieldError, InvalidInput
from app.reductions import fiducial
from app.reductions import fiducial_calibration as fc
from app.reductions.angles import ARCSEC_PER_RAD
from app.reductions.conformity import Verdict
from app.reductions.fiducial_record import (
    BudgetLineRecord,
    CentreDifferenceRecord,
    CoordinateSetRecord,
    CriterionRecord,
    FiducialRecord,
    MarkRecord,
    WarningRecord,
)

MIDSIDE = fc.PAIR_MARKS[fc.Pair.MIDSIDE]
CORNERS = fc.PAIR_MARKS[fc.Pair.CORNER]
WORST_FIRST = (Verdict.FAIL, Verdict.CONDITIONAL_FAIL, Verdict.CONDITIONAL_PASS, Verdict.PASS)

METHOD_C_OWN = {"comparator_squareness_unstated"}
"""Warnings Method C's budget already answers (its line for the comparator's squareness)."""

_SET_FIELD = re.compile(r"^sets\[(\d+)\]")
_LIMIT_FIELDS = {
    "limits.midside_theta_arcsec": "tolerance_arcsec",
    "limits.corner_theta_arcsec": "corner_tolerance_arcsec",
    "limits.centre_radial_um": "centre_tolerance_um",
}


def coordinate_sets(request: FiducialReductionRequest) -> list[fc.CoordinateSet]:
    """The request's coordinate sets: coordinates_mm as one set, or coordinate_sets."""
    if request.coordinate_sets is not None:
        return [
            fc.CoordinateSet(s.coordinates_mm.given(), s.position_deg, s.label or f"set {i + 1}")
            for i, s in enumerate(request.coordinate_sets)
        ]
    assert request.coordinates_mm is not None
    return [fc.CoordinateSet(request.coordinates_mm.given(), 0, "set 1")]


def is_method_c(request: FiducialReductionRequest) -> bool:
    """One set of exactly the four midside marks, no comparator calibration: Method C."""
    coordinates = request.coordinates_mm
    return (
        coordinates is not None
        and request.coordinate_sets is None
        and request.comparator is None
        and set(coordinates.given()) == set(MIDSIDE)
    )


def check_request(request: FiducialReductionRequest) -> list[FieldError]:
    """The rules between the calibration's fields that the schema cannot state alone."""
    errors: list[FieldError] = []
    if request.method is not fiducial.Method.COMPARATOR:
        for name in COMPARATOR_FIELDS:
            if getattr(request, name) is not None:
                errors.append(
                    FieldError(name, "comparator_only", f"{name} belongs to the comparator method")
                )
        return errors
    if request.coordinates_mm is not None and request.coordinate_sets is not None:
        errors.append(
            FieldError(
                "coordinate_sets",
                "one_of",
                "give coordinates_mm (one set) or coordinate_sets (several), not both",
            )
        )
    if (
        request.coordinate_u_mm is not None
        and request.reading_u_mm is not None
        and request.coordinate_u_mm != request.reading_u_mm
    ):
        errors.append(
            FieldError(
                "coordinate_u_mm",
                "one_of",
                "coordinate_u_mm and reading_u_mm both state the coordinates' uncertainty: "
                "give one",
            )
        )
    if request.principal_point_mm is None:
        for name in ("principal_point_u_mm", "principal_point_source"):
            if getattr(request, name) is not None:
                errors.append(
                    FieldError(
                        name,
                        "with_principal_point",
                        f"{name} describes principal_point_mm: give that too, or neither",
                    )
                )
    return errors


def principal_point_fields(request: FiducialReductionRequest) -> dict[str, Any]:
    """What the response says of the principal point beyond its coordinates: whether one
    was stated (else the offset is from the frame's origin), its uncertainty and source."""
    stated = request.principal_point_mm is not None
    return {
        "principal_point_stated": stated,
        "principal_point_u_mm": (request.principal_point_u_mm or 0.0) if stated else None,
        "principal_point_source": request.principal_point_source,
    }


def _field(path: str, request: FiducialReductionRequest) -> str:
    if path in _LIMIT_FIELDS:
        return _LIMIT_FIELDS[path]
    if request.coordinate_sets is None:
        return _SET_FIELD.sub("", path).lstrip(".") or "coordinates_mm"
    return _SET_FIELD.sub(r"coordinate_sets[\1]", path)


def _limits(request: FiducialReductionRequest, marks: set[str]) -> fc.FiducialLimits:
    # The midside limit judges the midside pair, and (unless the specification states its
    # own) the corner pair too; a limit stated for marks not measured is reported as such.
    has_midside, has_corners = bool(marks & set(MIDSIDE)), bool(marks & set(CORNERS))
    corner = request.corner_tolerance_arcsec
    if corner is None and has_corners:
        corner = request.tolerance_arcsec
    return fc.FiducialLimits(
        midside_theta_arcsec=request.tolerance_arcsec if has_midside or not has_corners else None,
        corner_theta_arcsec=corner,
        centre_radial_um=request.centre_tolerance_um,
    )


def reduce_calibration(request: FiducialReductionRequest) -> fc.FiducialCalibrationResult:
    sets = coordinate_sets(request)
    marks = {m for s in sets for m in s.coordinates_mm}
    comparator = request.comparator
    u = request.coordinate_u_mm if request.coordinate_u_mm is not None else request.reading_u_mm
    try:
        return fc.reduce_fiducial_calibration(
            sets,
            principal_point_mm=request.principal_point_mm or (0.0, 0.0),
            principal_point_u_mm=request.principal_point_u_mm or 0.0,
            comparator=None
            if comparator is None
            else fc.ComparatorCalibration(**comparator.model_dump()),
            coordinate_u_mm=u,
            limits=_limits(request, marks),
            decision_rule=request.decision_rule,
        )
    except fc.FiducialCalibrationInputError as exc:
        field = _field(exc.field, request)
        raise InvalidInput.on(field, "fiducial_calibration", str(exc)) from exc


def _worst(verdicts: list[Verdict]) -> Verdict:
    return next(v for v in WORST_FIRST if v in verdicts)


def calibration_fields(result: fc.FiducialCalibrationResult) -> dict[str, Any]:
    """The response fields of the fiducial calibration, beside those of Method C."""
    corner = result.corner
    difference = result.centre_difference
    return {
        "corner_theta_arcsec": result.corner_theta_arcsec,
        "corner_expanded_uncertainty_arcsec": (
            None if corner is None else corner.expanded_uncertainty_arcsec
        ),
        "distances_mm": result.distances_mm,
        "distances_expanded_u_mm": {d.name: d.expanded_uncertainty_mm for d in result.distances},
        "fiducial_centre_mm": result.fiducial_centre_mm,
        "corner_centre_mm": result.corner_centre_mm,
        "principal_point_mm": result.principal_point_mm,
        "centre_offset_um": result.centre_offset_um,
        "centre_offset_radial_um": result.centre_offset_radial_um,
        "centre_offset_expanded_u_um": result.centre_offset_expanded_u_um,
        "centre_difference": None
        if difference is None
        else CentreDifferenceRecord(
            difference_um=difference.difference_um,
            length_um=difference.length_um,
            expanded_u_um=difference.expanded_u_um,
        ),
        "marks": tuple(
            MarkRecord(
                name=m.name,
                x_mm=m.x_mm,
                y_mm=m.y_mm,
                expanded_u_x_mm=m.expanded_u_x_mm,
                expanded_u_y_mm=m.expanded_u_y_mm,
            )
            for m in result.marks
        ),
        "coordinate_sets": tuple(
            CoordinateSetRecord(
                index=s.index,
                label=s.label,
                position_deg=s.position_deg,
                turn_deg=s.turn_deg,
                midside_theta_arcsec=s.midside_theta_arcsec,
                corner_theta_arcsec=s.corner_theta_arcsec,
                fiducial_centre_mm=s.fiducial_centre_mm,
                corner_centre_mm=s.corner_centre_mm,
                flagged=s.flagged,
            )
            for s in result.sets
        ),
        "criteria": tuple(
            CriterionRecord(
                name=c.name,
                value=c.value,
                expanded_uncertainty=c.expanded_uncertainty,
                tolerance=c.tolerance,
                unit=c.unit,
                verdict=c.verdict,
            )
            for c in result.criteria
        ),
        "calibration_algorithm_version": result.algorithm_version,
    }


def merge_into_method_c(
    request: FiducialReductionRequest,
    response: FiducialRecord,
    result: fc.FiducialCalibrationResult,
) -> FiducialRecord:
    """Method C's response with the calibration's fields; the verdict is that of every
    criterion (Method C's alone when the midside limit is the only one)."""
    known = {w.code for w in response.warnings}
    extra = [
        WarningRecord(code=w.code, message=w.message)
        for w in result.warnings
        if w.code not in METHOD_C_OWN
    ]
    verdicts = [response.verdict] + [c.verdict for c in result.criteria]
    return dataclasses.replace(
        response,
        **calibration_fields(result),
        **principal_point_fields(request),
        verdict=_worst(verdicts),
        warnings=(*response.warnings, *(w for w in extra if w.code not in known)),
    )


def calibration_record(
    request: FiducialReductionRequest, result: fc.FiducialCalibrationResult
) -> FiducialRecord:
    """The whole response from the calibration: corners, several sets or the comparator's
    calibration, where Method C does not apply."""
    stated = result.midside or result.corner
    assert stated is not None and result.verdict is not None
    midside = result.midside
    return FiducialRecord(
        method=request.method,
        theta_rad=result.theta_rad,
        theta_arcsec=result.theta_arcsec,
        first_quadrant_dms=result.first_quadrant_dms,
        standard_uncertainty_arcsec=stated.standard_uncertainty_rad * ARCSEC_PER_RAD,
        expanded_uncertainty_arcsec=result.expanded_uncertainty_arcsec,
        coverage_factor=result.coverage_factor,
        verdict=result.verdict,
        tolerance_arcsec=request.tolerance_arcsec,
        decision_rule=result.decision_rule,
        controls=(),
        sets=(),
        rotation_offset_arcmin=None,
        s_ac_mm=None if midside is None else midside.distances[0].distance_mm,
        s_bd_mm=None if midside is None else midside.distances[1].distance_mm,
        diagonal_correction_applied=False,
        budget=tuple(
            BudgetLineRecord(
                name=c.name,
                kind=c.kind,
                standard_uncertainty_arcsec=c.standard_uncertainty_arcsec,
                note=c.note,
                stated=c.stated,
            )
            for c in stated.budget
            if c.included
        ),
        warnings=tuple(WarningRecord(code=w.code, message=w.message) for w in result.warnings),
        algorithm_version=result.algorithm_version,
        **calibration_fields(result),
        **principal_point_fields(request),
    )
