"""Frequency-domain decomposition (FDD) and enhanced FDD (EFDD).

FDD takes the singular value decomposition ``G(f) = U(f) S(f) U(f)ᴴ`` of the full Welch
spectral matrix at every line; near a mode the first singular vector approximates its shape.
Peaks are picked automatically: local maxima of the first singular value that stand out by
``min_prominence_db``, and local maxima of the second singular value whose vector is not the
first one's (close modes with orthogonal shapes show up there).

EFDD isolates the single-degree-of-freedom "bell" around each peak — the singular values,
of either of the first two, whose vectors have ``MAC ≥ bell_mac`` with the peak vector — and
transforms it back to a correlation function. The damped frequency follows from a linear fit
of its zero-crossing times, the damping from the logarithmic decrement of its extrema
between 90 % and 10 % of the initial value: ``ζ = δ / sqrt(4π² + δ²)``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import signal as sp_signal

from railmodal.errors import InputError
from railmodal.modal import Mode, mac_matrix
from railmodal.oma.shapes import normalize_shape, shape_indicators
from railmodal.signal.spectra import CrossSpectra


def singular_value_spectra(spectra: CrossSpectra) -> tuple[np.ndarray, np.ndarray]:
    """Singular values ``(n_lines, n_ch)`` and vectors ``(n_lines, n_ch, n_ch)`` per line."""
    if spectra.n_references != spectra.n_channels:
        raise InputError("FDD needs the full spectral matrix (all channels as references)",
                         field="spectra")
    u, s, _ = np.linalg.svd(spectra.values, hermitian=True)
    return s, u


def fdd_peaks(
    spectra: CrossSpectra,
    fmin_hz: float,
    fmax_hz: float,
    min_prominence_db: float = 6.0,
    second_mac_max: float = 0.5,
) -> list[tuple[int, int]]:
    """Automatic FDD peak picking.

    Returns
    -------
    list of (line, singular_index)
        Line index and singular value index (0 or 1) of each peak, sorted by frequency.
    """
    s, u = singular_value_spectra(spectra)
    f = spectra.frequencies_hz
    band = np.flatnonzero((f >= fmin_hz) & (f <= fmax_hz))
    picked: list[tuple[int, int]] = []
    for k in range(min(2, s.shape[1])):
        level = 10 * np.log10(np.maximum(s[band, k], 1e-300))
        lines, _ = sp_signal.find_peaks(level, prominence=min_prominence_db)
        for line in band[lines]:
            if k == 1:
                first = [p for p, kk in picked if kk == 0]
                if not first:
                    continue
                nearest = min(first, key=lambda p: abs(p - line))
                mac = mac_matrix(u[line, :, 1], u[nearest, :, 0])[0, 0]
                if mac > second_mac_max or abs(f[nearest] - f[line]) > 0.05 * f[line]:
                    continue
                if s[line, 1] < 0.05 * s[line, 0]:
                    continue
            picked.append((int(line), k))
    return sorted(picked)


def _sdof_parameters(bell: np.ndarray, n_fft: int, sample_rate_hz: float) -> tuple[float, float]:
    corr = np.fft.irfft(bell, n=n_fft)
    corr = corr[: n_fft // 2] / corr[0]
    crossings = np.flatnonzero(np.diff(np.signbit(corr)))
    peaks, _ = sp_signal.find_peaks(np.abs(corr))
    amplitude = np.abs(corr[peaks])
    use = peaks[(amplitude <= 0.9) & (amplitude >= 0.1)]
    if crossings.size < 4 or use.size < 3:
        raise InputError("EFDD bell too short to estimate the decay", field="efdd")
    # linear interpolation of the crossing times (samples)
    c0 = crossings[: max(4, min(crossings.size, 2 * use.size + 4))]
    times = c0 + corr[c0] / (corr[c0] - corr[c0 + 1])
    slope = np.polyfit(np.arange(times.size), times, 1)[0]  # samples per half period
    fd = sample_rate_hz / (2 * slope)
    # log decrement per half period from the extrema
    idx = np.arange(use.size)
    logs = np.log(np.abs(corr[use]))
    half_periods = np.round((use - use[0]) / slope).astype(float)
    fit = np.polyfit(half_periods if np.ptp(half_periods) > 0 else idx, logs, 1)[0]
    delta = -2 * fit  # per full period
    zeta = delta / np.sqrt(4 * np.pi**2 + delta**2)
    fn = fd / np.sqrt(max(1e-12, 1 - zeta**2))
    return float(fn), float(zeta)


def efdd_modes(
    spectra: CrossSpectra,
    fmin_hz: float,
    fmax_hz: float,
    frequencies_hz: Sequence[float] | None = None,
    bell_mac: float = 0.8,
) -> list[Mode]:
    """Modes by EFDD at automatically picked (or given) peaks.

    Parameters
    ----------
    spectra : CrossSpectra
        Full Welch spectral matrix.
    fmin_hz, fmax_hz : float
        Band in Hz.
    frequencies_hz : sequence of float, optional
        Approximate frequencies (Hz) to use instead of automatic peak picking.
    bell_mac : float
        MAC threshold defining the SDOF bell.

    Returns
    -------
    list of Mode
        Sorted by frequency; ``extra`` holds ``mpc``, ``mpd``, ``complexity`` and
        ``fdd_peak_hz``.
    """
    s, u = singular_value_spectra(spectra)
    f = spectra.frequencies_hz
    if frequencies_hz:
        peaks = []
        for target in frequencies_hz:
            window = np.flatnonzero(np.abs(f - target) <= max(0.02 * target, 2 * (f[1] - f[0])))
            if window.size == 0:
                raise InputError(f"{target:g} Hz is outside the spectrum", field="frequencies_hz")
            peaks.append((int(window[np.argmax(s[window, 0])]), 0))
    else:
        peaks = fdd_peaks(spectra, fmin_hz, fmax_hz)
    n_fft = 2 * (f.size - 1) if f[-1] >= 0.49 * spectra.sample_rate_hz else None
    if n_fft is None:
        n_fft = int(round(spectra.sample_rate_hz / (f[1] - f[0])))
    modes = []
    for line, k in peaks:
        ref = u[line, :, k]
        macs = np.stack([mac_matrix(u[:, :, j].T, ref)[:, 0] for j in range(2)], axis=1)
        best = np.argmax(macs, axis=1)
        good = macs[np.arange(f.size), best] >= bell_mac
        # keep the contiguous run of good lines around the peak
        lo = line
        while lo > 0 and good[lo - 1]:
            lo -= 1
        hi = line
        while hi < f.size - 1 and good[hi + 1]:
            hi += 1
        bell = np.zeros(n_fft // 2 + 1)
        rows = np.arange(lo, hi + 1)
        bell[rows] = s[rows, best[rows]]
        try:
            fn, zeta = _sdof_parameters(bell, n_fft, spectra.sample_rate_hz)
        except InputError:
            fn, zeta = float(f[line]), float("nan")
        if not np.isfinite(zeta):
            continue
        shape = normalize_shape(ref)
        extra = {**shape_indicators(shape), "fdd_peak_hz": float(f[line])}
        modes.append(Mode(fn, zeta, shape, extra=extra))
    modes.sort(key=lambda mode: mode.frequency_hz)
    return modes
