"""The plot for checking a flight, as SVG parsed back: the tolerance band, the traces
(each camera's on request), warnings marked, zoom to a range, a time axis when the flight
has times, and a size bounded whatever the flight's size (the envelope)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from app.horizon.flight_series import FlightSeries, summarise
from app.horizon.pages import flight_plot
from app.horizon.pages.flight_plot import PANEL_H, PLOT_W, flight_plot_svg

NS = {"s": "http://www.w3.org/2000/svg"}


def _series(n: int, *, seed: int = 1, time_s: bool = False) -> FlightSeries:
    rng = np.random.default_rng(seed)
    roll = rng.normal(0.0, 1.2, n)
    pitch = rng.normal(0.0, 1.0, n)
    tilt = np.hypot(roll, pitch)
    warned = np.zeros(n, dtype=bool)
    warned[[n // 3, n // 2]] = True
    roll[n // 4] = np.nan
    return FlightSeries(
        sequence=np.arange(1, n + 1),
        frames=[f"F{i + 1:05d}" for i in range(n)],
        tilt_deg=np.where(np.isnan(roll), np.nan, tilt),
        roll_deg=roll,
        pitch_deg=pitch,
        disagreement_deg=np.abs(rng.normal(0.0, 0.002, n)),
        roll_u_arcsec=np.full(n, 10.0),
        pitch_u_arcsec=np.full(n, 12.0),
        warned=warned,
        time_s=np.arange(n) * 2.5 + 100.0 if time_s else None,
        per_camera={
            "forward": (roll + 0.01, pitch - 0.01),
            "aft": (roll - 0.01, pitch + 0.01),
        },
    )


def _parse(svg: str) -> ET.Element:
    return ET.fromstring(svg)


def _by_class(root: ET.Element, name: str) -> list[ET.Element]:
    return [e for e in root.iter() if name in (e.get("class") or "").split()]


def test_the_tolerance_band_is_drawn_in_every_panel() -> None:
    root = _parse(flight_plot_svg(_series(300), 2.0))
    bands = _by_class(root, "tolerance-band")
    assert len(bands) == 3
    # Tilt's band runs from 0 to the tolerance; roll's and pitch's from −t to +t, twice as
    # tall on the same scale only if the panels' ranges agree, so check each against its
    # own panel: every band lies within its panel's height.
    for band in bands:
        assert 0 < float(band.get("height", "0")) <= PANEL_H + 0.1
        assert float(band.get("width", "0")) == float(PLOT_W)
    assert root.find("s:title", NS) is not None and root.find("s:desc", NS) is not None
    assert "tolerance of 2.00°" in (root.find("s:desc", NS).text or "")


def test_traces_and_each_cameras_on_request() -> None:
    plain = _parse(flight_plot_svg(_series(300), 3.0))
    assert len(_by_class(plain, "combined-trace")) >= 3
    assert _by_class(plain, "camera-trace") == []
    assert _by_class(plain, "envelope") == []  # few enough exposures for a line
    both = _parse(flight_plot_svg(_series(300), 3.0, cameras=True))
    cameras = _by_class(both, "camera-trace")
    assert {c.get("class").split()[-1] for c in cameras} == {"camera-0", "camera-1"}  # type: ignore[union-attr]
    legend = [e.text for e in _by_class(both, "legend")]
    assert legend == ["combined", "aft", "forward"]


def test_warnings_are_marked() -> None:
    root = _parse(flight_plot_svg(_series(300), 3.0))
    # Two warned exposures, marked in each of the three panels.
    assert len(_by_class(root, "warning-mark")) == 6


def test_the_size_is_bounded_whatever_the_flight() -> None:
    sizes = {}
    for n in (20_000, 200_000):
        series = _series(n, seed=n)
        series.tilt_deg[n // 2 + 7] = 12.0  # one spike a reader must see
        svg = flight_plot_svg(series, 3.0, cameras=True)
        sizes[n] = len(svg.encode())
        root = _parse(svg)
        envelopes = _by_class(root, "envelope")
        assert envelopes and not _by_class(root, "line")
        for polygon in envelopes:
            points = polygon.get("points", "").split()
            assert len(points) <= 2 * PLOT_W
        # Warnings are marked once per pixel column at most.
        assert len(_by_class(root, "warning-mark")) <= 3 * PLOT_W
        assert "Largest tilt 12.000° (frame F" in svg
    assert max(sizes.values()) < 400_000
    assert sizes[200_000] < 1.2 * sizes[20_000]


def test_the_envelope_keeps_each_columns_extremes() -> None:
    series = _series(20_000)
    axes = flight_plot.Axes(0.0, 1.0, 19_999.0, -10.0, 10.0)
    y = series.pitch_deg.copy()
    y[12_345] = 9.5
    low, high = flight_plot.envelope(axes, series.sequence.astype(float), y)
    assert np.nanmax(high) == 9.5
    assert np.nanmin(low) == np.nanmin(y)
    assert low.shape == (PLOT_W,)


def test_zoom_to_a_range_of_exposures() -> None:
    series = _series(1000)
    svg = flight_plot_svg(series, 3.0, first=101, last=200)
    desc = _parse(svg).find("s:desc", NS).text or ""  # type: ignore[union-attr]
    assert "frames F00101 to F00200 (100 of 1000 exposures)" in desc
    labels = [e.text for e in _parse(svg).iter("{http://www.w3.org/2000/svg}text")]
    assert "F00101" in labels and "F00200" in labels and "F00001" not in labels
    shown = summarise(series, 3.0)
    assert f"of {shown.computed} exposures" not in desc  # the summary is of the range
    # A range past the flight's end is cut to it.
    tail = flight_plot_svg(series, 3.0, first=990, last=5000)
    assert "frames F00990 to F01000 (11 of 1000" in tail


def test_time_is_the_axis_when_the_flight_has_times() -> None:
    svg = flight_plot_svg(_series(100, time_s=True), 3.0)
    assert "time since the first exposure (s)" in svg
    assert "exposures in flight order" not in svg
    assert "exposures in flight order" in flight_plot_svg(_series(100), 3.0)


def test_no_results_still_make_an_image() -> None:
    series = _series(10)
    empty = FlightSeries(
        sequence=series.sequence[:0],
        frames=[],
        tilt_deg=series.tilt_deg[:0],
        roll_deg=series.roll_deg[:0],
        pitch_deg=series.pitch_deg[:0],
        disagreement_deg=series.disagreement_deg[:0],
        roll_u_arcsec=series.roll_u_arcsec[:0],
        pitch_u_arcsec=series.pitch_u_arcsec[:0],
        warned=series.warned[:0],
    )
    root = _parse(flight_plot_svg(empty, 3.0))
    assert "no exposures" in (root.find("s:desc", NS).text or "")  # type: ignore[union-attr]
