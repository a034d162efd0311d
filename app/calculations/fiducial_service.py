"""Between the API's fiducial shapes and app.reductions.fiducial: a request to the
reduction's input, its result to a record (app.reductions.fiducial_record), a record to
the response."""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np

from app.calculations import fiducial_calibration_service as calibration
from app.calculations.fiducial_schemas import (
    COMPARATOR_FIELDS,
    MAX_READING_MM,
    FiducialReductionRequest,
    FiducialReductionResponse,
    NearFar,
    ReadingSetIn,
)
from app.errors import FieldError, InvalidInput
from app.reductions import fiducial
from app.reductions.angles import ARCSEC_PER_RAD
from app.reductions.fiducial_record import (
    BudgetLineRecord,
    FiducialRecord,
    SetRecord,
    WarningRecord,
)
from app.reductions.limits import PLAUSIBLE_MARK_SPAN_MM

MARKS = fiducial.MARKS


def _reading(value: float | NearFar) -> fiducial.Reading:
    if isinstance(value, NearFar):
        return fiducial.Reading(near=value.near, far=value.far)
    return fiducial.Reading(value=value)


def _check_plausible(request: FiducialReductionRequest) -> list[FieldError]:
    errors: list[FieldError] = []
    for i, reading_set in enumerate(request.sets):
        scale = 1.0 if reading_set.unit == fiducial.ReadingUnit.MM else request.division_mm
        if scale is None:
            continue
        for mark in MARKS:
            raw = getattr(reading_set.readings, mark)
            values = (raw.near, raw.far) if isinstance(raw, NearFar) else (raw,)
            if any(abs(v) * scale > MAX_READING_MM for v in values):
                hint = (
                    "; were these readings in divisions? Then set unit to 'div'"
                    if reading_set.unit == fiducial.ReadingUnit.MM
                    else "; check the division constant"
                )
                errors.append(
                    FieldError(
                        f"sets[{i}].readings.{mark}",
                        "within_micrometer_range",
                        f"a reading of {max(abs(v) for v in values) * scale:g} mm is beyond "
                        f"a micrometer's field (at most {MAX_READING_MM:g} mm){hint}",
                    )
                )
    return errors


def _raise_for(errors: list[FieldError]) -> None:
    if errors:
        raise InvalidInput("; ".join(f"{e.field}: {e.message}" for e in errors), errors=errors)


def request_errors(request: FiducialReductionRequest) -> list[FieldError]:
    """Every field of the request that cannot be used, whichever reduction it goes to."""
    errors: list[FieldError] = []
    needs_sets = request.method != fiducial.Method.COMPARATOR
    if needs_sets and not request.sets:
        errors.append(
            FieldError("sets", "required", f"the {request.method.value} method needs reading sets")
        )
    if (
        request.method == fiducial.Method.COMPARATOR
        and request.coordinates_mm is None
        and request.coordinate_sets is None
    ):
        errors.append(
            FieldError(
                "coordinates_mm",
                "required",
                "the comparator method needs the coordinates of the marks: N, W, S and E, "
                "the corners NW, SW, SE and NE, or all eight (or coordinate_sets)",
            )
        )
    errors += calibration.check_request(request)
    if (
        any(s.unit == fiducial.ReadingUnit.DIV for s in request.sets)
        and request.division_mm is None
    ):
        errors.append(
            FieldError(
                "division_mm",
                "required",
                "readings in divisions need the micrometer's division constant (mm per division)",
            )
        )
    if (request.s_ac_mm is None) != (request.s_bd_mm is None):
        missing = "s_ac_mm" if request.s_ac_mm is None else "s_bd_mm"
        errors.append(FieldError(missing, "both_diagonals", "give both diagonals, or neither"))
    if needs_sets and request.s_mm is None and request.s_ac_mm is None:
        errors.append(
            FieldError(
                "s_mm", "required", "give the distance between opposite marks, or both diagonals"
            )
        )
    errors += _check_plausible(request)
    return errors


