"""The angle ϑ between the fiducial axes of a mapping camera (the 90° condition).

The four fiducial marks are named N, W, S, E counterclockwise, N near +x. The fiducial axes
are NS and WE; their first quadrant N–O–W is ``90° − ϑ``. ϑ > 0: the first quadrant is
smaller than 90°. Tolerance ``|ϑ| ≤ 1′`` (MIL-C-1365A 1952; USGS 1955), formerly 30″
(Gardner 1938). Angles are computed and returned in radians, with seconds of arc beside.

Three methods:

- ``superposition`` (W. Barth, "The Determination of the Angle between the Fiducial Axes",
  Photogrammetric Engineering): the calibration negative and a contact positive are laid
  emulsion to emulsion, the positive turned through slightly more than a right angle, and
  four micrometer readings q1..q4 taken counterclockwise at negative N, W, S, E.
  ``ϑ = (−q1 + q2 − q3 + q4) / (2 s)`` (eq. 17), with a correction for unequal diagonals.
- ``right_angle_master`` (Washer & Case, NBS): the positive is replaced by a master cross;
  ``ϑ = (−q1 + q2 − q3 + q4) / s + ϑ_m`` (eq. 18 plus the master's certified deviation).
- ``comparator``: rigorous, from comparator coordinates of the four images.

The vectorised cores (:func:`superposition_theta_rad`, :func:`master_theta_rad`,
:func:`comparator_theta_rad`) broadcast over leading axes. :func:`reduce_fiducial` checks a
whole session, reduces it, propagates the uncertainty (GUM, JCGM 100:2008, first order),
states conformity and raises plain-language warnings. docs/methods/fiducial.md is the method
document for technicians and auditors.

The package, by purpose: ``types`` (constants, inputs, results, the input error),
``formulas`` (the vectorised cores), ``checks`` (input to arrays, or a refusal naming the
field), ``budget`` (each set's sensitivities and the session's uncertainty budget),
``warnings`` (the texts for the technician) and ``reduce`` (:func:`reduce_fiducial`). Import
the public names from here.
"""

from app.reductions.fiducial.formulas import (
    comparator_theta_rad,
    comparator_theta_u_rad,
    master_theta_rad,
    signed_sum,
    superposition_theta_rad,
)
from app.reductions.fiducial.reduce import reduce_fiducial
from app.reductions.fiducial.types import (
    ALGORITHM_VERSION,
    CONTROL_ORIENTATIONS,
    COVERAGE_FACTOR,
    DEFAULT_COORDINATE_U_MM,
    DEFAULT_READING_STEP_DIV,
    DEFAULT_READING_STEP_MM,
    DIAGONAL_DIFFERENCE_WARN_MM,
    DIAGONAL_EFFECT_WARN_ARCSEC,
    DOT_DIAMETER_MISMATCH_MM,
    DOT_DIAMETER_MISMATCH_READING_SIGMAS,
    LARGE_ROTATION_OFFSET_ARCMIN,
    MARKS,
    MAX_COMPARATOR_DEVIATION_DEG,
    SET_SCATTER_WARN_RATIO,
    SIGNS,
    FiducialInput,
    FiducialInputError,
    FiducialResult,
    FiducialWarning,
    Method,
    Orientation,
    Reading,
    ReadingSet,
    ReadingUnit,
    SetResult,
    UncertaintyComponent,
)

__all__ = [
    "ALGORITHM_VERSION",
    "CONTROL_ORIENTATIONS",
    "COVERAGE_FACTOR",
    "DEFAULT_COORDINATE_U_MM",
    "DEFAULT_READING_STEP_DIV",
    "DEFAULT_READING_STEP_MM",
    "DIAGONAL_DIFFERENCE_WARN_MM",
    "DIAGONAL_EFFECT_WARN_ARCSEC",
    "DOT_DIAMETER_MISMATCH_MM",
    "DOT_DIAMETER_MISMATCH_READING_SIGMAS",
    "LARGE_ROTATION_OFFSET_ARCMIN",
    "MARKS",
    "MAX_COMPARATOR_DEVIATION_DEG",
    "SET_SCATTER_WARN_RATIO",
    "SIGNS",
    "FiducialInput",
    "FiducialInputError",
    "FiducialResult",
    "FiducialWarning",
    "Method",
    "Orientation",
    "Reading",
    "ReadingSet",
    "ReadingUnit",
    "SetResult",
    "UncertaintyComponent",
    "comparator_theta_rad",
    "comparator_theta_u_rad",
    "master_theta_rad",
    "reduce_fiducial",
    "signed_sum",
    "superposition_theta_rad",
]
