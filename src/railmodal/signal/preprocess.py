"""Preparation of recorded signals: detrending, zero-phase filters, decimation, resampling
and selection of a stationary segment.

All functions take samples as an array whose **last axis is time** (one row per channel
for ``(n_channels, n_samples)``) and a sampling rate in Hz; they return new arrays and
never modify their input. Filters are Butterworth in second-order sections applied
forward and backward (:func:`scipy.signal.sosfiltfilt`): zero phase, squared magnitude
response, effective order ``2·order``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from scipy import signal as sps

from railmodal.errors import InputError

FILTER_KINDS = ("lowpass", "highpass", "bandpass", "bandstop")
"""Accepted values of ``kind`` in :func:`filter_zero_phase`."""


def detrend(data: np.ndarray, kind: str = "linear") -> np.ndarray:
    """Remove the mean or the least-squares line along the time axis.

    Parameters
    ----------
    data : numpy.ndarray
        Samples, time on the last axis (any unit; the result has the same unit).
    kind : {"linear", "constant"}
        ``"constant"`` removes the mean, ``"linear"`` the best-fit straight line.

    Returns
    -------
    numpy.ndarray
        Detrended copy, same shape and float dtype.
    """
    if kind not in ("linear", "constant"):
        raise InputError(f"must be 'linear' or 'constant', got {kind!r}", field="detrend")
    array = np.asarray(data)
    out = sps.detrend(array, axis=-1, type=kind)
    return out.astype(array.dtype if array.dtype.kind == "f" else np.float64, copy=False)


def _check_cutoffs(
    kind: str, cutoff_hz: float | tuple[float, float], sample_rate_hz: float
) -> float | tuple[float, float]:
    nyquist = sample_rate_hz / 2
    if kind not in FILTER_KINDS:
        raise InputError(f"must be one of {', '.join(FILTER_KINDS)}, got {kind!r}", field="filter")
    if kind in ("bandpass", "bandstop"):
        try:
            low, high = (float(c) for c in cutoff_hz)  # type: ignore[union-attr]
        except (TypeError, ValueError):
            raise InputError(
                f"a {kind} filter needs two cut-off frequencies (low, high) in Hz",
                field="cutoff_hz",
            ) from None
        if not 0 < low < high < nyquist:
            raise InputError(
                f"need 0 < low < high < Nyquist ({nyquist:g} Hz), got {low:g}, {high:g} Hz",
                field="cutoff_hz",
            )
        return (low, high)
    try:
        value = float(cutoff_hz)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(
            f"a {kind} filter needs one cut-off frequency in Hz", field="cutoff_hz"
        ) from None
    if not 0 < value < nyquist:
        raise InputError(
            f"need 0 < cut-off < Nyquist ({nyquist:g} Hz), got {value:g} Hz", field="cutoff_hz"
        )
    return value


def butterworth_sos(
    sample_rate_hz: float, kind: str, cutoff_hz: float | tuple[float, float], order: int = 4
) -> np.ndarray:
    """Second-order sections of a digital Butterworth filter.

    Parameters
    ----------
    sample_rate_hz : float
        Sampling rate in Hz.
    kind : {"lowpass", "highpass", "bandpass", "bandstop"}
        Filter type.
    cutoff_hz : float or (float, float)
        −3 dB frequency (one pass) in Hz; two for band filters.
    order : int
        Order of the one-pass filter (1–12).

    Returns
    -------
    numpy.ndarray
        ``(n_sections, 6)`` array for :func:`scipy.signal.sosfiltfilt`.
    """
    if not 1 <= int(order) <= 12:
        raise InputError(f"must be an integer 1–12, got {order!r}", field="order")
    cut = _check_cutoffs(kind, cutoff_hz, sample_rate_hz)
    return sps.butter(int(order), cut, btype=kind, fs=sample_rate_hz, output="sos")


def filter_zero_phase(
    data: np.ndarray,
    sample_rate_hz: float,
    kind: str,
    cutoff_hz: float | tuple[float, float],
    order: int = 4,
) -> np.ndarray:
    """Zero-phase Butterworth filtering (forward–backward, ``sosfiltfilt``).

    The magnitude response is the square of the one-pass Butterworth response, so a
    cut-off frequency is attenuated by 6 dB (−3 dB per pass) and there is no phase shift.

    Parameters
    ----------
    data : numpy.ndarray
        Samples, time on the last axis.
    sample_rate_hz : float
        Sampling rate in Hz.
    kind : {"lowpass", "highpass", "bandpass", "bandstop"}
        Filter type.
    cutoff_hz : float or (float, float)
        Cut-off frequency in Hz, or ``(low, high)`` for band filters.
    order : int
        One-pass Butterworth order.

    Returns
    -------
    numpy.ndarray
        Filtered copy, same shape and float dtype.
    """
    sos = butterworth_sos(sample_rate_hz, kind, cutoff_hz, order)
    array = np.asarray(data)
    n = array.shape[-1]
    padlen = min(3 * (2 * len(sos) + 1), n - 1)
    if n < 2:
        raise InputError("need at least two samples to filter", field="data")
    out = sps.sosfiltfilt(sos, array, axis=-1, padlen=padlen)
    return out.astype(array.dtype if array.dtype.kind == "f" else np.float64, copy=False)


def _stage_factors(factor: int) -> list[int]:
    """Split a decimation factor into stages of at most 8 (best stop-band per stage)."""
    stages = []
    remaining = factor
    for p in (8, 7, 6, 5, 4, 3, 2):
        while remaining % p == 0 and remaining > 1:
            stages.append(p)
            remaining //= p
    if remaining > 1:
        stages.append(remaining)
    return stages


def decimate(data: np.ndarray, factor: int) -> np.ndarray:
    """Anti-aliased decimation by an integer factor.

    Each stage (factor ≤ 8; larger factors are split into stages) low-passes with a
    zero-phase FIR filter (Hamming-windowed, cut-off at the new Nyquist frequency, 20·q+1
    taps, :func:`scipy.signal.decimate` with ``ftype="fir", zero_phase=True``) and keeps
    every ``q``-th sample starting with the first.

    Parameters
    ----------
    data : numpy.ndarray
        Samples, time on the last axis.
    factor : int
        Decimation factor ≥ 1; the new rate is ``sample_rate_hz / factor``.

    Returns
    -------
    numpy.ndarray
        ``ceil(n_samples / factor)`` samples per row.
    """
    factor = int(factor)
    if factor < 1:
        raise InputError(f"must be an integer ≥ 1, got {factor!r}", field="factor")
    out = np.asarray(data)
    dtype = out.dtype if out.dtype.kind == "f" else np.float64
    for q in _stage_factors(factor) if factor > 1 else []:
        if out.shape[-1] <= 3 * (20 * q + 1):
            raise InputError(
                f"too few samples ({out.shape[-1]}) to decimate by {q} with an anti-alias filter",
                field="factor",
            )
        out = sps.decimate(out, q, n=20 * q, ftype="fir", axis=-1, zero_phase=True)
    return out.astype(dtype, copy=False) if factor > 1 else out.copy()


def resample(
    data: np.ndarray, sample_rate_hz: float, new_rate_hz: float, max_denominator: int = 1000
) -> tuple[np.ndarray, float]:
    """Polyphase resampling to a new rate (anti-aliased, :func:`scipy.signal.resample_poly`).

    The ratio ``new / old`` is approximated by a fraction ``up/down`` with
    ``down ≤ max_denominator``; the rate actually reached is returned.

    Parameters
    ----------
    data : numpy.ndarray
        Samples, time on the last axis.
    sample_rate_hz : float
        Current rate in Hz.
    new_rate_hz : float
        Wanted rate in Hz.
    max_denominator : int
        Largest ``down`` factor of the rational approximation.

    Returns
    -------
    samples : numpy.ndarray
        Resampled copy.
    rate_hz : float
        Achieved rate ``sample_rate_hz · up / down`` in Hz.
    """
    if not (np.isfinite(new_rate_hz) and new_rate_hz > 0):
        raise InputError(f"must be a positive rate in Hz, got {new_rate_hz!r}", field="rate")
    ratio = Fraction(float(new_rate_hz) / float(sample_rate_hz)).limit_denominator(max_denominator)
    if ratio == 0:
        raise InputError(
            f"{new_rate_hz:g} Hz is too low for a rate of {sample_rate_hz:g} Hz", field="rate"
        )
    array = np.asarray(data)
    dtype = array.dtype if array.dtype.kind == "f" else np.float64
    if ratio == 1:
        return array.astype(dtype, copy=True), float(sample_rate_hz)
    out = sps.resample_poly(array, ratio.numerator, ratio.denominator, axis=-1)
    return out.astype(dtype, copy=False), float(
        sample_rate_hz
    ) * ratio.numerator / ratio.denominator


# -- stationary segment ------------------------------------------------------------------


@dataclass(frozen=True)
class StationarySegment:
    """Result of :func:`stationary_segment`: the chosen window and the evidence for it.

    Parameters
    ----------
    start_s, stop_s : float
        Chosen segment ``start_s ≤ t < stop_s`` in s, relative to the first sample
        (add the recording's ``start_time_s`` for absolute times).
    window_s : float
        Length of the analysis windows in s.
    window_start_s : numpy.ndarray
        Start time of each window in s, ``(n_windows,)``.
    rms : numpy.ndarray
        RMS of each channel in each window, ``(n_channels, n_windows)``, in the channel unit
        (after removing the window mean).
    reference_rms : numpy.ndarray
        Per-channel reference RMS (median over windows), ``(n_channels,)``.
    excess_kurtosis : numpy.ndarray
        Excess kurtosis (0 for a Gaussian) per channel and window, ``(n_channels, n_windows)``.
    accepted : numpy.ndarray
        ``(n_windows,)`` bool: every channel within the bounds in that window.
    rms_tolerance : float
        Bound used: ``|rms / reference_rms − 1| ≤ rms_tolerance``.
    max_excess_kurtosis : float
        Bound used: ``|excess kurtosis| ≤ max_excess_kurtosis``.
    """

    start_s: float
    stop_s: float
    window_s: float
    window_start_s: np.ndarray
    rms: np.ndarray
    reference_rms: np.ndarray
    excess_kurtosis: np.ndarray
    accepted: np.ndarray
    rms_tolerance: float
    max_excess_kurtosis: float

    @property
    def duration_s(self) -> float:
        """Length of the chosen segment in s."""
        return self.stop_s - self.start_s


def window_statistics(
    data: np.ndarray, sample_rate_hz: float, window_s: float, hop_s: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Running RMS and excess kurtosis over windows of ``window_s``, every ``hop_s``.

    Parameters
    ----------
    data : numpy.ndarray
        ``(n_channels, n_samples)`` samples.
    sample_rate_hz : float
        Sampling rate in Hz.
    window_s : float
        Window length in s (rounded to whole samples, ≥ 8 samples).
    hop_s : float, optional
        Step between window starts in s (rounded to whole samples); default ``window_s``
        (consecutive, non-overlapping windows).

    Returns
    -------
    window_start_s : numpy.ndarray
        ``(n_windows,)`` start of each window in s from the first sample.
    rms : numpy.ndarray
        ``(n_channels, n_windows)`` RMS about the window mean.
    excess_kurtosis : numpy.ndarray
        ``(n_channels, n_windows)`` ``m4 / m2² − 3`` (0 for a constant window).
    """
    array = np.atleast_2d(np.asarray(data))
    length = round(window_s * sample_rate_hz)
    hop = length if hop_s is None else round(hop_s * sample_rate_hz)
    if length < 8:
        raise InputError(
            f"window of {window_s:g} s holds fewer than 8 samples at {sample_rate_hz:g} Hz",
            field="window_s",
        )
    if not 1 <= hop <= length:
        raise InputError(
            f"hop must be between one sample and the window ({window_s:g} s), got {hop_s!r} s",
            field="hop_s",
        )
    if array.shape[1] < length:
        raise InputError(
            f"recording ({array.shape[1] / sample_rate_hz:g} s) is shorter than one window "
            f"({window_s:g} s)",
            field="window_s",
        )
    n_windows = (array.shape[1] - length) // hop + 1
    rms = np.empty((array.shape[0], n_windows))
    kurt = np.empty((array.shape[0], n_windows))
    for row in range(array.shape[0]):
        x = np.asarray(array[row, : (n_windows - 1) * hop + length], dtype=np.float64)
        blocks = np.lib.stride_tricks.sliding_window_view(x, length)[::hop]
        centred = blocks - blocks.mean(axis=1, keepdims=True)
        m2 = np.mean(centred**2, axis=1)
        m4 = np.mean(centred**4, axis=1)
        rms[row] = np.sqrt(m2)
        with np.errstate(divide="ignore", invalid="ignore"):
            kurt[row] = np.where(m2 > 0, m4 / np.where(m2 > 0, m2, 1.0) ** 2 - 3.0, 0.0)
    starts = np.arange(n_windows) * hop / sample_rate_hz
    return starts, rms, kurt


def stationary_segment(
    data: np.ndarray,
    sample_rate_hz: float,
    *,
    min_length_s: float = 30.0,
    window_s: float = 1.0,
    hop_s: float | None = None,
    rms_tolerance: float = 0.5,
    max_excess_kurtosis: float = 1.5,
    reference_rms: np.ndarray | None = None,
) -> StationarySegment:
    """Longest run of windows whose running RMS and kurtosis stay within bounds.

    The record is cut into windows of ``window_s`` starting every ``hop_s``. A window is
    accepted when, for every channel, its RMS lies within ``rms_tolerance`` (relative) of
    the channel's reference RMS (default: the median over all windows) and its excess kurtosis
    is at most ``max_excess_kurtosis`` in magnitude (a Gaussian stationary response has
    0; impacts and transients raise it). The longest run of consecutive accepted windows is
    returned, with all per-window values so that the choice can be inspected and overridden.

    Parameters
    ----------
    data : numpy.ndarray
        ``(n_channels, n_samples)`` samples.
    sample_rate_hz : float
        Sampling rate in Hz.
    min_length_s : float
        Shortest acceptable segment in s.
    window_s : float
        Window length in s.
    hop_s : float, optional
        Step between windows in s (default ``window_s``: consecutive windows). A smaller
        hop places the segment ends more finely.
    rms_tolerance : float
        Relative RMS bound (0.5: within ±50 % of the reference).
    max_excess_kurtosis : float
        Bound on ``|kurtosis − 3|``.
    reference_rms : numpy.ndarray, optional
        Per-channel reference RMS in the channel units (default: median of window RMS).

    Returns
    -------
    StationarySegment
        The chosen segment's start and stop (s), and the per-window RMS, kurtosis and
        acceptance behind the choice.

    Raises
    ------
    InputError
        If no run of at least ``min_length_s`` satisfies the bounds.
    """
    starts, rms, kurt = window_statistics(data, sample_rate_hz, window_s, hop_s)
    length_s = round(window_s * sample_rate_hz) / sample_rate_hz
    step_s = starts[1] - starts[0] if starts.size > 1 else length_s
    reference = np.median(rms, axis=1) if reference_rms is None else np.asarray(reference_rms)
    if reference.shape != (rms.shape[0],):
        raise InputError(
            f"needs one value per channel ({rms.shape[0]}), got shape {reference.shape}",
            field="reference_rms",
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.where(reference[:, None] > 0, rms / reference[:, None] - 1.0, np.inf)
    ok = (np.abs(relative) <= rms_tolerance) & (np.abs(kurt) <= max_excess_kurtosis)
    accepted = np.all(ok, axis=0)
    best_start, best_len, run_start = 0, 0, None
    for index, flag in enumerate([*accepted.tolist(), False]):
        if flag and run_start is None:
            run_start = index
        elif not flag and run_start is not None:
            if index - run_start > best_len:
                best_start, best_len = run_start, index - run_start
            run_start = None
    # a run of k windows covers (k - 1) hops plus one window
    covered_s = (best_len - 1) * step_s + length_s if best_len else 0.0
    if best_len < 1 or covered_s < min_length_s - 1e-9:
        raise InputError(
            f"no stationary segment of {min_length_s:g} s: the longest run within the bounds "
            f"(RMS ±{rms_tolerance:.0%}, |excess kurtosis| ≤ {max_excess_kurtosis:g}) is "
            f"{covered_s:g} s",
            field="segment",
        )
    return StationarySegment(
        start_s=float(starts[best_start]),
        stop_s=float(starts[best_start] + covered_s),
        window_s=float(length_s),
        window_start_s=starts,
        rms=rms,
        reference_rms=reference,
        excess_kurtosis=kurt,
        accepted=accepted,
        rms_tolerance=float(rms_tolerance),
        max_excess_kurtosis=float(max_excess_kurtosis),
    )
