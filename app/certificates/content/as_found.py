"""The as-found section of a certificate: the reduction of the sets measured before the
camera was adjusted, stored beside the as-left result (``detail.as_found``), shaped as the
as-left one is (results, conformity, fiducial figures). None for a session of one
condition, whose certificate is as it always was."""

from __future__ import annotations

from collections.abc import Mapping

from app.certificates.content.document import AsFound, conformity_from, results_from
from app.certificates.content.fiducial import fiducial_from
from app.reductions.angles import ARCSEC_PER_RAD
from app.reductions.fiducial_record import FiducialRecord


def as_found_from(
    detail: FiducialRecord,
    specification: str,
    description: str,
    numbering: Mapping[str, str] | None,
) -> AsFound | None:
    found = detail.as_found
    if found is None:
        return None
    return AsFound(
        # The as-found reduction has no result row of its own: its radians are the detail's.
        results=results_from(
            found,
            theta_rad=found.theta_rad,
            expanded_uncertainty_rad=found.expanded_uncertainty_arcsec / ARCSEC_PER_RAD,
        ),
        conformity=conformity_from(found, specification, description),
        fiducial=fiducial_from(found, numbering),
    )