def to_fiducial_input(request: FiducialReductionRequest) -> fiducial.FiducialInput:
    """The reduction's input, or InvalidInput naming every field that cannot be used."""
    _raise_for(request_errors(request))
    coordinates = None
    if request.coordinates_mm is not None:
        coordinates = tuple(request.coordinates_mm.given()[m] for m in MARKS)
    return fiducial.FiducialInput(
        method=request.method,
        sets=tuple(_reading_set(s, i) for i, s in enumerate(request.sets)),
        coordinates_mm=coordinates,
        s_mm=request.s_mm,
        s_ac_mm=request.s_ac_mm,
        s_bd_mm=request.s_bd_mm,
        s_u_mm=request.s_u_mm,
        division_mm=request.division_mm,
        division_u_mm=request.division_u_mm,
        reading_u_div=request.reading_u_div,
        reading_u_mm=request.reading_u_mm,
        master_deviation_arcsec=request.master_deviation_arcsec,
        master_u_arcsec=request.master_u_arcsec,
        tolerance_arcsec=request.tolerance_arcsec,
        decision_rule=request.decision_rule,
    )


def _reading_set(reading_set: ReadingSetIn, index: int) -> fiducial.ReadingSet:
    readings = tuple(_reading(getattr(reading_set.readings, m)) for m in MARKS)
    return fiducial.ReadingSet(
        orientation=reading_set.orientation,
        unit=reading_set.unit,
        readings=(readings[0], readings[1], readings[2], readings[3]),
        label=f"set {index + 1}",
    )


def _set_record(result: fiducial.SetResult) -> SetRecord:
    offset = result.rotation_offset_rad
    return SetRecord(
        index=result.index,
        label=result.label,
        orientation=result.orientation,
        is_control=result.is_control,
        theta_rad=result.theta_rad,
        theta_arcsec=result.theta_arcsec,
        signed_sum_mm=result.signed_sum_mm,
        rotation_offset_arcmin=None if offset is None else offset * ARCSEC_PER_RAD / 60.0,
        expanded_uncertainty_arcsec=result.expanded_uncertainty_arcsec,
        dot_diameters_mm=tuple(result.dot_diameters_mm),
    )


def _unit_slip_warnings(request: FiducialReductionRequest) -> list[WarningRecord]:
    """A warning when the comparator's marks span what no plate does: the coordinates are
    probably in another unit (µm, cm) than mm. Not an error: the numbers are possible."""
    if request.coordinates_mm is None:
        return []
    low, high = PLAUSIBLE_MARK_SPAN_MM
    spans = [
        math.dist(getattr(request.coordinates_mm, a), getattr(request.coordinates_mm, b))
        for a, b in (("N", "S"), ("W", "E"))
    ]
    if all(low <= span <= high for span in spans):
        return []
    return [
        WarningRecord(
            code="coordinates_unit",
            message=f"opposite marks lie {min(spans):.4g} mm and {max(spans):.4g} mm apart; "
            f"a plate's lie {low:g} to {high:g} mm apart: are the coordinates in mm?",
        )
    ]


def _check_finite(result: fiducial.FiducialResult, request: FiducialReductionRequest) -> None:
    """Refuse a result that is not a number: it must never be stored or certified."""
    figures = [
        result.theta_rad,
        result.standard_uncertainty_rad,
        result.expanded_uncertainty_arcsec,
        *(s.theta_rad for s in (*result.controls, *result.sets)),
        *(s.expanded_uncertainty_arcsec for s in (*result.controls, *result.sets)),
        *(c.standard_uncertainty_arcsec for c in result.budget),
    ]
    if not np.isfinite(np.asarray(figures, dtype=float)).all():
        field = "coordinates_mm" if request.method == fiducial.Method.COMPARATOR else "sets"
        raise InvalidInput.on(
            field,
            "finite_result",
            "these inputs give a reduction that is not a finite number; check their units",
        )


def response_of(record: FiducialRecord) -> FiducialReductionResponse:
    """The API's response: the record's fields, as they are stored."""
    return FiducialReductionResponse.model_validate(record, from_attributes=True)


