"""A horizon reduction's refusals as the app's errors, for the stateless API and the stored
flights alike (one wording, one rule): the reduction's own input error, and a result that
overflowed. No API shape here: the horizon domain uses these without the API's."""

from __future__ import annotations

import dataclasses

import numpy as np

from app.errors import FieldError, InvalidInput
from app.reductions import horizon


def invalid_input(exc: horizon.HorizonInputError) -> InvalidInput:
    """The reduction's refusal as a 422 naming every field (paths are the REST body's)."""
    errors = [FieldError(field, "horizon", message) for field, message in exc.errors]
    return InvalidInput("; ".join(f"{e.field}: {e.message}" for e in errors[:5]), errors=errors)


def check_finite(result: horizon.HorizonBatchResult) -> None:
    """InvalidInput naming the first exposure whose figures overflowed."""
    bad = np.zeros(len(result.ids), dtype=bool)
    for field in dataclasses.fields(result):
        value = getattr(result, field.name)
        if isinstance(value, np.ndarray) and value.dtype.kind == "f" and len(value) == len(bad):
            bad |= np.isinf(value).reshape(len(bad), -1).any(axis=1)
    for camera in result.per_camera.values():
        for field in dataclasses.fields(camera):
            value = getattr(camera, field.name)
            if isinstance(value, np.ndarray) and value.dtype.kind == "f" and len(value) == len(bad):
                bad |= np.isinf(value).reshape(len(bad), -1).any(axis=1)
    if bad.any():
        index = int(np.flatnonzero(bad)[0])
        raise InvalidInput.on(
            f"exposures[{index}]",
            "finite_result",
            f"exposure {result.ids[index]!r} gives a result that is not a finite number; "
            "check the units of its film coordinates and altitude",
        )
