"""The spectra on numpy's FFT equal those on ``scipy.fft`` (the code before issue #17).

``railmodal.signal.spectra`` moved from ``scipy.fft`` to ``numpy.fft`` to keep ``scipy`` out
of the command-line start-up. Both wrap pocketfft, so the estimates must agree to rounding.
The reference run is the same module with its ``np.fft`` replaced by ``scipy.fft`` (and its
FFT length by ``scipy.fft.next_fast_len``): the old code path, replayed.
"""

from __future__ import annotations

import types

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import fft as sp_fft

import railmodal.signal.spectra as spectra_module
from railmodal.errors import InputError


class _NumpyWithScipyFft(types.ModuleType):
    """``numpy`` with its ``fft`` namespace replaced by ``scipy.fft``."""

    fft = sp_fft

    def __getattr__(self, name: str):
        return getattr(np, name)


def _on_scipy_fft(name: str, *args, **kwargs):
    """Run ``name(*args, **kwargs)`` of the spectra module on ``scipy.fft``."""
    saved = spectra_module.np, spectra_module._next_fast_length
    spectra_module.np = _NumpyWithScipyFft("numpy")
    spectra_module._next_fast_length = lambda target: sp_fft.next_fast_len(target, real=True)
    try:
        return getattr(spectra_module, name)(*args, **kwargs)
    finally:
        spectra_module.np, spectra_module._next_fast_length = saved


def _assert_close(new: np.ndarray, old: np.ndarray) -> None:
    scale = float(np.max(np.abs(old)))
    assert new.shape == old.shape
    assert new.dtype == old.dtype
    assert float(np.max(np.abs(new - old))) <= 1e-12 * scale


@settings(max_examples=40, deadline=None)
@given(target=st.integers(1, 10**12))
def test_fast_length_equals_scipy_next_fast_len(target):
    assert spectra_module._next_fast_length(target) == sp_fft.next_fast_len(target, real=True)


def test_fast_length_of_every_small_target_equals_scipy():
    for target in range(1, 5000):
        assert spectra_module._next_fast_length(target) == sp_fft.next_fast_len(target, real=True)


def test_fast_length_rejects_zero():
    with pytest.raises(InputError, match="target"):
        spectra_module._next_fast_length(0)


@settings(max_examples=30, deadline=None)
@given(
    n_channels=st.integers(1, 6),
    n_samples=st.integers(40, 3000),
    lag_fraction=st.floats(0.0, 1.0),
    n_refs=st.integers(1, 3),
    window_end=st.sampled_from([0.1, 0.5, 1.0]),
    seed=st.integers(0, 10_000),
)
def test_correlations_and_half_spectra_equal_the_scipy_fft_code(
    n_channels, n_samples, lag_fraction, n_refs, window_end, seed
):
    y = np.random.default_rng(seed).standard_normal((n_channels, n_samples))
    n_lags = 2 + int(lag_fraction * (n_samples // 2 - 2))
    refs = list(range(min(n_refs, n_channels)))
    new = spectra_module.correlation_functions(y, 256.0, n_lags, refs)
    old = _on_scipy_fft("correlation_functions", y, 256.0, n_lags, refs)
    _assert_close(new.values, old.values)
    new_half = spectra_module.positive_power_spectra(new, window_end)
    old_half = _on_scipy_fft("positive_power_spectra", old, window_end)
    _assert_close(new_half.values, old_half.values)
    np.testing.assert_array_equal(new_half.frequencies_hz, old_half.frequencies_hz)


@settings(max_examples=30, deadline=None)
@given(
    n_channels=st.integers(1, 5),
    n_samples=st.integers(64, 4000),
    segment_fraction=st.floats(0.0, 1.0),
    overlap=st.sampled_from([0.0, 0.5, 0.66]),
    seed=st.integers(0, 10_000),
)
def test_welch_spectra_equal_the_scipy_fft_code(
    n_channels, n_samples, segment_fraction, overlap, seed
):
    y = np.random.default_rng(seed).standard_normal((n_channels, n_samples))
    segment = 8 + int(segment_fraction * (n_samples - 8))
    refs = [0] if n_channels == 1 else [0, n_channels - 1]
    kwargs = {"references": refs, "overlap": overlap}
    new = spectra_module.welch_cross_spectra(y, 100.0, segment, **kwargs)
    old = _on_scipy_fft("welch_cross_spectra", y, 100.0, segment, **kwargs)
    _assert_close(new.values, old.values)
    np.testing.assert_array_equal(new.frequencies_hz, old.frequencies_hz)


def test_single_precision_samples_keep_their_precision():
    y = np.random.default_rng(3).standard_normal((3, 900)).astype(np.float32)
    new = spectra_module.correlation_functions(y, 50.0, 40)
    old = _on_scipy_fft("correlation_functions", y, 50.0, 40)
    assert new.values.dtype == old.values.dtype
    scale = float(np.max(np.abs(old.values)))
    assert float(np.max(np.abs(new.values - old.values))) <= 1e-5 * scale
