"""A fiducial reduction's result as a record: what Method C (:mod:`app.reductions.fiducial`)
and the fiducial calibration (:mod:`app.reductions.fiducial_calibration`) give, in the names
and units it is stored, shown and certified in, and its JSON values.

A session's stored result (``SessionResult.detail``) is :func:`record_json` of a
:class:`FiducialRecord`; every reader takes it back with :func:`read_record`. The REST API's
response (``app.calculations.fiducial_schemas.FiducialReductionResponse``) is made from a
record and has its fields, in its order, so the stored JSON and the API's JSON are one shape.

The JSON is written field by field in declaration order, from each field's declared type
(a float as a float, an enum as its value, a tuple as a list, a record as an object), so a
stored detail stays byte for byte what it was: certificates and stored results depend on it.
Reading fills a field the JSON leaves out with its default (results stored before the
fiducial calibration have none of its fields) and ignores keys it does not know.
"""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Callable, Mapping
from enum import Enum
from functools import cache
from typing import Any, Union, get_args, get_origin, get_type_hints

from app.reductions.conformity import DecisionRule, Verdict
from app.reductions.fiducial import Method, Orientation


@dataclasses.dataclass(frozen=True, slots=True)
class WarningRecord:
    code: str
    message: str
    set_index: int | None = None
    """The set it is about (its index in sets), if one."""
    mark: str | None = None
    """The mark it points at, if one."""


@dataclasses.dataclass(frozen=True, slots=True)
class SetRecord:
    index: int
    label: str
    orientation: Orientation
    is_control: bool
    theta_rad: float
    theta_arcsec: float
    signed_sum_mm: float
    rotation_offset_arcmin: float | None
    expanded_uncertainty_arcsec: float
    dot_diameters_mm: tuple[float | None, ...]


@dataclasses.dataclass(frozen=True, slots=True)
class BudgetLineRecord:
    name: str
    kind: str
    standard_uncertainty_arcsec: float
    note: str
    stated: bool = True
    """False when the input uncertainty behind the line was not given (counted as zero)."""


@dataclasses.dataclass(frozen=True, slots=True)
class MarkRecord:
    name: str
    x_mm: float
    y_mm: float
    expanded_u_x_mm: float
    expanded_u_y_mm: float


@dataclasses.dataclass(frozen=True, slots=True)
class CriterionRecord:
    name: str
    """midside_theta, corner_theta or centre_offset_radial"""
    value: float
    expanded_uncertainty: float
    tolerance: float
    unit: str
    verdict: Verdict


@dataclasses.dataclass(frozen=True, slots=True)
class CoordinateSetRecord:
    index: int
    label: str
    position_deg: int
    turn_deg: float
    midside_theta_arcsec: float | None
    corner_theta_arcsec: float | None
    fiducial_centre_mm: tuple[float, float] | None
    corner_centre_mm: tuple[float, float] | None
    flagged: bool


@dataclasses.dataclass(frozen=True, slots=True)
class CentreDifferenceRecord:
    difference_um: tuple[float, float]
    length_um: float
    expanded_u_um: float


@dataclasses.dataclass(frozen=True, slots=True)
class FiducialRecord:
    """One fiducial result. ``as_found``: a session's result with an adjustment is the
    as-left reduction with the as-found one here (app/sessions/conditions)."""

    method: Method
    theta_rad: float
    theta_arcsec: float
    first_quadrant_dms: str
    standard_uncertainty_arcsec: float
    expanded_uncertainty_arcsec: float
    coverage_factor: float
    verdict: Verdict
    tolerance_arcsec: float
    decision_rule: DecisionRule
    controls: tuple[SetRecord, ...]
    sets: tuple[SetRecord, ...]
    rotation_offset_arcmin: float | None
    s_ac_mm: float | None
    s_bd_mm: float | None
    diagonal_correction_applied: bool
    budget: tuple[BudgetLineRecord, ...]
    warnings: tuple[WarningRecord, ...]
    algorithm_version: str
    # The fiducial calibration (method comparator); absent from results stored before it.
    corner_theta_arcsec: float | None = None
    corner_expanded_uncertainty_arcsec: float | None = None
    distances_mm: dict[str, float] | None = None
    distances_expanded_u_mm: dict[str, float] | None = None
    fiducial_centre_mm: tuple[float, float] | None = None
    corner_centre_mm: tuple[float, float] | None = None
    principal_point_mm: tuple[float, float] | None = None
    principal_point_stated: bool | None = None
    principal_point_u_mm: float | None = None
    principal_point_source: str | None = None
    centre_offset_um: tuple[float, float] | None = None
    centre_offset_radial_um: float | None = None
    centre_offset_expanded_u_um: float | None = None
    centre_difference: CentreDifferenceRecord | None = None
    marks: tuple[MarkRecord, ...] | None = None
    coordinate_sets: tuple[CoordinateSetRecord, ...] | None = None
    criteria: tuple[CriterionRecord, ...] | None = None
    calibration_algorithm_version: str | None = None
    as_found: FiducialRecord | None = None