def reduce_request(request: FiducialReductionRequest) -> FiducialReductionResponse:
    """The response of spec/api.md (:func:`reduce_record` as the API's shape)."""
    return response_of(reduce_record(request))


def reduce_record(request: FiducialReductionRequest) -> FiducialRecord:
    """The result: Method C's fields, and for the comparator method the fiducial
    calibration's beside them (fiducial_calibration_service)."""
    if request.method is not fiducial.Method.COMPARATOR:
        return _reduce_readings(request)
    if calibration.is_method_c(request):
        response = _reduce_readings(request)
        return calibration.merge_into_method_c(
            request, response, calibration.reduce_calibration(request)
        )
    errors = request_errors(request)
    if request.sets:
        errors.append(
            FieldError(
                "sets",
                "comparator_coordinates",
                "the comparator method reduces coordinates; reading sets belong to the "
                "superposition and right-angle master methods",
            )
        )
    _raise_for(errors)
    return calibration.calibration_record(request, calibration.reduce_calibration(request))


def _reduce_readings(request: FiducialReductionRequest) -> FiducialRecord:
    try:
        with np.errstate(all="ignore"):
            result = fiducial.reduce_fiducial(to_fiducial_input(request))
    except fiducial.FiducialInputError as exc:
        raise InvalidInput.on(exc.field, "fiducial", str(exc)) from exc
    except (ArithmeticError, ValueError) as exc:
        # Overflow or a domain error inside the reduction: the inputs, not the server.
        raise InvalidInput.on(
            "body", "finite_result", f"these inputs cannot be reduced ({exc}); check their units"
        ) from exc
    _check_finite(result, request)
    return FiducialRecord(
        method=result.method,
        theta_rad=result.theta_rad,
        theta_arcsec=result.theta_arcsec,
        first_quadrant_dms=result.first_quadrant_dms,
        standard_uncertainty_arcsec=result.standard_uncertainty_rad * ARCSEC_PER_RAD,
        expanded_uncertainty_arcsec=result.expanded_uncertainty_arcsec,
        coverage_factor=result.coverage_factor,
        verdict=result.verdict,
        tolerance_arcsec=result.tolerance_arcsec,
        decision_rule=result.decision_rule,
        controls=tuple(_set_record(s) for s in result.controls),
        sets=tuple(_set_record(s) for s in result.sets),
        rotation_offset_arcmin=result.rotation_offset_arcmin,
        s_ac_mm=result.s_ac_mm,
        s_bd_mm=result.s_bd_mm,
        diagonal_correction_applied=result.diagonal_correction_applied,
        budget=tuple(
            BudgetLineRecord(
                name=c.name,
                kind=c.kind,
                standard_uncertainty_arcsec=c.standard_uncertainty_arcsec,
                note=c.note,
                stated=c.stated,
            )
            for c in result.budget
        ),
        warnings=(
            *(
                WarningRecord(code=w.code, message=w.message, set_index=w.set_index, mark=w.mark)
                for w in result.warnings
            ),
            *_unit_slip_warnings(request),
        ),
        algorithm_version=result.algorithm_version,
    )


def inputs_digest(request: FiducialReductionRequest) -> tuple[dict[str, Any], str]:
    """The request as canonical JSON, and the SHA-256 of that JSON with the algorithm
    version: two results with the same digest were computed from the same inputs."""
    inputs = request.model_dump(mode="json")
    # Fields a request leaves out stay out, so that a digest stored before the fiducial
    # calibration's fields existed is still the digest of the same request.
    for name in COMPARATOR_FIELDS:
        if inputs[name] is None:
            del inputs[name]
    if inputs["coordinates_mm"] is not None:
        inputs["coordinates_mm"] = {
            k: v for k, v in inputs["coordinates_mm"].items() if v is not None
        }
    canonical = json.dumps(
        {"algorithm_version": fiducial.ALGORITHM_VERSION, "inputs": inputs},
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return inputs, hashlib.sha256(canonical.encode()).hexdigest()
