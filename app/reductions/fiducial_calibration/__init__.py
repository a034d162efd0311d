"""The fiducial calibration from comparator coordinates: squareness, distances and centre.

Beyond the 90° condition (:mod:`app.reductions.fiducial`), a calibration report states
where the fiducial marks are, how far apart opposite marks lie, whether *both* pairs of
lines are square, and where they meet: the fiducial centre, against the calibrated
principal point. Marks N (+x), W (+y), S (−x), E (−y) and the corners NW, SW, SE, NE
between them, counterclockwise, emulsion up; the midside marks, the corners, or all eight.
Specification: ``fiducial-calibration.md``; docs/methods/fiducial-calibration.md is the
method document.

One call, :func:`reduce_fiducial_calibration`, takes the coordinate sets (one per plate
position or repeated pointing), the principal point and its uncertainty, the comparator's
calibration, the coordinate uncertainty, and the specification's limits and decision
rule, and returns one :class:`FiducialCalibrationResult`. For four midside marks its ϑ is
Method C's (:func:`app.reductions.fiducial.comparator_theta_rad`), by the same code.

The package, by purpose: ``types`` (names, inputs, results), ``geometry`` (a pair's
figures and their Jacobians, vectorised), ``comparator`` (the comparator's correction),
``checks`` (input to arrays, or a refusal naming the field), ``per_set`` (each set reduced
alone and turned back into the plate's frame), ``combine`` (the mean of the sets and its
uncertainty), ``criteria`` (conformity), ``warnings``, ``reduce``, and ``batch``
(:func:`reduce_batch`: many simulated sessions at once, the same steps as arrays).
"""

from app.reductions.fiducial_calibration.batch import BatchResult, reduce_batch
from app.reductions.fiducial_calibration.geometry import (
    distances_jacobian,
    distances_mm,
    intersection_jacobian,
    intersection_mm,
    pair_theta_rad,
    theta_jacobian,
    turn_rad,
)
from app.reductions.fiducial_calibration.reduce import reduce_fiducial_calibration
from app.reductions.fiducial_calibration.types import (
    ALGORITHM_VERSION,
    COVERAGE_FACTOR,
    DEFAULT_COORDINATE_U_MM,
    DISTANCE_NAMES,
    MARK_NAMES,
    OUTLIER_FACTOR,
    PAIR_MARKS,
    POSITIONS_DEG,
    CentreDifference,
    CentreOffset,
    ComparatorCalibration,
    CoordinateSet,
    CoordinateSetResult,
    CriterionResult,
    DistanceResult,
    FiducialCalibrationInputError,
    FiducialCalibrationResult,
    FiducialLimits,
    LengthComponent,
    MarkResult,
    Pair,
    PairResult,
)

__all__ = [
    "ALGORITHM_VERSION",
    "COVERAGE_FACTOR",
    "DEFAULT_COORDINATE_U_MM",
    "DISTANCE_NAMES",
    "MARK_NAMES",
    "OUTLIER_FACTOR",
    "PAIR_MARKS",
    "POSITIONS_DEG",
    "BatchResult",
    "CentreDifference",
    "CentreOffset",
    "ComparatorCalibration",
    "CoordinateSet",
    "CoordinateSetResult",
    "CriterionResult",
    "DistanceResult",
    "FiducialCalibrationInputError",
    "FiducialCalibrationResult",
    "FiducialLimits",
    "LengthComponent",
    "MarkResult",
    "Pair",
    "PairResult",
    "distances_jacobian",
    "distances_mm",
    "intersection_jacobian",
    "intersection_mm",
    "pair_theta_rad",
    "reduce_batch",
    "reduce_fiducial_calibration",
    "theta_jacobian",
    "turn_rad",
]
