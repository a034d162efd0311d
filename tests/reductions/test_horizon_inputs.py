"""Input errors name their field; warnings fire on the situations they describe."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.reductions import horizon
from app.reductions.horizon_records import exposure_records

from .horizon_simulation import SimCamera, c_to_level, dip_rad, horizon_y, mount_axes

FT = 0.3048
Code = horizon.HorizonWarningCode
FORWARD = horizon.HorizonCamera("forward", 100.0, 90.0, 0.0, 0.0)
AFT = horizon.HorizonCamera("aft", 100.0, 270.0, 0.0, 0.0)


def image(
    camera: horizon.HorizonCamera,
    xs: list[float],
    *,
    pitch: float = 1.0,
    roll: float = -2.0,
    altitude_ft: float = 10_000.0,
    mount: tuple[float, float, float] | None = None,
) -> np.ndarray:
    """Film points (k, 2) of the horizon seen by ``camera`` (optionally truly mounted at
    ``mount`` instead of its declared mount)."""
    az, el, ro = mount or (camera.azimuth_deg, camera.elevation_deg, camera.roll_deg)
    up_c = c_to_level(np.array([30.0]), np.array([pitch]), np.array([roll]))[0, 2]
    up_h = mount_axes(SimCamera("x", camera.focal_length_mm, az, el, ro)) @ up_c
    x = np.array(xs)
    y = horizon_y(x, up_h, camera.focal_length_mm, dip_rad(np.full(len(xs), altitude_ft)))
    return np.stack([x, y], axis=-1)


def batch(
    points: dict[str, list[np.ndarray]],
    *,
    altitude_m: list[float] | None = None,
    heading: list[float] | None = None,
    kappa: list[float] | None = None,
) -> horizon.ExposureBatch:
    n = len(next(iter(points.values())))
    packed = {}
    for label, rows in points.items():
        width = max(len(r) for r in rows)
        block = np.full((n, width, 2), np.nan)
        for i, r in enumerate(rows):
            block[i, : len(r)] = r
        packed[label] = block
    return horizon.ExposureBatch(
        ids=tuple(str(i) for i in range(n)),
        altitude_m=np.array(altitude_m if altitude_m is not None else [10_000 * FT] * n),
        heading_deg=np.array(heading if heading is not None else [np.nan] * n),
        asp_kappa_deg=np.array(kappa if kappa is not None else [np.nan] * n),
        points_mm=packed,
    )


def codes(result: horizon.HorizonBatchResult, i: int = 0) -> set[str]:
    return {w.code for w in result.warnings[i]}


GOOD = image(FORWARD, [-30.0, 30.0])


def test_non_finite_point_names_its_field() -> None:
    bad = GOOD.copy()
    bad[1, 0] = np.inf
    with pytest.raises(horizon.HorizonInputError) as caught:
        horizon.reduce_batch([FORWARD], batch({"forward": [GOOD, GOOD, GOOD, bad]}))
    assert caught.value.field == "exposures[3].points_mm.forward[1]"
    assert isinstance(caught.value, ValueError)


def test_half_missing_point_is_refused() -> None:
    bad = GOOD.copy()
    bad[0, 1] = np.nan
    with pytest.raises(horizon.HorizonInputError) as caught:
        horizon.reduce_batch([FORWARD], batch({"forward": [np.vstack([GOOD, bad])]}))
    assert caught.value.field == "exposures[0].points_mm.forward[2]"


@pytest.mark.parametrize(
    ("cameras", "field"),
    [
        ([horizon.HorizonCamera("forward", 0.0, 90, 0, 0)], "horizon_cameras[0].focal_length_mm"),
        ([horizon.HorizonCamera("forward", -5.0, 90, 0, 0)], "horizon_cameras[0].focal_length_mm"),
        (
            [horizon.HorizonCamera("forward", 100.0, np.nan, 0, 0)],
            "horizon_cameras[0].mount_deg.azimuth",
        ),
        ([FORWARD, FORWARD], "horizon_cameras[1].label"),
        ([], "horizon_cameras"),
    ],
)
def test_camera_errors(cameras: list[horizon.HorizonCamera], field: str) -> None:
    with pytest.raises(horizon.HorizonInputError) as caught:
        horizon.reduce_batch(cameras, batch({"forward": [GOOD]}))
    assert caught.value.field == field


def test_unknown_camera_label() -> None:
    with pytest.raises(horizon.HorizonInputError, match="unknown horizon camera") as caught:
        horizon.reduce_batch([FORWARD], batch({"forward": [GOOD, GOOD], "port": [GOOD[:0], GOOD]}))
    assert caught.value.field == "exposures[1].points_mm.port"


def test_too_few_points_without_other_cameras() -> None:
    with pytest.raises(horizon.HorizonInputError, match="at least 2") as caught:
        horizon.reduce_batch([FORWARD, AFT], batch({"forward": [GOOD, GOOD[:1]]}))
    assert caught.value.field == "exposures[1].points_mm"
    # One point from each of two cameras is enough for the combination.
    # Forward-right and aft-right: not opposite, so roll and pitch are both fixed.
    aft = image(AFT, [-30.0, 30.0])
    result = horizon.reduce_batch([FORWARD, AFT], batch({"forward": [GOOD[:1]], "aft": [aft[1:]]}))
    assert result.roll_deg[0] == pytest.approx(-2.0, abs=1e-7)
    assert result.pitch_deg[0] == pytest.approx(1.0, abs=1e-7)
    assert np.isnan(result.per_camera["forward"].roll_deg[0])
    assert codes(result) == {Code.SINGLE_POINT}


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"altitude_m": [-1.0]}, "exposures[0].altitude_m"),
        ({"altitude_m": [np.inf]}, "exposures[0].altitude_m"),
        ({"heading": [np.inf]}, "exposures[0].heading_deg"),
        ({"kappa": [-np.inf]}, "exposures[0].asp_kappa_deg"),
    ],
)
def test_exposure_value_errors(kwargs: dict[str, list[float]], field: str) -> None:
    with pytest.raises(horizon.HorizonInputError) as caught:
        horizon.reduce_batch([FORWARD], batch({"forward": [GOOD]}, **kwargs))
    assert caught.value.field == field


def test_settings_errors_and_all_problems_listed() -> None:
    with pytest.raises(horizon.HorizonInputError) as caught:
        horizon.reduce_batch([FORWARD], batch({"forward": [GOOD]}), "upside_down")
    assert caught.value.field == "film_orientation"
    with pytest.raises(horizon.HorizonInputError) as caught:
        horizon.reduce_batch(
            [FORWARD], batch({"forward": [GOOD]}, altitude_m=[-3.0]), point_u_mm=0.0
        )
    fields = [f for f, _ in caught.value.errors]
    assert fields[0] == "point_u_mm"
    bad = [GOOD.copy() for _ in range(5)]
    for b in bad:
        b[0, 0] = np.inf
    with pytest.raises(horizon.HorizonInputError) as caught:
        horizon.reduce_batch([FORWARD], batch({"forward": bad}))
    assert [f for f, _ in caught.value.errors] == [
        f"exposures[{i}].points_mm.forward[0]" for i in range(5)
    ]


def test_shape_errors() -> None:
    with pytest.raises(horizon.HorizonInputError, match="shape"):
        horizon.ExposureBatch(
            ids=("a", "b"),
            altitude_m=np.zeros(3),
            heading_deg=np.zeros(2),
            asp_kappa_deg=np.zeros(2),
            points_mm={},
        )
    with pytest.raises(horizon.HorizonInputError, match="shape"):
        horizon.ExposureBatch(
            ids=("a",),
            altitude_m=np.zeros(1),
            heading_deg=np.zeros(1),
            asp_kappa_deg=np.zeros(1),
            points_mm={"forward": np.zeros((1, 2, 3))},
        )


def test_altitude_missing() -> None:
    result = horizon.reduce_batch(
        [FORWARD], batch({"forward": [GOOD, GOOD]}, altitude_m=[np.nan, 10_000 * FT])
    )
    assert np.isnan(result.roll_deg[0])
    assert np.isnan(result.per_camera["forward"].omega_exact_deg[0])
    # κ* of the paper's formula needs no dip.
    assert np.isfinite(result.per_camera["forward"].kappa_paper_deg[0])
    assert codes(result, 0) == {Code.ALTITUDE_MISSING}
    assert codes(result, 1) == set()
    assert result.roll_deg[1] == pytest.approx(-2.0, abs=1e-7)


def test_camera_upside_down_relative_to_its_mount() -> None:
    """Upright in fact, declared rolled 180°: the vertical comes out pointing down."""
    declared = horizon.HorizonCamera("forward", 100.0, 90.0, 0.0, 180.0)
    pts = image(declared, [-30.0, 30.0], mount=(90.0, 0.0, 0.0))
    result = horizon.reduce_batch([declared], batch({"forward": [pts]}))
    assert Code.CAMERA_UPSIDE_DOWN in codes(result)
    assert Code.TILT_IMPLAUSIBLE in codes(result)
    assert result.tilt_deg[0] > 170.0
    warning = next(w for w in result.warnings[0] if w.code == Code.CAMERA_UPSIDE_DOWN)
    assert warning.camera == "forward"
    assert "forward" in warning.message


def test_points_too_close() -> None:
    pts = image(FORWARD, [10.0, 14.0])
    result = horizon.reduce_batch([FORWARD], batch({"forward": [pts]}))
    assert codes(result) == {Code.POINTS_TOO_CLOSE}
    assert result.roll_u_arcsec[0] > 100.0
    result = horizon.reduce_batch([FORWARD], batch({"forward": [pts]}), min_point_span_deg=1.0)
    assert codes(result) == set()


def test_residuals_beyond_expectation() -> None:
    aft = image(AFT, [-30.0, 0.0, 30.0])
    fwd = image(FORWARD, [-30.0, 0.0, 30.0])
    bumped = fwd.copy()
    bumped[1, 1] += 0.05
    result = horizon.reduce_batch(
        [FORWARD, AFT], batch({"forward": [fwd, bumped], "aft": [aft, aft]})
    )
    assert codes(result, 0) == set()
    # The bumped point also moves the forward camera's own vertical beyond its
    # uncertainty: the cameras disagree (two of them cannot say which is wrong).
    assert codes(result, 1) == {Code.RESIDUALS_HIGH, Code.CAMERAS_DISAGREE}
    assert result.residual_rms_arcsec[1] > 10.0
    assert (
        result.per_camera["forward"].residual_rms_arcsec[1]
        > result.per_camera["aft"].residual_rms_arcsec[1]
    )
    # A generous point uncertainty explains the same residuals.
    lenient = horizon.reduce_batch(
        [FORWARD, AFT], batch({"forward": [bumped], "aft": [aft]}), point_u_mm=0.05
    )
    assert codes(lenient) == set()


def test_tilt_implausible() -> None:
    pts = image(FORWARD, [-30.0, 30.0], pitch=25.0, roll=0.0)
    result = horizon.reduce_batch([FORWARD], batch({"forward": [pts]}))
    assert result.pitch_deg[0] == pytest.approx(25.0, abs=1e-7)
    assert codes(result) == {Code.TILT_IMPLAUSIBLE, Code.CAMERA_IMPLAUSIBLE}


def test_heading_kappa_mismatch() -> None:
    heading = 30.0
    result = horizon.reduce_batch(
        [FORWARD],
        batch({"forward": [GOOD, GOOD]}, heading=[heading, heading], kappa=[60.0, 61.0]),
    )
    # κ ≈ 90° − ψ for a near-level aircraft: 60° agrees to within the attitude's effect.
    assert result.asp_kappa_deg[1] == 61.0
    assert Code.HEADING_KAPPA_MISMATCH in codes(result, 1)


def test_undetermined_geometry() -> None:
    same = np.vstack([GOOD[:1], GOOD[:1]])
    result = horizon.reduce_batch([FORWARD], batch({"forward": [same]}))
    assert np.isnan(result.roll_deg[0])
    assert Code.UNDETERMINED in codes(result)


def test_records_are_json_ready() -> None:
    result = horizon.reduce_batch(
        [FORWARD],
        batch({"forward": [GOOD, GOOD]}, altitude_m=[np.nan, 3048.0], heading=[np.nan, 12.0]),
    )
    records = exposure_records(result)
    text = json.dumps(records, allow_nan=False)
    assert '"roll_deg": null' in text
    assert records[1]["asp_omega_deg"] is not None
    assert records[0]["asp_omega_deg"] is None
    assert records[0]["warnings"][0]["code"] == "altitude_missing"
    per_camera = records[1]["per_camera"]
    assert set(per_camera["forward"]) >= {
        "omega_exact_deg",
        "kappa_exact_deg",
        "omega_paper_deg",
        "kappa_paper_deg",
        "roll_deg",
        "pitch_deg",
    }
    assert result.algorithm_version == horizon.ALGORITHM_VERSION


def test_from_exposures() -> None:
    exposures = [
        horizon.Exposure("a", {"forward": GOOD.tolist()}, altitude_ft=10_000.0),
        horizon.Exposure(
            "b", {"forward": GOOD.tolist(), "aft": []}, altitude_m=3048.0, heading_deg=5.0
        ),
        horizon.Exposure("c", {"forward": np.vstack([GOOD, GOOD[:1]]).tolist()}),
    ]
    packed = horizon.ExposureBatch.from_exposures(exposures)
    assert packed.ids == ("a", "b", "c")
    assert packed.points_mm["forward"].shape == (3, 3, 2)
    assert np.isnan(packed.points_mm["forward"][0, 2]).all()
    np.testing.assert_allclose(packed.altitude_m[:2], [3048.0, 3048.0])
    assert np.isnan(packed.altitude_m[2]) and packed.heading_deg[1] == 5.0
    result = horizon.reduce_batch([FORWARD, AFT], packed)
    assert result.roll_deg[0] == pytest.approx(result.roll_deg[1], abs=1e-9)
    with pytest.raises(horizon.HorizonInputError) as caught:
        horizon.ExposureBatch.from_exposures(
            [horizon.Exposure("a", {"forward": [[1.0, 2.0, 3.0]]}, altitude_ft=1.0, altitude_m=1.0)]
        )
    assert [f for f, _ in caught.value.errors] == [
        "exposures[0].altitude_m",
        "exposures[0].points_mm.forward[0]",
    ]


def test_film_upside_down_is_caught_by_the_curvature() -> None:
    """A film read rotated 180° fits two points, but not a third: the conic bends the
    wrong way (about 2·181″ at ±25 mm, f = 100 mm, 10 000 ft)."""
    pts = image(FORWARD, [-25.0, 0.0, 25.0], pitch=0.0, roll=0.0)
    rotated = -pts
    two = horizon.reduce_batch([FORWARD], batch({"forward": [rotated[[0, 2]]]}))
    assert codes(two) == set()
    three = horizon.reduce_batch([FORWARD], batch({"forward": [rotated]}))
    assert Code.RESIDUALS_HIGH in codes(three)
    assert three.residual_rms_arcsec[0] > 100.0
