"""The input error of the horizon reduction, naming the offending field."""

from __future__ import annotations

from collections.abc import Sequence


class HorizonInputError(ValueError):
    """Input the horizon reduction refuses, with the path of the field at fault.

    ``field`` follows the REST request body (``exposures[3].points_mm.forward[1]``,
    ``horizon_cameras[0].focal_length_mm``) so an API layer can hand it on unchanged.
    ``errors`` lists every problem found in one pass, first one first (capped at
    ``MAX_REPORTED``), so a client can fix a whole flight at once.
    """

    MAX_REPORTED = 50

    def __init__(
        self,
        field: str,
        message: str,
        *,
        errors: Sequence[tuple[str, str]] | None = None,
    ) -> None:
        self.field = field
        self.message = message
        listed = tuple(errors) if errors else ((field, message),)
        self.errors: tuple[tuple[str, str], ...] = listed[: self.MAX_REPORTED]
        more = len(listed) - len(self.errors)
        suffix = f" (and {len(listed) - 1} more problems)" if len(listed) > 1 else ""
        if more > 0:
            suffix += f"; only the first {self.MAX_REPORTED} are listed"
        super().__init__(f"{field}: {message}{suffix}")