RECORDS = (
    FiducialRecord,
    SetRecord,
    BudgetLineRecord,
    WarningRecord,
    MarkRecord,
    CriterionRecord,
    CoordinateSetRecord,
    CentreDifferenceRecord,
)

Convert = Callable[[Any], Any]
_SCALARS: dict[Any, Convert] = {float: float, int: int, bool: bool, str: str}


def _fields(cls: Any) -> list[tuple[str, Any, bool]]:
    """Each field's name, declared type and whether it has a default, in order."""
    hints = get_type_hints(cls)
    return [
        (f.name, hints[f.name], f.default is not dataclasses.MISSING)
        for f in dataclasses.fields(cls)
    ]


def _optional(hint: Any) -> tuple[Any, bool]:
    """``X`` of ``X | None`` (the only unions here), and whether it was optional."""
    if get_origin(hint) in (Union, types.UnionType):
        (inner,) = (a for a in get_args(hint) if a is not type(None))
        return inner, True
    return hint, False


def _or_none(convert: Convert) -> Convert:
    return lambda value: None if value is None else convert(value)


@cache
def _writer(hint: Any) -> Convert:
    """How a value of the declared type becomes JSON values, worked out once per type."""
    inner, optional = _optional(hint)
    write = _plain_writer(inner)
    return _or_none(write) if optional else write


def _plain_writer(hint: Any) -> Convert:
    origin, args = get_origin(hint), get_args(hint)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            each = _writer(args[0])
            return lambda value: [each(v) for v in value]
        parts = [_writer(a) for a in args]
        return lambda value: [w(v) for w, v in zip(parts, value, strict=True)]
    if origin is dict:
        each = _writer(args[1])
        return lambda value: {str(k): each(v) for k, v in value.items()}
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        # Resolved on first use: a record may hold records of its own type (as_found). The
        # list is made whole before it is stored, so a thread never sees half of it.
        resolved: list[list[tuple[str, Convert]]] = []

        def write_record(value: Any) -> dict[str, Any]:
            if not resolved:
                resolved.append([(name, _writer(h)) for name, h, _ in _fields(hint)])
            return {name: write(getattr(value, name)) for name, write in resolved[0]}

        return write_record
    if isinstance(hint, type) and issubclass(hint, Enum):
        enum = hint
        return lambda value: enum(value).value
    return _SCALARS[hint]


@cache
def _reader(hint: Any) -> Convert:
    """How JSON values become a value of the declared type, worked out once per type."""
    inner, optional = _optional(hint)
    read = _plain_reader(inner)
    return _or_none(read) if optional else read


def _plain_reader(hint: Any) -> Convert:
    origin, args = get_origin(hint), get_args(hint)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            each = _reader(args[0])
            return lambda value: tuple(each(v) for v in value)
        parts = [_reader(a) for a in args]
        return lambda value: tuple(r(v) for r, v in zip(parts, value, strict=True))
    if origin is dict:
        each = _reader(args[1])
        return lambda value: {str(k): each(v) for k, v in value.items()}
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        cls = hint
        resolved: list[list[tuple[str, Convert, bool]]] = []

        def read_record(data: Mapping[str, Any]) -> Any:
            if not resolved:
                resolved.append([(name, _reader(h), has) for name, h, has in _fields(cls)])
            values: dict[str, Any] = {}
            for name, read, has_default in resolved[0]:
                if name in data:
                    values[name] = read(data[name])
                elif not has_default:
                    raise ValueError(f"a stored {cls.__name__} has no {name}")
            return cls(**values)

        return read_record
    if isinstance(hint, type) and issubclass(hint, Enum):
        return hint
    return _SCALARS[hint]


def record_json(record: FiducialRecord) -> dict[str, Any]:
    """The record as JSON values: what a session's result stores as its detail."""
    result: dict[str, Any] = _writer(FiducialRecord)(record)
    return result


def read_record(detail: Mapping[str, Any]) -> FiducialRecord:
    """A stored detail (:func:`record_json`, or a result stored before some fields were)."""
    result: FiducialRecord = _reader(FiducialRecord)(detail)
    return result
