"""Mode tracking, trends and drift alarms against constructed truths."""

from __future__ import annotations

import math
from datetime import datetime, timedelta

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.batch.config import AlarmConfig, TrackingConfig
from railmodal.batch.tracking import (
    ForbiddenBand,
    WindowModes,
    drift_status,
    forbidden_bands,
    margin_percent,
    slope_hz_per_day,
    track_group,
    track_modes,
    trend_rows,
)
from railmodal.planning import FrequencyPlan, PlanCase, builtin_criteria, wheel_polygon

T0 = datetime(2026, 1, 1, 8)


def _window(k, freqs, shapes, condition="AW0", vehicle="V1", path=None, speed=80.0,
            order=None):
    freqs = np.asarray(freqs, float)
    order = np.argsort(freqs) if order is None else np.asarray(order)
    return WindowModes(k, path or f"r{k // 4}.npz", k % 4, vehicle, "B1", condition, "",
                       speed, 0.84, T0 + timedelta(hours=6 * k), freqs[order],
                       np.full(freqs.size, 0.02), np.asarray(shapes)[:, order],
                       ("a", "b", "c", "d"))


SHAPES = np.array([[1, 1, 0.2], [1, -1, 0.9], [0.5, 0.3, -1], [0.2, 1, 0.4]], float)


def test_tracks_follow_drift_and_separate_close_modes_by_shape():
    """Two modes 1 % apart cross in frequency; MAC keeps each on its own track."""
    rng = np.random.default_rng(1)
    windows = []
    for k in range(24):
        fa = 50.0 * (1 - 0.002 * k)   # drifting down 0.2 %/window
        fb = 49.0 * (1 + 0.0005 * k)  # slowly up: they cross near k = 8
        noise = rng.normal(0, 0.01, 3)
        windows.append(_window(k, np.array([fa, fb, 80.0]) + noise, SHAPES))
    tracks = track_group(windows, TrackingConfig(frequency_tolerance=0.03, min_mac=0.8))
    assert len(tracks) == 3
    by_first = {round(t.points[0].frequency_hz): t for t in tracks}
    a, b = by_first[50], by_first[49]
    assert len(a.points) == len(b.points) == 24
    truth_a = 50.0 * (1 - 0.002 * np.arange(24))
    np.testing.assert_allclose(a.frequencies_hz, truth_a, atol=0.05)
    assert all(p.mac > 0.99 for p in a.points[1:])
    # numbered by median frequency: the 80 Hz mode is last
    assert tracks[-1].number == 3 and abs(tracks[-1].median_frequency_hz - 80) < 0.1


def test_frequency_only_pairing_would_swap_but_mac_does_not():
    """Without the MAC gate the assignment follows frequency; with it, the shape."""
    w0 = _window(0, [50.0, 52.0], SHAPES[:, :2])
    w1 = _window(1, [52.0, 50.0], SHAPES[:, :2])  # same shapes, frequencies exchanged
    with_mac = track_group([w0, w1], TrackingConfig(frequency_tolerance=0.05, min_mac=0.9))
    for track in with_mac:
        shapes = [p.window.shapes[:, p.mode_index] for p in track.points]
        assert np.allclose(shapes[0], shapes[1])


@settings(max_examples=30, deadline=None)
@given(slope=st.floats(-0.5, 0.5), n=st.integers(3, 30))
def test_slope_is_exact_on_linear_data(slope, n):
    windows = [_window(k, [40.0 + slope * k / 4, 90.0], SHAPES[:, :2]) for k in range(n)]
    (track, _) = track_group(windows, TrackingConfig(frequency_tolerance=0.2))
    # windows are 6 h apart: slope per day = 4 · slope per window... per 0.25 day
    assert slope_hz_per_day(track) == pytest.approx(slope, abs=1e-9)


def test_groups_and_trend_rows():
    windows = [_window(k, [40.0 + 0.1 * (k // 4), 90.0], SHAPES[:, :2], condition=c)
               for c in ("AW0", "AW3") for k in range(8)]
    groups = track_modes(windows, TrackingConfig())
    assert sorted(groups) == [("V1", "B1", "AW0"), ("V1", "B1", "AW3")]
    rows = trend_rows(groups[("V1", "B1", "AW0")][0])
    assert [(r.path, r.n_windows) for r in rows] == [("r0.npz", 4), ("r1.npz", 4)]
    assert rows[1].frequency_hz == pytest.approx(40.1) and rows[0].frequency_std_hz == 0


def test_margin_formula():
    band = ForbiddenBand(45.0, 50.0, "x")
    assert margin_percent(40.0, band) == pytest.approx(12.5)
    assert margin_percent(55.0, band) == pytest.approx(100 * 5 / 55)
    assert margin_percent(47.0, band) == pytest.approx(-100 * 2 / 47)


def test_plan_bands_from_wheel_polygon_and_eq11():
    """Eq. 15: f = v·r/(3.6·π·D); Eq. 11 forbids 0.85 ≤ f/f_n ≤ 1.15."""
    eq11 = builtin_criteria()["eq11"]
    plan = FrequencyPlan((wheel_polygon([4]),),
                         (PlanCase("frame", "AW0", np.array([43.8]), (eq11,)),), [100.0], [0.84])
    bands = forbidden_bands(AlarmConfig(), plan, 1, 100.0, 0.84)
    e = 100 * 4 / (3.6 * math.pi * 0.84)
    assert len(bands) == 1
    assert bands[0].low_hz == pytest.approx(e / 1.15)
    assert bands[0].high_hz == pytest.approx(e / 0.85)
    assert forbidden_bands(AlarmConfig(), plan, 1, None, None) == []


def test_alarm_levels():
    """Baseline 44 Hz, drifting to 43 Hz toward a 40–42.5 Hz band."""
    tracking = TrackingConfig(baseline_windows=3)
    alarms = AlarmConfig(avoid_bands_hz=[(40.0, 42.5)], warn_margin_percent=5,
                         max_drift_percent=3)
    drifting = [_window(k, [44.0 - k / 10, 90.0], SHAPES[:, :2]) for k in range(11)]
    (track, _) = track_group(drifting, tracking)
    status = drift_status(track, tracking, alarms)
    assert status.baseline_hz == pytest.approx(43.9) and status.latest_hz == pytest.approx(43.1)
    assert status.margin_percent == pytest.approx(100 * 0.6 / 43.1)
    assert status.level == "warning"
    steady = [_window(k, [44.0, 90.0], SHAPES[:, :2]) for k in range(11)]
    (track, _) = track_group(steady, tracking)
    assert drift_status(track, tracking, alarms).level == "ok"
    into = [_window(k, [44.0 - k / 4, 90.0], SHAPES[:, :2]) for k in range(11)]
    (track, _) = track_group(into, tracking)
    status = drift_status(track, tracking, alarms)
    assert status.level == "alarm" and any(r.startswith("in band") for r in status.reasons)
    assert any("drift" in r for r in status.reasons)
