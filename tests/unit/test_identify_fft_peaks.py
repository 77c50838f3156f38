"""FFT peak picking against the analytic spectrum of a decaying sinusoid."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

from railmodal.errors import InputError
from railmodal.identify.fft_peaks import amplitude_spectrum, decay_window, fft_peak_frequencies


def _dtft_power(frequency_hz, damped_hz, zeta, rate):
    """|X(f)|² of x_k = e^{−σ k Δt} cos(ω_d k Δt), k ≥ 0 (infinite record, analytic)."""
    dt = 1 / rate
    wd = 2 * math.pi * damped_hz
    sigma = zeta * wd / math.sqrt(1 - zeta**2)
    z = np.exp((-sigma + 1j * wd) * dt)
    e = np.exp(-2j * math.pi * np.asarray(frequency_hz) * dt)
    transform = 0.5 * dt * (1 / (1 - z * e) + 1 / (1 - np.conj(z) * e))
    return np.abs(transform) ** 2


def _analytic_peak(damped_hz, zeta, rate):
    result = scipy.optimize.minimize_scalar(
        lambda f: -_dtft_power(f, damped_hz, zeta, rate),
        bounds=(0.5 * damped_hz, 1.5 * damped_hz), method="bounded",
        options={"xatol": 1e-9},
    )
    return result.x


@pytest.mark.parametrize(("damped_hz", "zeta"), [(1.0, 0.2), (1.2, 0.1), (10.0, 0.05),
                                                  (12.0, 0.01)])
def test_peak_matches_analytic_spectrum_peak_of_a_decaying_sinusoid(damped_hz, zeta):
    rate = 200.0
    duration = min(60.0, 40 / (zeta * 2 * math.pi * damped_hz))  # decays to e^-40
    t = np.arange(round(duration * rate)) / rate
    wd = 2 * math.pi * damped_hz
    sigma = zeta * wd / math.sqrt(1 - zeta**2)
    signal = np.exp(-sigma * t) * np.cos(wd * t)
    peaks = fft_peak_frequencies(signal, rate, window="boxcar", zero_padding=8,
                                 fmin_hz=0.2, fmax_hz=30.0)
    assert len(peaks) == 1
    truth = _analytic_peak(damped_hz, zeta, rate)
    resolution = peaks.spectrum.resolution_hz
    assert abs(peaks.frequency_hz[0] - truth) < 0.02 * resolution
    # the heavily damped case shows why a peak is not the damped frequency
    if zeta >= 0.1:
        assert abs(truth / damped_hz - 1) > 0.004


def test_interpolation_beats_the_bin_and_spectrum_scaling_is_the_fourier_transform():
    rate, damped_hz, zeta = 100.0, 7.3, 0.03
    t = np.arange(2000) / rate
    wd = 2 * math.pi * damped_hz
    sigma = zeta * wd / math.sqrt(1 - zeta**2)
    signal = np.exp(-sigma * t) * np.cos(wd * t)
    truth = _analytic_peak(damped_hz, zeta, rate)
    errors = {}
    for method in ("none", "quadratic", "gaussian"):
        peaks = fft_peak_frequencies(signal, rate, window="boxcar", zero_padding=1,
                                     interpolation=method, fmax_hz=20.0)
        errors[method] = abs(peaks.frequency_hz[0] - truth)
    assert errors["gaussian"] < errors["none"] / 5
    assert errors["quadratic"] < errors["none"]
    spectrum = amplitude_spectrum(signal, rate, window="boxcar", zero_padding=4)
    k = np.argmin(abs(spectrum.frequency_hz - 3.0))
    analytic = math.sqrt(_dtft_power(spectrum.frequency_hz[k], damped_hz, zeta, rate))
    assert spectrum.magnitude[0, k] == pytest.approx(analytic, rel=1e-6)


def test_half_power_damping_of_a_lightly_damped_mode():
    rate, damped_hz, zeta = 100.0, 10.0, 0.01
    t = np.arange(round(120 * rate)) / rate
    wd = 2 * math.pi * damped_hz
    signal = np.exp(-zeta * wd * t) * np.sin(wd * t)
    peaks = fft_peak_frequencies(signal, rate, window="boxcar", fmax_hz=20.0)
    assert peaks.half_power_damping_ratio[0] == pytest.approx(zeta, rel=0.1)


def test_multichannel_peaks_and_threshold():
    rate = 200.0
    t = np.arange(4000) / rate
    a = np.exp(-0.3 * t) * np.cos(2 * math.pi * 2.0 * t)
    b = 1e-3 * np.exp(-0.5 * t) * np.cos(2 * math.pi * 9.0 * t)
    data = np.vstack([a + b, 1e3 * b])  # second channel: 9 Hz only, large units
    peaks = fft_peak_frequencies(data, rate, fmax_hz=20.0)
    # normalised per channel, the 9 Hz mode counts although tiny in channel 1
    assert np.allclose(peaks.frequency_hz, [2.0, 9.0], atol=0.01)
    single = fft_peak_frequencies(data[:1], rate, fmax_hz=20.0)
    assert np.allclose(single.frequency_hz, [2.0], atol=0.01)


def test_decay_window_and_bad_input():
    window = decay_window(100, 0.1)
    assert window[0] == 1 and window[89] == 1 and window[-1] == pytest.approx(0, abs=1e-12)
    with pytest.raises(InputError, match="fmax_hz"):
        fft_peak_frequencies(np.zeros(100), 100.0, fmax_hz=80.0)
    with pytest.raises(InputError, match="window"):
        fft_peak_frequencies(np.ones(100), 100.0, window="no-such-window")
    with pytest.raises(InputError, match="data"):
        fft_peak_frequencies(np.array([1.0, np.nan] * 10), 100.0)
