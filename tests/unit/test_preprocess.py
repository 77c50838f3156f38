"""Preparation of signals against analytic truths (sines through known filters, ...)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal as sps

from railmodal.errors import InputError
from railmodal.signal.preprocess import (
    butterworth_sos,
    decimate,
    detrend,
    filter_zero_phase,
    resample,
    stationary_segment,
    window_statistics,
)

FS = 1024.0


def tone(frequency_hz, seconds=8.0, fs=FS, amplitude=1.0, phase=0.0):
    t = np.arange(int(seconds * fs)) / fs
    return amplitude * np.sin(2 * np.pi * frequency_hz * t + phase)


def test_detrend_removes_line_exactly():
    t = np.arange(1000) / FS
    x = 3.0 + 2.5 * t + tone(50, seconds=1000 / FS)
    y = detrend(x[None, :])
    residual_line = np.polyfit(t, y[0], 1)
    assert abs(residual_line[0]) < 1e-10 and abs(residual_line[1]) < 1e-10
    np.testing.assert_allclose(detrend(np.full(10, 4.0), "constant"), 0.0)


@pytest.mark.parametrize("frequency", [5.0, 40.0, 120.0])
def test_zero_phase_lowpass_gain_is_squared_butterworth(frequency):
    cutoff, order = 40.0, 4
    x = tone(frequency)
    y = filter_zero_phase(x, FS, "lowpass", cutoff, order=order)
    centre = slice(2048, -2048)  # away from the edges
    gain = np.std(y[centre]) / np.std(x[centre])
    expected = 1.0 / (1.0 + (frequency / cutoff) ** (2 * order))  # |H|² of an analog Butterworth
    # digital (bilinear) Butterworth differs from the analog formula slightly at 120 Hz
    assert gain == pytest.approx(expected, rel=0.02, abs=1e-4)
    # zero phase: the output peaks where the input peaks
    lag = np.argmax(sps.correlate(y[centre], x[centre], mode="full")) - (x[centre].size - 1)
    if expected > 0.1:
        assert lag == 0


def test_bandpass_keeps_band_and_rejects_outside():
    x = tone(3.0) + tone(60.0) + tone(300.0)
    y = filter_zero_phase(x, FS, "bandpass", (40.0, 100.0), order=6)
    centre = slice(2048, -2048)
    np.testing.assert_allclose(y[centre], tone(60.0)[centre], atol=0.01)


def test_filter_rejects_bad_cutoffs():
    with pytest.raises(InputError, match="Nyquist"):
        butterworth_sos(FS, "lowpass", 600.0)
    with pytest.raises(InputError, match="two cut-off"):
        butterworth_sos(FS, "bandpass", 10.0)
    with pytest.raises(InputError, match="one of"):
        butterworth_sos(FS, "notch", 10.0)


def test_decimate_keeps_passband_and_removes_alias():
    # 60 Hz stays; 400 Hz would alias to 400 - 256 = 144 Hz... after /4 (Nyquist 128 Hz)
    x = tone(60.0) + tone(400.0)
    y = decimate(x, 4)
    assert y.shape[-1] == x.size // 4
    reference = tone(60.0, fs=FS / 4)
    centre = slice(256, -256)
    np.testing.assert_allclose(y[centre], reference[centre], atol=0.01)


def test_decimate_by_large_factor_in_stages():
    x = tone(2.0, seconds=20.0)
    y = decimate(x, 64)
    reference = tone(2.0, seconds=20.0, fs=FS / 64)
    np.testing.assert_allclose(y[20:-20], reference[20:-20], atol=0.01)


def test_resample_rational_rate():
    x = tone(50.0, seconds=4.0)
    y, rate = resample(x, FS, 1000.0)
    assert rate == 1000.0
    reference = tone(50.0, seconds=4.0, fs=1000.0)
    np.testing.assert_allclose(y[100:-100], reference[100:-100], atol=0.01)


def test_window_statistics_of_gaussian_and_impulse():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((1, int(60 * FS)))
    x[0, int(30.5 * FS)] = 60.0  # one impact in window 30
    starts, rms, kurt = window_statistics(x, FS, 1.0)
    assert starts.size == 60
    assert np.median(rms) == pytest.approx(1.0, rel=0.02)
    assert kurt[0, 30] > 20
    # sample excess kurtosis of 1024 Gaussian values: standard deviation sqrt(24/1024) = 0.15
    assert np.all(np.abs(np.delete(kurt[0], 30)) < 1.0)


def _run_with_segments(seed=2):
    """20 s loud transient, 50 s stationary, an impact at 75 s, 15 s quiet."""
    rng = np.random.default_rng(seed)
    n = int(100 * FS)
    x = rng.standard_normal((3, n))
    x[:, : int(20 * FS)] *= 5.0
    x[:, int(85 * FS) :] *= 0.1
    x[1, int(75.2 * FS)] = 80.0
    return x


def test_stationary_segment_finds_the_planted_window():
    result = stationary_segment(_run_with_segments(), FS, min_length_s=30.0)
    assert result.start_s == pytest.approx(20.0)
    assert result.stop_s == pytest.approx(75.0)
    assert result.accepted.sum() >= 55
    assert result.rms.shape == (3, 100)


@pytest.mark.slow
def test_overlapping_windows_place_the_ends_finely():
    # impact at 75.2 s: with 1 s windows every 0.1 s the segment ends between 74.2 and 75.2 s
    result = stationary_segment(_run_with_segments(), FS, min_length_s=30.0, hop_s=0.1)
    assert result.start_s == pytest.approx(20.0, abs=0.101)
    assert 74.2 - 1e-9 <= result.stop_s <= 75.2 + 1e-9
    assert result.window_start_s[1] == pytest.approx(0.1, abs=1 / FS)


def test_stationary_segment_bounds_can_be_overridden():
    data = _run_with_segments()
    loose = stationary_segment(
        data, FS, min_length_s=10.0, rms_tolerance=2.0, max_excess_kurtosis=1e4
    )
    assert loose.start_s == pytest.approx(20.0)  # 5× RMS still outside ±200 %
    assert loose.stop_s == pytest.approx(100.0)  # impact and 0.1× quiet end tolerated now
    with pytest.raises(InputError, match="no stationary segment of 60 s"):
        stationary_segment(data, FS, min_length_s=60.0)


@settings(max_examples=20, deadline=None)
@given(st.integers(2, 12), st.floats(0.2, 3.0))
def test_decimated_white_noise_keeps_in_band_power(factor, scale):
    rng = np.random.default_rng(factor)
    x = scale * rng.standard_normal(int(16 * FS))
    y = decimate(x, factor)
    # white noise: the anti-alias filter keeps ~1/factor of the power
    assert np.var(y) == pytest.approx(scale**2 / factor, rel=0.15)
