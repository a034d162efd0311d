"""As found and as left: a camera adjusted during its calibration is measured before the
adjustment ("as found") and after it ("as left") in one session. Each reading set says
which (``ReadingSet.condition``; none means as left, so a session of one condition is as
it always was); each group is reduced on its own, and the result is the as-left one with
the as-found one beside it (``FiducialRecord.as_found``). The statement of
conformity is made on the as-left result."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass, replace
from enum import StrEnum
from typing import Any, TypeVar

from app.calculations.fiducial_schemas import FiducialReductionRequest
from app.calculations.fiducial_service import inputs_digest, reduce_record
from app.errors import FieldError, InvalidInput
from app.reductions import fiducial
from app.reductions.fiducial_record import FiducialRecord


class Condition(StrEnum):
    AS_FOUND = "as_found"
    AS_LEFT = "as_left"


CONDITION_TEXT = {
    Condition.AS_FOUND: "as found (before adjustment)",
    Condition.AS_LEFT: "as left (after adjustment)",
}


def is_as_found(condition: str | None) -> bool:
    return condition == Condition.AS_FOUND.value


Rows = TypeVar("Rows", bound=Sequence[Any])


def split_by_condition(sets: Sequence[Rows]) -> tuple[list[Rows], list[Rows]]:
    """The sets (each a sequence of rows carrying their set's ``condition``) as left and as
    found, each group in the order given."""
    left = [s for s in sets if not is_as_found(s[0].condition)]
    found = [s for s in sets if is_as_found(s[0].condition)]
    return left, found


def as_left_needed() -> InvalidInput:
    return InvalidInput.on(
        "condition",
        "as_left_needed",
        "the session has sets measured as found but none as left: mark the sets measured "
        "after the adjustment as left (a session of one condition needs no marking)",
    )


@dataclass(frozen=True)
class SessionRequests:
    """A session's reduction requests: as left (every set of a session of one condition),
    and as found when some sets were measured before an adjustment."""

    as_left: FiducialReductionRequest
    as_found: FiducialReductionRequest | None = None


def reduce_conditions(requests: SessionRequests) -> FiducialRecord:
    """The as-left reduction, carrying the as-found one (if any) as ``as_found``."""
    response = reduce_record(requests.as_left)
    if requests.as_found is None:
        return response
    try:
        found = reduce_record(requests.as_found)
    except InvalidInput as exc:
        # The as-found sets are counted among themselves: say which group a field is of.
        errors = [
            FieldError(f"as_found.{e.field}", e.rule, f"as found: {e.message}") for e in exc.errors
        ]
        raise InvalidInput(f"The sets measured as found: {exc.detail}", errors=errors) from exc
    return replace(response, as_found=found)


def conditions_digest(requests: SessionRequests) -> tuple[dict[str, Any], str]:
    """The stored inputs and their SHA-256. One condition: exactly ``inputs_digest`` (so a
    session's digest is what it always was); both: the as-left request with the as-found
    one under ``as_found``, hashed as one canonical JSON with the algorithm version."""
    inputs, digest = inputs_digest(requests.as_left)
    if requests.as_found is None:
        return inputs, digest
    inputs = {**inputs, "as_found": inputs_digest(requests.as_found)[0]}
    canonical = json.dumps(
        {"algorithm_version": fiducial.ALGORITHM_VERSION, "inputs": inputs},
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return inputs, hashlib.sha256(canonical.encode()).hexdigest()
