"""The method's worked cases T1–T5, to the printed precision, and the paper's biases."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from app.reductions import horizon
from app.validation import horizon_cases

from .horizon_simulation import SimCamera, horizon_y, mount_axes

ARCSEC = 3600.0
FT = 0.3048
FILM_ROUNDING_ARCSEC = 0.003


@dataclass(frozen=True)
class Case:
    name: str
    heading: float
    mount: tuple[float, float, float]
    p1: tuple[float, float]
    p2: tuple[float, float]
    paper: tuple[float, float]
    exact: tuple[float, float]
    roll_pitch: tuple[float, float]
    asp_kappa: float
    asp_omega_phi: tuple[float, float]


CASES = [
    Case("T1", 0, (90, 0, 0), (-25, -2.940235), (25, -2.940235),
         (0.050256, 0), (0, 0), (0, 0), 90, (0, 0)),
    Case("T2", 0, (90, 0, 0), (-25, -6.438640), (25, -6.438640),
         (2.050095, 0), (2, 0), (0, 2), 90, (2, 0)),
    Case("T3", 0, (90, 0, 0), (-25, -1.633248), (25, -4.255775),
         (0.052705, 3.002443), (0, 3), (3, 0), 90, (0, 3)),
    Case("T4", 37, (90.3, 0.5, -0.4), (-25, 1.039217), (25, 0.091212),
         (-1.957729, 1.086204), (-2.007987, 1.086373), (1.5, -2.5), 52.993071,
         (-1.093935, 2.702362)),
    Case("T5", 217, (90.3, 0.5, -0.4), (-25, 1.039217), (25, 0.091212),
         (-1.957729, 1.086204), (-2.007987, 1.086373), (1.5, -2.5), -127.006929,
         (1.093935, -2.702362)),
]  # fmt: skip

# Printed to 1e-6°: half a unit of the last digit, plus the film's 1 nm rounding.
ROUNDED = 0.5e-6 * ARCSEC + FILM_ROUNDING_ARCSEC


def reduce_case(case: Case) -> horizon.HorizonBatchResult:
    camera = horizon.HorizonCamera("h", 100.0, *case.mount)
    pts = np.array([[case.p1, case.p2]] * 2, dtype=np.float64)
    batch = horizon.ExposureBatch(
        ids=("kappa", "heading"),
        altitude_m=np.full(2, 10_000 * FT),
        heading_deg=np.array([np.nan, case.heading]),
        asp_kappa_deg=np.array([case.asp_kappa, np.nan]),
        points_mm={"h": pts},
    )
    return horizon.reduce_batch([camera], batch)


def arcsec(a: float, b: float) -> float:
    return abs(float(a) - float(b)) * ARCSEC


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_worked_case(case: Case) -> None:
    result = reduce_case(case)
    cam = result.per_camera["h"]
    # Attitudes are exact truths: only the film rounding separates them.
    assert arcsec(result.roll_deg[0], case.roll_pitch[0]) < FILM_ROUNDING_ARCSEC
    assert arcsec(result.pitch_deg[0], case.roll_pitch[1]) < FILM_ROUNDING_ARCSEC
    assert arcsec(cam.roll_deg[0], case.roll_pitch[0]) < FILM_ROUNDING_ARCSEC
    assert arcsec(cam.omega_exact_deg[0], case.exact[0]) < ROUNDED
    assert arcsec(cam.kappa_exact_deg[0], case.exact[1]) < ROUNDED
    assert arcsec(cam.omega_paper_deg[0], case.paper[0]) < ROUNDED
    assert arcsec(cam.kappa_paper_deg[0], case.paper[1]) < ROUNDED
    for row in (0, 1):  # ASP κ given, heading given
        assert arcsec(result.asp_omega_deg[row], case.asp_omega_phi[0]) < ROUNDED
        assert arcsec(result.asp_phi_deg[row], case.asp_omega_phi[1]) < ROUNDED
    assert arcsec(result.asp_kappa_deg[1], case.asp_kappa) < ROUNDED
    assert result.dip_arcsec[0] == pytest.approx(5882.0, abs=1e-9)
    assert result.warnings == ((), ())


def test_t4_t5_same_image_other_heading() -> None:
    t4, t5 = reduce_case(CASES[3]), reduce_case(CASES[4])
    np.testing.assert_array_equal(t4.roll_deg, t5.roll_deg)
    np.testing.assert_array_equal(t4.pitch_deg, t5.pitch_deg)
    assert arcsec(t4.asp_omega_deg[1], -t5.asp_omega_deg[1]) < 1e-6
    assert arcsec(t4.asp_phi_deg[1], -t5.asp_phi_deg[1]) < 1e-6
    assert abs(t4.asp_omega_deg[1] - t5.asp_omega_deg[1]) > 2.0


def test_t1_paper_flat_line_bias() -> None:
    cam = reduce_case(CASES[0]).per_camera["h"]
    bias = (cam.omega_paper_deg[0] - cam.omega_exact_deg[0]) * ARCSEC
    beta = np.arctan(25.0 / 100.0)
    assert bias == pytest.approx(181.0, abs=0.5)
    assert bias == pytest.approx(5882.0 * (1.0 / np.cos(beta) - 1.0), rel=0.01)


def test_paper_kappa_wrong_for_asymmetric_points() -> None:
    """Level flight, forward camera: points at x = −10 and +30 mm give κ* ≈ 574″ by eq. 1.8."""
    sim = SimCamera("h", 100.0, 90.0, 0.0, 0.0)
    up_h = mount_axes(sim) @ np.array([0.0, 0.0, 1.0])
    dip = np.radians(5882.0 / ARCSEC)
    x = np.array([-10.0, 30.0])
    y = horizon_y(x, up_h, 100.0, np.full(2, dip))
    batch = horizon.ExposureBatch(
        ids=("e",),
        altitude_m=np.array([10_000 * FT]),
        heading_deg=np.array([np.nan]),
        asp_kappa_deg=np.array([np.nan]),
        points_mm={"h": np.stack([x, y], axis=-1)[None]},
    )
    result = horizon.reduce_batch([horizon.HorizonCamera("h", 100.0, 90.0, 0.0, 0.0)], batch)
    cam = result.per_camera["h"]
    assert abs(cam.kappa_paper_deg[0]) * ARCSEC == pytest.approx(574.0, abs=1.0)
    assert abs(cam.kappa_exact_deg[0]) * ARCSEC < 1e-6
    assert abs(result.roll_deg[0]) * ARCSEC < 1e-6


def test_right_reading_mixup_flips_kappa() -> None:
    """Right-reading x entered as the paper's negative: κ* changes sign, roll goes wrong."""
    case = CASES[2]
    camera = horizon.HorizonCamera("h", 100.0, *case.mount)
    flipped = np.array([[[-case.p1[0], case.p1[1]], [-case.p2[0], case.p2[1]]]])

    def batch() -> horizon.ExposureBatch:
        return horizon.ExposureBatch(
            ids=("e",),
            altitude_m=np.array([10_000 * FT]),
            heading_deg=np.array([np.nan]),
            asp_kappa_deg=np.array([np.nan]),
            points_mm={"h": flipped},
        )

    right = horizon.reduce_batch([camera], batch(), horizon.FilmOrientation.RIGHT_READING)
    wrong = horizon.reduce_batch([camera], batch())
    assert right.roll_deg[0] == pytest.approx(3.0, abs=1e-6)
    assert wrong.per_camera["h"].kappa_exact_deg[0] == pytest.approx(-3.0, abs=1e-6)
    assert wrong.roll_deg[0] == pytest.approx(-3.0, abs=1e-6)


def test_validation_suite_passes() -> None:
    cases = horizon_cases.run()
    failed = [c for c in cases if not c.passed]
    assert not failed, failed
    names = " ".join(c.name for c in cases)
    for needle in ("T1", "T5", "forward simulation", "mount calibration", "paper ω*"):
        assert needle in names
    assert all(c.suite == "horizon" for c in cases)
