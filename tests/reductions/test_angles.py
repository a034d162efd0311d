from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.reductions import angles


def test_constants() -> None:
    assert pytest.approx(206264.80624709636, rel=1e-15) == angles.ARCSEC_PER_RAD
    assert pytest.approx(angles.ARCSEC_PER_RAD, rel=1e-15) == angles.ARCMIN_PER_RAD * 60.0
    assert angles.rad_to_arcsec(0.000291) == pytest.approx(60.02, abs=0.01)


def test_conversions_work_on_arrays_and_round_trip() -> None:
    values = np.array([-1.0, 0.0, 2.5e-5])
    np.testing.assert_allclose(angles.arcsec_to_rad(angles.rad_to_arcsec(values)), values)
    np.testing.assert_allclose(angles.arcmin_to_rad(angles.rad_to_arcmin(values)), values)
    np.testing.assert_allclose(angles.deg_to_rad(angles.rad_to_deg(values)), values)
    assert angles.rad_to_deg(math.pi) == pytest.approx(180.0)


@pytest.mark.parametrize(
    ("angle_deg", "text"),
    [
        (90.0, "90° 00′ 00.0″"),
        (90.0 - 6.2153 / 3600.0, "89° 59′ 53.8″"),
        (59.95 / 3600.0, "0° 01′ 00.0″"),
        (59.94 / 3600.0, "0° 00′ 59.9″"),
        (1.0 - 0.04 / 3600.0, "1° 00′ 00.0″"),
        (89.0 + 59.0 / 60.0 + 59.96 / 3600.0, "90° 00′ 00.0″"),
        (-(1.0 + 2.0 / 60.0 + 3.25 / 3600.0), "−1° 02′ 03.3″"),
        (-0.01 / 3600.0, "0° 00′ 00.0″"),
        (123.5, "123° 30′ 00.0″"),
    ],
)
def test_format_dms(angle_deg: float, text: str) -> None:
    assert angles.format_dms(angle_deg) == text


def test_format_dms_refuses_nan() -> None:
    with pytest.raises(ValueError):
        angles.format_dms(float("nan"))


def test_first_quadrant_is_ninety_minus_theta() -> None:
    assert angles.first_quadrant_dms(angles.arcsec_to_rad(6.2153)) == "89° 59′ 53.8″"
    assert angles.first_quadrant_dms(angles.arcsec_to_rad(-1.04)) == "90° 00′ 01.0″"
    assert angles.first_quadrant_dms(0.0) == "90° 00′ 00.0″"


def test_format_arcsec() -> None:
    assert angles.format_arcsec(6.2153) == "+6.2″"
    assert angles.format_arcsec(-1.0359) == "−1.0″"
    assert angles.format_arcsec(-0.01) == "0.0″"


@given(st.floats(-400.0, 400.0))
def test_dms_parses_back_within_half_a_tenth(angle_deg: float) -> None:
    text = angles.format_dms(angle_deg)
    sign = -1.0 if text.startswith(angles.MINUS) else 1.0
    d, m, s = text.lstrip(angles.MINUS).replace("°", "").replace("′", "").replace("″", "").split()
    assert 0 <= int(m) < 60 and 0.0 <= float(s) < 60.0
    value = sign * (int(d) + int(m) / 60.0 + float(s) / 3600.0)
    assert abs(value - angle_deg) * 3600.0 <= 0.05 + 1e-9
