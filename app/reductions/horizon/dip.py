"""The dip of the horizon from the flying height, the first step of a chunk's
reduction (:mod:`kernel`): D″ = 58.82·√H_ft (docs/methods/horizon.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.reductions.horizon.geometry import (
    ARCSEC_PER_RAD,
    DIP_ARCSEC_PER_SQRT_FT,
    METRES_PER_FOOT,
)
from app.reductions.horizon.types import BoolArray, FloatArray


@dataclass
class AltitudeDip:
    """The dip of the horizon from the flying height (radians; 0 where no altitude)."""

    has_altitude: BoolArray
    from_altitude: FloatArray
    for_fit: FloatArray


def altitude_dip(altitude_m: FloatArray) -> AltitudeDip:
    """Dip D″ = 58.82·√H_ft, in radians; the fit takes 0 where the altitude is missing."""
    has_altitude = ~np.isnan(altitude_m)
    dip_altitude = np.sqrt(altitude_m * (1.0 / METRES_PER_FOOT))
    dip_altitude *= DIP_ARCSEC_PER_SQRT_FT / ARCSEC_PER_RAD
    all_altitudes = bool(has_altitude.all())
    dip = dip_altitude if all_altitudes else np.where(has_altitude, dip_altitude, 0.0)
    return AltitudeDip(has_altitude, dip_altitude, dip)
