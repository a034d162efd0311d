"""Angle units and their display: radians for storage, seconds of arc and DMS for people.

Reductions compute and store radians; certificates and screens show seconds of arc with
one decimal and the first-quadrant angle in degrees, minutes and seconds. The conversion
functions accept a float or a numpy array and return the same kind.
"""

from __future__ import annotations

import math
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

ARCSEC_PER_DEG = 3600.0
ARCMIN_PER_DEG = 60.0
DEG_PER_RAD = 180.0 / math.pi
ARCMIN_PER_RAD = ARCMIN_PER_DEG * DEG_PER_RAD
ARCSEC_PER_RAD = ARCSEC_PER_DEG * DEG_PER_RAD
MICRORAD_PER_RAD = 1.0e6

MINUS = "\u2212"
"""The minus sign used in formatted angles (U+2212, as in printed tables)."""

_A = TypeVar("_A", float, NDArray[np.float64])


def rad_to_arcsec(angle_rad: _A) -> _A:
    """Seconds of arc from radians: ``″ = rad · 180 · 3600 / π``."""
    return angle_rad * ARCSEC_PER_RAD


def arcsec_to_rad(angle_arcsec: _A) -> _A:
    """Radians from seconds of arc: ``rad = ″ · π / (180 · 3600)``."""
    return angle_arcsec / ARCSEC_PER_RAD


def rad_to_arcmin(angle_rad: _A) -> _A:
    """Minutes of arc from radians: ``′ = rad · 180 · 60 / π``."""
    return angle_rad * ARCMIN_PER_RAD


def arcmin_to_rad(angle_arcmin: _A) -> _A:
    """Radians from minutes of arc: ``rad = ′ · π / (180 · 60)``."""
    return angle_arcmin / ARCMIN_PER_RAD


def rad_to_deg(angle_rad: _A) -> _A:
    """Degrees from radians."""
    return angle_rad * DEG_PER_RAD


def deg_to_rad(angle_deg: _A) -> _A:
    """Radians from degrees."""
    return angle_deg / DEG_PER_RAD


def format_dms(angle_deg: float) -> str:
    """Degrees, minutes and seconds with one decimal on the seconds: ``89° 59′ 53.8″``.

    The angle is rounded to 0.1″ *before* it is split, so 59.95″ carries into the next
    minute (``0° 01′ 00.0″``, never ``0° 00′ 60.0″``) and 59′ 59.95″ into the next degree.
    Minutes and seconds are zero-padded to two digits, as in calibration tables. A negative
    angle carries one leading minus sign (U+2212) for the whole angle; an angle that rounds
    to zero has none.
    """
    if not math.isfinite(angle_deg):
        raise ValueError(f"cannot format a non-finite angle ({angle_deg!r})")
    tenths = math.floor(abs(angle_deg) * ARCSEC_PER_DEG * 10.0 + 0.5)
    degrees, rest = divmod(tenths, 36000)
    minutes, tenths_of_seconds = divmod(rest, 600)
    seconds, tenth = divmod(tenths_of_seconds, 10)
    sign = MINUS if angle_deg < 0 and tenths > 0 else ""
    return f"{sign}{degrees}° {minutes:02d}′ {seconds:02d}.{tenth}″"


def format_arcsec(angle_arcsec: float, decimals: int = 1) -> str:
    """A signed angle in seconds of arc, e.g. ``+6.2″`` or ``−1.0″`` (U+2212 for minus)."""
    if not math.isfinite(angle_arcsec):
        raise ValueError(f"cannot format a non-finite angle ({angle_arcsec!r})")
    text = f"{abs(angle_arcsec):.{decimals}f}"
    if float(text) == 0.0:
        return f"{text}″"
    return f"{MINUS if angle_arcsec < 0 else '+'}{text}″"


def first_quadrant_dms(theta_rad: float) -> str:
    """The first quadrant N–O–W of the fiducial cross, ``90° − ϑ``, in DMS.

    ``theta_rad`` is the deviation ϑ from rectangularity (positive: the first quadrant is
    smaller than 90°), so ϑ = +6.2″ gives ``89° 59′ 53.8″``. Source: Barth,
    Photogrammetric Engineering, eq. (2): φ1 = π/2 − ϑ.
    """
    return format_dms(90.0 - rad_to_deg(theta_rad))
