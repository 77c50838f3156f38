"""Damped natural frequencies from FFT peaks of free-decay signals (peak picking).

The drop-test paper's method: the FFT of the measured (or simulated) accelerations, with a
window and zero padding, and the peaks of the magnitude spectrum taken as the damped
natural frequencies. Here:

1. each channel is multiplied by a window (default ``"decay"``: flat, with a cosine taper
   over the last 10 % of the record so that a free decay that has not died out does not
   leak; any :func:`scipy.signal.get_window` name is also accepted) and zero-padded to
   ``zero_padding`` times its length (rounded up to a power of two);
2. the channels' power spectra, each normalised to its own maximum inside the band, are
   summed into one combined spectrum (every channel counts, whatever its scale);
3. local maxima of the combined spectrum inside ``[fmin_hz, fmax_hz]`` higher than
   ``min_relative_power`` of the largest and with that prominence are kept;
4. each peak is located between the bins by fitting a parabola through the three bins
   around it on the log power (Gaussian interpolation, default), on the power
   (``"quadratic"``), or not at all (``"none"``).

The result is the frequency of the spectral *peak*. For a lightly damped mode this is
close to the damped natural frequency ``f_d``; for a heavily damped mode it is not: the
magnitude spectrum of ``e^{−σt} cos(ω_d t)`` peaks at ``sqrt(ω_d² − σ²)``-like values that
depend on the signal's phase and on whether it is a displacement or an acceleration
(``ζ = 0.2`` moves the peak by several percent). That bias, not the bin resolution, limits
the method on carbody modes; :mod:`railmodal.identify.era` removes it.

A half-power (−3 dB) bandwidth damping estimate is given per peak as an indication only
(it is biased for heavy damping and for close modes; NaN where the half-power points are
not bracketed by the neighbouring minima).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike

from railmodal.errors import InputError
from railmodal.identify._checks import as_channels, positive

PeakInterpolation = Literal["gaussian", "quadratic", "none"]


@dataclass(frozen=True, eq=False)
class Spectrum:
    """Magnitude spectra of the channels and their combination.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Bin frequencies in Hz, ``(n_bins,)`` from 0 to the Nyquist frequency.
    magnitude : numpy.ndarray
        ``|X|`` per channel, ``(n_channels, n_bins)``, in the channels' unit × s (the
        FFT scaled by the sampling interval, an estimate of the continuous transform).
    combined_power : numpy.ndarray
        Sum over the channels of ``|X|²`` normalised to each channel's in-band maximum,
        ``(n_bins,)``, dimensionless (its maximum is at most ``n_channels``).
    window : str
        Window applied before the FFT.
    n_fft : int
        FFT length after zero padding.
    """

    frequency_hz: np.ndarray
    magnitude: np.ndarray
    combined_power: np.ndarray
    window: str
    n_fft: int

    @property
    def resolution_hz(self) -> float:
        """Bin spacing in Hz."""
        return float(self.frequency_hz[1] - self.frequency_hz[0])


@dataclass(frozen=True, eq=False)
class SpectrumPeaks:
    """Peaks picked from a combined spectrum, in increasing frequency.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Interpolated peak frequencies in Hz, ``(n_peaks,)`` — estimates of the damped
        natural frequencies.
    bin_index : numpy.ndarray
        Index of the highest bin of each peak, ``(n_peaks,)``.
    relative_power : numpy.ndarray
        Combined power at the peak divided by the largest in-band value, ``(n_peaks,)``.
    half_power_damping_ratio : numpy.ndarray
        Half-power bandwidth estimate ``(f₂ − f₁)/(2 f_peak)`` (dimensionless), NaN where
        not bracketed.
    spectrum : Spectrum
        The spectrum the peaks were picked from.
    settings : dict
        Parameters used (``fmin_hz``, ``fmax_hz`` in Hz, ``zero_padding``, ...).
    """

    frequency_hz: np.ndarray
    bin_index: np.ndarray
    relative_power: np.ndarray
    half_power_damping_ratio: np.ndarray
    spectrum: Spectrum
    settings: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.frequency_hz.size)


def decay_window(n_samples: int, taper_fraction: float = 0.1) -> np.ndarray:
    """Return a flat window with a half-cosine taper to zero over the last ``taper_fraction``.

    Parameters
    ----------
    n_samples : int
        Window length.
    taper_fraction : float
        Share of the length (0–1) tapered at the end.

    Returns
    -------
    numpy.ndarray
        ``(n_samples,)`` weights in [0, 1].
    """
    weights = np.ones(n_samples)
    n_taper = round(taper_fraction * n_samples)
    if n_taper > 0:
        weights[n_samples - n_taper :] = 0.5 * (
            1 + np.cos(np.pi * np.arange(1, n_taper + 1) / n_taper)
        )
    return weights


def amplitude_spectrum(
    data: ArrayLike,
    sample_rate_hz: float,
    *,
    window: str = "decay",
    zero_padding: int = 4,
    fmin_hz: float = 0.0,
    fmax_hz: float | None = None,
) -> Spectrum:
    """Compute the windowed, zero-padded magnitude spectra of the channels.

    Parameters
    ----------
    data : array_like
        Samples ``(n_channels, n_samples)`` (a 1-D array is one channel), any unit.
    sample_rate_hz : float
        Sampling rate in Hz.
    window : str
        ``"decay"`` (see :func:`decay_window`), ``"boxcar"`` or any
        :func:`scipy.signal.get_window` name (``"hann"``, ``"flattop"``, ...).
    zero_padding : int
        FFT length as a multiple of the record length (≥ 1; rounded up to a power of two).
    fmin_hz, fmax_hz : float
        Band in Hz over which each channel's power is normalised for the combination.

    Returns
    -------
    Spectrum
        Bin frequencies (Hz), magnitude per channel (the channels' unit × s) and the
        normalised combined power.
    """
    samples = _as_channels(data)
    rate = _positive(sample_rate_hz, "sample_rate_hz")
    n_samples = samples.shape[1]
    if zero_padding < 1 or int(zero_padding) != zero_padding:
        raise InputError(f"must be an integer ≥ 1, got {zero_padding!r}", field="zero_padding")
    if window == "decay":
        weights = decay_window(n_samples)
    else:
        try:
            weights = scipy.signal.get_window(window, n_samples, fftbins=False)
        except ValueError as exc:
            raise InputError(f"unknown window {window!r}: {exc}", field="window") from None
    n_fft = 1 << max(0, math.ceil(math.log2(n_samples * int(zero_padding))))
    transform = np.fft.rfft(samples * weights, n=n_fft, axis=1) / rate
    magnitude = np.abs(transform)
    frequency = np.fft.rfftfreq(n_fft, d=1.0 / rate)
    upper = rate / 2 if fmax_hz is None else fmax_hz
    band = (frequency >= fmin_hz) & (frequency <= upper)
    if not band.any():
        raise InputError(f"band {fmin_hz:g}–{upper:g} Hz holds no FFT bin", field="fmax_hz")
    power = magnitude**2
    peak = power[:, band].max(axis=1, keepdims=True)
    combined = np.sum(power / np.where(peak > 0, peak, 1.0), axis=0)
    return Spectrum(
        frequency_hz=frequency,
        magnitude=magnitude,
        combined_power=combined,
        window=window,
        n_fft=n_fft,
    )


def fft_peak_frequencies(
    data: ArrayLike,
    sample_rate_hz: float,
    *,
    fmin_hz: float = 0.3,
    fmax_hz: float | None = None,
    window: str = "decay",
    zero_padding: int = 4,
    interpolation: PeakInterpolation = "gaussian",
    min_relative_power: float = 0.01,
    max_peaks: int | None = None,
) -> SpectrumPeaks:
    """Pick the damped natural frequencies as peaks of the combined FFT spectrum.

    Parameters
    ----------
    data : array_like
        Free-decay samples ``(n_channels, n_samples)``, e.g. accelerations in m/s².
    sample_rate_hz : float
        Sampling rate in Hz.
    fmin_hz, fmax_hz : float
        Search band in Hz (default 0.3 Hz to the Nyquist frequency).
    window : str
        Window, see :func:`amplitude_spectrum`.
    zero_padding : int
        Zero-padding factor, default 4.
    interpolation : {"gaussian", "quadratic", "none"}
        Between-bin interpolation of the peak: parabola through three bins of the log
        power (exact for a Gaussian-shaped peak) or of the power, or the bin itself.
    min_relative_power : float
        Peaks lower than this fraction of the in-band maximum of the combined power, or
        less prominent than it, are ignored (default 0.01, i.e. −20 dB).
    max_peaks : int, optional
        Keep at most this many peaks (the highest).

    Returns
    -------
    SpectrumPeaks
        Peak frequencies (Hz), relative powers, half-power damping ratios, the spectrum
        and the settings used.
    """
    rate = _positive(sample_rate_hz, "sample_rate_hz")
    upper = rate / 2 if fmax_hz is None else float(fmax_hz)
    if not 0 <= fmin_hz < upper <= rate / 2:
        raise InputError(
            f"need 0 ≤ fmin_hz < fmax_hz ≤ Nyquist ({rate / 2:g} Hz), got {fmin_hz:g}–{upper:g} Hz",
            field="fmax_hz",
        )
    if interpolation not in ("gaussian", "quadratic", "none"):
        raise InputError(
            f"must be 'gaussian', 'quadratic' or 'none', got {interpolation!r}",
            field="interpolation",
        )
    spectrum = amplitude_spectrum(
        data, rate, window=window, zero_padding=zero_padding, fmin_hz=fmin_hz, fmax_hz=upper
    )
    freq = spectrum.frequency_hz
    power = spectrum.combined_power
    band = np.flatnonzero((freq >= fmin_hz) & (freq <= upper))
    reference = float(power[band].max())
    candidates, _ = scipy.signal.find_peaks(
        power, height=min_relative_power * reference, prominence=min_relative_power * reference
    )
    candidates = candidates[(candidates >= band[0]) & (candidates <= band[-1])]
    if max_peaks is not None and candidates.size > max_peaks:
        keep = np.argsort(power[candidates])[::-1][:max_peaks]
        candidates = np.sort(candidates[keep])
    df = spectrum.resolution_hz
    offsets = np.array([_interpolate(power, k, interpolation) for k in candidates])
    frequency = (candidates + offsets) * df if candidates.size else np.zeros(0)
    damping = np.array(
        [_half_power_damping(freq, power, k, f) for k, f in zip(candidates, frequency, strict=True)]
    )
    return SpectrumPeaks(
        frequency_hz=np.asarray(frequency, dtype=float),
        bin_index=candidates.astype(int),
        relative_power=power[candidates] / reference,
        half_power_damping_ratio=np.asarray(damping, dtype=float).reshape(-1),
        spectrum=spectrum,
        settings={
            "fmin_hz": float(fmin_hz),
            "fmax_hz": upper,
            "window": window,
            "zero_padding": int(zero_padding),
            "interpolation": interpolation,
            "min_relative_power": float(min_relative_power),
            "resolution_hz": df,
        },
    )


def _interpolate(power: np.ndarray, index: int, method: str) -> float:
    """Offset in bins (−½…½) of the true peak from bin ``index``."""
    if method == "none" or index == 0 or index == power.size - 1:
        return 0.0
    left, centre, right = power[index - 1], power[index], power[index + 1]
    if method == "gaussian":
        if min(left, centre, right) <= 0:
            return 0.0
        left, centre, right = np.log(left), np.log(centre), np.log(right)
    denominator = left - 2 * centre + right
    if denominator >= 0:
        return 0.0
    return float(np.clip(0.5 * (left - right) / denominator, -0.5, 0.5))


def _half_power_damping(freq: np.ndarray, power: np.ndarray, index: int, peak_hz: float) -> float:
    """Half-power bandwidth damping ratio around the peak at bin ``index``."""
    half = 0.5 * power[index]
    left = index
    while left > 0 and power[left] > half:
        if power[left - 1] > power[left]:
            return math.nan  # a higher neighbour before the half-power point
        left -= 1
    right = index
    while right < power.size - 1 and power[right] > half:
        if power[right + 1] > power[right]:
            return math.nan
        right += 1
    if power[left] > half or power[right] > half or peak_hz <= 0:
        return math.nan
    f1 = np.interp(half, [power[left], power[left + 1]], [freq[left], freq[left + 1]])
    f2 = np.interp(half, [power[right], power[right - 1]], [freq[right], freq[right - 1]])
    return float((f2 - f1) / (2 * peak_hz))


def _as_channels(data: ArrayLike) -> np.ndarray:
    return as_channels(data, min_samples=8)


_positive = positive
