"""The plausible range of every physical input of the reductions, as plain numbers.

Finite is not enough: 1e308 mm passes as a float and overflows the reduction; 1e200 mm
does not overflow but loses every digit that matters, and reduced to "0.0″, pass". Each
range below holds every real instrument and camera with room to spare, and refuses what
can only be a slip of unit or a fuzzer. CONVENTIONS.md ("Limits") lists them. The API's
field types made from them are app.calculations.limits; the file formats (a comparator's
or a flight's CSV) check against them too.
"""

from __future__ import annotations

# Distance between opposite fiducial marks, or a diagonal: 226 mm on the 23 cm aerial
# format, about 60 mm on 70 mm film; nothing real is below 20 mm or beyond a metre.
MIN_FIDUCIAL_DISTANCE_MM = 20.0
MAX_FIDUCIAL_DISTANCE_MM = 1000.0

# A micrometer's division constant: 0.001 to 0.1 mm per division in practice.
MIN_DIVISION_MM = 0.0001
MAX_DIVISION_MM = 1.0

# A micrometer reading in divisions or mm, before the finer check against the
# micrometer's field (fiducial_schemas.MAX_READING_MM, which needs the division constant).
MAX_READING_ABS = 10_000.0

# Comparator stage coordinates: a stage of a metre holds any plate at any origin. A plate
# measured in µm but sent as mm (113 000 "mm") is refused here.
MAX_COMPARATOR_MM = 1000.0
# The standard uncertainty of each coordinate of a camera's calibrated principal point,
# like a coordinate's own, below a millimetre.
MAX_PRINCIPAL_POINT_U_MM = 1.0
# Opposite marks of a real plate lie 20 to 500 mm apart (the 23 cm format: 226 mm); a
# plate that spans more or less is reduced, with a warning that the unit may be wrong.
PLAUSIBLE_MARK_SPAN_MM = (MIN_FIDUCIAL_DISTANCE_MM, 500.0)

# Film coordinates of a horizon camera (70 mm film or smaller, its frame within ±300 mm
# of the principal point even for a scan's origin at a corner).
MAX_FILM_MM = 300.0
# Focal lengths: no camera has one below a millimetre; the ratios would lose all digits.
MIN_FOCAL_LENGTH_MM = 1.0
# The standard uncertainty of one film point: from 0.1 µm (no comparator does better).
MIN_POINT_U_MM = 0.0001
# Flying heights above 100 000 ft are no aircraft's; the dip formula is not meant for them.
MAX_ALTITUDE_FT = 100_000.0
MAX_ALTITUDE_M = MAX_ALTITUDE_FT * 0.3048
# The exposures of one flight (one request, one file).
MAX_EXPOSURES = 200_000
