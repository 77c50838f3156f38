"""Correlations, Welch and positive power spectra against independent direct computations."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

import railmodal.signal.spectra as spectra_module
from railmodal.errors import InputError
from railmodal.signal.spectra import (
    choose_references,
    correlation_functions,
    exponential_window_decay,
    positive_power_spectra,
    welch_cross_spectra,
)


def _direct_correlation(y: np.ndarray, lags: int, refs: list[int]) -> np.ndarray:
    n = y.shape[1]
    out = np.empty((lags, y.shape[0], len(refs)))
    for tau in range(lags):
        for j, ref in enumerate(refs):
            out[tau, :, j] = y[:, tau:] @ y[ref, : n - tau] / (n - tau)
    return out


@settings(max_examples=25, deadline=None)
@given(
    n_channels=st.integers(1, 4),
    n_samples=st.integers(40, 700),
    lags=st.integers(2, 20),
    seed=st.integers(0, 10_000),
)
def test_correlations_equal_direct_unbiased_sums(n_channels, n_samples, lags, seed):
    y = np.random.default_rng(seed).standard_normal((n_channels, n_samples))
    refs = list(range(n_channels))[:2]
    result = correlation_functions(y, 100.0, lags, refs)
    np.testing.assert_allclose(result.values, _direct_correlation(y, lags, refs),
                               rtol=1e-10, atol=1e-12)


def test_correlations_do_not_depend_on_chunking(monkeypatch):
    y = np.random.default_rng(1).standard_normal((3, 5000))
    whole = correlation_functions(y, 1.0, 64, [0, 2]).values
    monkeypatch.setattr(spectra_module, "_CHUNK_ELEMENTS", 1)  # one block per chunk
    streamed = correlation_functions(y, 1.0, 64, [0, 2]).values
    np.testing.assert_allclose(streamed, whole, rtol=1e-12, atol=1e-14)


def test_output_is_the_delayed_signal():
    # y1(k) = y0(k - 5): R_10(5) = E[y1(k+5) y0(k)] = var, R_01(5) ≈ 0
    x = np.random.default_rng(2).standard_normal(20000)
    y = np.vstack([x[5:], x[:-5]])
    r = correlation_functions(y, 1.0, 10, [0, 1]).values
    assert r[5, 1, 0] == pytest.approx(1.0, abs=0.05)
    assert abs(r[5, 0, 1]) < 0.05


def test_welch_matches_scipy_csd():
    y = np.random.default_rng(3).standard_normal((3, 8192))
    ours = welch_cross_spectra(y, 256.0, 512, references=[1])
    # scipy: csd(x, y) = E[conj(X) Y] → ours S_i1 = E[X_i conj(X_1)] = csd(y1, yi), two-sided
    for i in range(3):
        f, pxy = signal.csd(y[1], y[i], fs=256.0, nperseg=512, noverlap=256,
                            return_onesided=False, detrend=False, scaling="density")
        keep = f >= 0  # scipy's two-sided grid puts Nyquist at −fs/2: compare below it
        np.testing.assert_allclose(ours.values[:256, i, 0], pxy[keep], rtol=1e-9, atol=1e-12)


def test_positive_spectrum_of_exponential_correlation_is_analytic():
    # R(τ) = a^τ (an AR(1) correlation); S⁺ = Δt[1/2 + Σ_{τ≥1} (a w)^τ z^τ], w = e^{-αΔt}
    fs, a, lags = 50.0, 0.9, 400
    corr = spectra_module.Correlations(
        (a ** np.arange(lags))[:, None, None], fs, (0,), 10**6
    )
    half = positive_power_spectra(corr, window_end=0.2, n_fft=4096)
    alpha = exponential_window_decay(lags, fs, 0.2)
    assert half.window_decay_per_s == pytest.approx(alpha)
    q = a * np.exp(-alpha / fs) * np.exp(-2j * np.pi * half.frequencies_hz / fs)
    expected = (0.5 + q / (1 - q)) / fs
    np.testing.assert_allclose(half.values[:, 0, 0], expected, rtol=1e-6, atol=1e-9)
    # 2 Re S⁺ is the power spectrum: positive everywhere
    assert np.all(2 * half.values.real > 0)


def test_choose_references_covers_all_modes():
    rng = np.random.default_rng(4)
    n = 60_000
    # three narrow-band sources, each seen strongly by one channel only
    sources = []
    for f0 in (20.0, 45.0, 80.0):
        b, a = signal.iirpeak(f0, 30.0, fs=500.0)
        sources.append(signal.lfilter(b, a, rng.standard_normal(n)))
    sources = np.array(sources)
    mixing = 0.05 * rng.standard_normal((8, 3))
    mixing[2, 0] = mixing[5, 1] = mixing[7, 2] = 1.0
    y = mixing @ sources + 0.01 * rng.standard_normal((8, n))
    full = welch_cross_spectra(y, 500.0, 1024)
    refs = choose_references(full, 3, 5.0, 120.0)
    assert set(refs) == {2, 5, 7}


def test_bad_inputs_raise_input_error():
    y = np.zeros((2, 100))
    with pytest.raises(InputError):
        correlation_functions(y, 1.0, 80)
    with pytest.raises(InputError):
        correlation_functions(y, 1.0, 10, references=[3])
    with pytest.raises(InputError):
        welch_cross_spectra(y, 1.0, 1000)
    y[0, 3] = np.nan
    with pytest.raises(InputError):
        correlation_functions(y, 1.0, 10)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.one_of(st.integers(-3, 3).map(float), st.floats(-10, 10, allow_nan=False)),
        min_size=0,
        max_size=80,
    )
)
def test_peak_prominences_match_scipy_find_peaks(values):
    # Peer truth: scipy.signal.find_peaks(prominence=0), plateaus and ties included.
    from scipy.signal import find_peaks

    from railmodal.signal.spectra import peak_prominences

    x = np.asarray(values, dtype=float)
    peaks, prominences = peak_prominences(x)
    expected, props = find_peaks(x, prominence=0.0)
    assert np.array_equal(peaks, expected)
    assert np.allclose(prominences, props["prominences"])
