"""A fiducial result as a record (app.reductions.fiducial_record): what a session stores as
its result's detail is the record's JSON, the API's response has the record's fields in its
order, and a stored detail reads back into the record it was written from."""

from __future__ import annotations

import dataclasses
import json
from typing import Any

import pytest
from pydantic import BaseModel

from app.calculations import fiducial_schemas as schemas
from app.calculations.fiducial_schemas import PAPER_REQUEST, FiducialReductionRequest
from app.calculations.fiducial_service import reduce_record, response_of
from app.reductions import fiducial_record as records
from app.reductions.conformity import Verdict
from app.reductions.fiducial_record import FiducialRecord, read_record, record_json

WORKED_COMPARATOR: dict[str, Any] = {
    "method": "comparator",
    "coordinates_mm": {
        "N": [112.006, 0.021],
        "W": [-0.021, 112.031],
        "S": [-111.994, -0.009],
        "E": [0.018, -111.987],
    },
    "principal_point_mm": [0.0, 0.0],
    "principal_point_source": "the camera's report",
    "coordinate_u_mm": 0.001,
    "centre_tolerance_um": 25.0,
}
SHAPES: dict[type, type[BaseModel]] = {
    records.FiducialRecord: schemas.FiducialReductionResponse,
    records.SetRecord: schemas.SetOut,
    records.BudgetLineRecord: schemas.BudgetLineOut,
    records.WarningRecord: schemas.WarningOut,
    records.MarkRecord: schemas.MarkOut,
    records.CriterionRecord: schemas.CriterionOut,
    records.CoordinateSetRecord: schemas.CoordinateSetOut,
    records.CentreDifferenceRecord: schemas.CentreDifferenceOut,
}


def _record(body: dict[str, Any]) -> FiducialRecord:
    return reduce_record(FiducialReductionRequest.model_validate(body))


def _with_as_found() -> FiducialRecord:
    return dataclasses.replace(_record(PAPER_REQUEST), as_found=_record(WORKED_COMPARATOR))


def test_every_record_has_one_response_shape_with_its_fields_in_its_order() -> None:
    assert set(SHAPES) == set(records.RECORDS)
    for record, shape in SHAPES.items():
        assert [f.name for f in dataclasses.fields(record)] == list(shape.model_fields), shape


@pytest.mark.parametrize(
    "make", [lambda: _record(PAPER_REQUEST), lambda: _record(WORKED_COMPARATOR), _with_as_found]
)
def test_the_stored_json_is_the_responses_json_to_the_byte(make: Any) -> None:
    record = make()
    stored = record_json(record)
    # The response's own dump is how a detail was written before the record: the same text.
    answered = response_of(record).model_dump(mode="json")
    assert json.dumps(stored) == json.dumps(answered)
    assert read_record(json.loads(json.dumps(stored))) == record


def test_a_detail_stored_before_the_fiducial_calibration_reads_with_its_defaults() -> None:
    stored = record_json(_record(PAPER_REQUEST))
    # The fields a result had before the fiducial calibration, its budget lines without
    # "stated", and a key this version does not know.
    old = json.loads(json.dumps({k: stored[k] for k in list(stored)[:19]}))
    for line in old["budget"]:
        del line["stated"]
    old["unknown_later_field"] = 1
    read = read_record(old)
    assert read.as_found is None and read.criteria is None and read.marks is None
    assert all(line.stated for line in read.budget)
    budget = [{**line, "stated": True} for line in stored["budget"]]
    assert record_json(read) == {**stored, "budget": budget}


def test_a_detail_without_a_required_field_is_refused_by_name() -> None:
    stored = record_json(_record(PAPER_REQUEST))
    del stored["theta_rad"]
    with pytest.raises(ValueError, match="theta_rad"):
        read_record(stored)


def test_the_record_writes_plain_json_values() -> None:
    record = dataclasses.replace(
        _record(WORKED_COMPARATOR), coverage_factor=2, verdict=Verdict.FAIL
    )
    stored = record_json(record)
    assert stored["coverage_factor"] == 2.0 and isinstance(stored["coverage_factor"], float)
    assert stored["verdict"] == "fail"
    assert isinstance(stored["fiducial_centre_mm"], list)
    assert isinstance(stored["marks"][0], dict)
