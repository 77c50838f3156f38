"""Signal processing: spectra, windows, filters, resampling and peak picking.

Pure functions on numpy arrays (samples in, arrays or result objects out); no file I/O.

Workflow::

    from railmodal.signal import correlation_functions, positive_power_spectra
    correlations = correlation_functions(data, sample_rate_hz, n_lags=512)
    spectra = positive_power_spectra(correlations)   # CrossSpectra, Hz axis

Modules: :mod:`~railmodal.signal.spectra` (correlations, cross-spectra, references, peak
prominences) and :mod:`~railmodal.signal.preprocess` (detrend, zero-phase filters,
decimation, resampling, stationary segments). The names below are imported on first use.
"""

from railmodal._lazy import lazy_exports

_EXPORTS = {
    "preprocess": (
        "StationarySegment",
        "butterworth_sos",
        "decimate",
        "detrend",
        "filter_zero_phase",
        "resample",
        "stationary_segment",
        "window_statistics",
    ),
    "spectra": (
        "Correlations",
        "CrossSpectra",
        "choose_references",
        "correlation_functions",
        "exponential_window_decay",
        "peak_prominences",
        "positive_power_spectra",
        "welch_cross_spectra",
    ),
}
__getattr__, __dir__, __all__ = lazy_exports(__name__, _EXPORTS, globals())
