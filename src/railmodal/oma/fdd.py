"""Frequency-domain decomposition (FDD) and enhanced FDD (EFDD).

FDD takes the singular value decomposition ``G(f) = U(f) S(f) U(f)ᴴ`` of the full Welch
spectral matrix at every line; near a mode the first singular vector approximates its shape.

Peaks (:func:`fdd_peaks`) are the local maxima of the first singular value ``s₁`` in the band
that stand out by ``min_prominence_db``. Each peak owns a single-degree-of-freedom *bell*
(:func:`sdof_bell`): the contiguous run of lines around it where the first or second singular
vector has ``MAC ≥ bell_mac`` (0.8, as in Brincker's EFDD) with the peak's vector, taking at
each line the singular value whose vector matches best, limited to ±4 half-power widths.
Peaks are taken strongest first; a weaker ``s₁`` peak that lies inside an accepted bell with
``MAC ≥ bell_mac`` is the same mode and dropped. Close modes: a peak of the second singular
value ``s₂`` inside the bell of an ``s₁`` peak, whose vector has ``MAC < second_mac_max``
(0.5) with that peak's vector and ``s₂ ≥ 5 %`` of ``s₁`` there, becomes its own mode.

The bell, zero elsewhere, is transformed back to a correlation function (inverse FFT on the
Welch grid, zero-padded to ≥ 16 samples per period, :func:`sdof_from_bell`). The Welch
estimate's correlation is the true one times the normalised autocorrelation ``r_w`` of the
Hann window (:func:`hann_lag_window`); it is divided out, which removes the window's damping
bias. Only lags up to a quarter of the segment are used (beyond, the sampled spectrum's
correlation is aliased: ``R(τ) + R(T − τ)``). Within the normalised envelope from 0.9 down to
0.1 (or to the quarter segment), the damped frequency ``f_d`` follows from a linear fit of
the zero-crossing times and the decay rate ``σ`` from a linear fit of the logarithm of the
extrema of ``|R(τ)|`` against their times (logarithmic decrement ``δ = σ / f_d``), both fits
weighted by the envelope (the correlation's estimation noise is about equal at all lags, so
late crossings and extrema, near the noise, are the least certain); then
``ω_n = sqrt(ω_d² + σ²)`` and ``ζ = σ / ω_n`` (equivalently ``ζ = δ / sqrt(4π² + δ²)``).
Cutting the bell out of the spectrum biases this damping (+5.5 … +6 % on an exact bell of
±4 half-power widths): the estimate is repeated on the SDOF model of the estimate on the
same lines (the expected Hann-Welch spectrum) and the model's damping error subtracted.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from railmodal.errors import InputError
from railmodal.modal import Mode, mac_matrix
from railmodal.oma.shapes import normalize_shape, shape_indicators

if TYPE_CHECKING:  # spectra imports scipy.signal; only the type is needed here
    from railmodal.signal.spectra import CrossSpectra

BELL_MAC = 0.8
"""Default MAC threshold of the SDOF bell (Brincker, Ventura & Andersen 2001)."""

ENVELOPE_RANGE = (0.9, 0.1)
"""Part of the normalised correlation envelope used for frequency and damping."""


@dataclass(frozen=True)
class Bell:
    """One SDOF bell of the singular value spectra.

    Attributes
    ----------
    peak_line : int
        Line index of the peak.
    singular_index : int
        0 for a peak of ``s₁``, 1 for a close mode found on ``s₂``.
    lo, hi : int
        First and last line (inclusive) of the bell.
    power : numpy.ndarray
        Singular value at each line ``lo … hi`` (units²·s), the one whose vector matches best.
    """

    peak_line: int
    singular_index: int
    lo: int
    hi: int
    power: np.ndarray


def singular_value_spectra(spectra: CrossSpectra) -> tuple[np.ndarray, np.ndarray]:
    """Return the singular values and vectors of the spectral matrix at every line.

    Parameters
    ----------
    spectra : CrossSpectra
        Full spectral matrix (every channel a reference), ``(n_lines, n_ch, n_ch)`` in
        units²/Hz (e.g. (m/s²)²/Hz).

    Returns
    -------
    s : numpy.ndarray
        Singular values ``(n_lines, n_ch)`` in the units of ``spectra``, descending at each
        line.
    u : numpy.ndarray
        Singular vectors (unit norm, complex) ``(n_lines, n_ch, n_ch)``; ``u[f, :, k]``
        belongs to ``s[f, k]``.

    Raises
    ------
    InputError
        If ``spectra`` is not the full spectral matrix.
    """
    if spectra.n_references != spectra.n_channels:
        raise InputError(
            "FDD needs the full spectral matrix (all channels as references)", field="spectra"
        )
    u, s, _ = np.linalg.svd(spectra.values, hermitian=True)
    return s, u


def sdof_bell(s: np.ndarray, u: np.ndarray, line: int, k: int, bell_mac: float = BELL_MAC) -> Bell:
    """The SDOF bell around ``line`` of singular value ``k`` (see the module docstring).

    Parameters
    ----------
    s, u : numpy.ndarray
        Singular values ``(n_lines, n_ch)`` and vectors ``(n_lines, n_ch, n_ch)``.
    line, k : int
        Peak line and singular value index (0 or 1).
    bell_mac : float
        MAC threshold (dimensionless) of the bell.

    Returns
    -------
    Bell
        The lines around ``line`` whose singular vector has MAC ≥ ``bell_mac`` with the
        peak's, and the singular values there.
    """
    n_lines = s.shape[0]
    ref = u[line, :, k]
    n_vec = min(2, s.shape[1])
    macs = np.stack([mac_matrix(u[:, :, j].T, ref)[:, 0] for j in range(n_vec)], axis=1)
    best = np.argmax(macs, axis=1)
    good = macs[np.arange(n_lines), best] >= bell_mac
    half = s[line, k] / 2
    left = line
    while left > 0 and s[left - 1, k] > half:
        left -= 1
    right = line
    while right < n_lines - 1 and s[right + 1, k] > half:
        right += 1
    reach = 4 * max(2, (right - left) // 2 + 1)
    lo = line
    while lo > max(0, line - reach) and good[lo - 1]:
        lo -= 1
    hi = line
    while hi < min(n_lines - 1, line + reach) and good[hi + 1]:
        hi += 1
    rows = np.arange(lo, hi + 1)
    return Bell(line, k, lo, hi, s[rows, best[rows]])


def hann_lag_window(x: np.ndarray) -> np.ndarray:
    """Return the normalised autocorrelation ``r_w`` of a periodic Hann window.

    Closed form ``r_w = (1 − x)(2 + cos 2πx) / 3 + sin(2πx) / (2π)``, ``r_w(0) = 1``. The
    inverse transform of a Welch spectrum (Hann segments of ``N`` samples) is the true
    correlation multiplied by ``r_w``.

    Parameters
    ----------
    x : numpy.ndarray
        Lag fractions ``x = τ / N`` (lag over segment length, dimensionless, 0 ≤ x ≤ 1).

    Returns
    -------
    numpy.ndarray
        ``r_w(x)`` (dimensionless), the shape of ``x``.
    """
    x = np.asarray(x, dtype=float)
    return (1 - x) * (2 + np.cos(2 * np.pi * x)) / 3 + np.sin(2 * np.pi * x) / (2 * np.pi)


def _extrema(x: np.ndarray) -> np.ndarray:
    a = np.abs(x)
    inner = np.flatnonzero((a[1:-1] >= a[:-2]) & (a[1:-1] > a[2:])) + 1
    return inner


def sdof_from_bell(
    bell_power: np.ndarray,
    lo: int,
    df_hz: float,
    sample_rate_hz: float,
    segment_length: int | None = None,
    envelope_range: tuple[float, float] = ENVELOPE_RANGE,
    correct_truncation: bool = True,
) -> tuple[float, float]:
    """Natural frequency (Hz) and damping ratio of one SDOF bell, from its correlation.

    Parameters
    ----------
    bell_power : numpy.ndarray
        Spectrum (units²·s) on the lines ``lo … lo + len − 1`` of a grid of spacing ``df_hz``
        starting at 0 Hz; zero elsewhere.
    lo : int
        Line index of the first entry.
    df_hz : float
        Line spacing in Hz.
    sample_rate_hz : float
        Sampling rate (Hz) of the record the spectrum came from.
    segment_length : int, optional
        Samples per Hann segment of the Welch estimate: its lag window
        (:func:`hann_lag_window`) is divided out. ``None`` for an exact spectrum.
    envelope_range : (float, float)
        Normalised envelope levels (start, stop; dimensionless, fractions of the lag-0 value)
        between which extrema and zero crossings are used; default 0.9 … 0.1.
    correct_truncation : bool
        Remove the damping bias of cutting the bell out of the spectrum: the same estimate
        is made on the SDOF spectrum with the estimated ``f_n``, ``ζ`` on the same lines
        (exact, or the expected Hann-Welch estimate when ``segment_length`` is given), and
        its deviation from ``ζ`` is subtracted (one step of a parametric bias correction;
        ``f_n`` is not corrected).

    Returns
    -------
    (float, float)
        Natural frequency ``f_n`` in Hz and damping ratio ``ζ``.

    Raises
    ------
    InputError
        When fewer than three extrema or four zero crossings fall in the envelope range.
    """
    fn, zeta = _sdof_estimate(bell_power, lo, df_hz, sample_rate_hz, segment_length, envelope_range)
    if not correct_truncation or not 0 < zeta < 1:  # no SDOF model for a growing response
        return fn, zeta
    # the exact SDOF (displacement) spectrum of the estimate on the bell's lines: what the
    # cut and the fit do to its damping is the estimator's bias at this bell, subtracted
    # once. The frequency is left alone: its bias on an exact ±4 half-power-width bell is
    # ≤ 0.015 %, and on a bell that is not an exact SDOF (cut off-centre, a sloping
    # background) the model's frequency shift is mismatch, not bias
    model = _sdof_model_spectrum(
        fn, zeta, lo, np.size(bell_power), df_hz, sample_rate_hz, segment_length
    )
    try:
        _, zm = _sdof_estimate(model, lo, df_hz, sample_rate_hz, segment_length, envelope_range)
    except InputError:
        return fn, zeta
    return fn, 2 * zeta - zm


def _sdof_model_spectrum(
    fn: float,
    zeta: float,
    lo: int,
    n: int,
    df_hz: float,
    sample_rate_hz: float,
    segment_length: int | None,
) -> np.ndarray:
    """Expected spectrum of an SDOF (displacement, unit scale) on lines ``lo … lo + n − 1``.

    Without ``segment_length`` the exact continuous spectrum at the lines; with it the
    expectation of the Hann-Welch estimate: ``Σ_|k|<N R(k/fs) r_w(k/N) e^{−2πi f k / fs}``
    with ``R(τ) = e^{−σ|τ|} (cos ω_d τ + σ/ω_d sin ω_d|τ|)``.
    """
    f = df_hz * np.arange(lo, lo + n)
    wn = 2 * np.pi * fn
    if segment_length is None:
        w = 2 * np.pi * f
        return 1.0 / ((wn**2 - w**2) ** 2 + (2 * zeta * wn * w) ** 2)
    sigma = zeta * wn
    wd = wn * np.sqrt(max(1 - zeta**2, 1e-12))
    k = np.arange(segment_length)
    tau = k / sample_rate_hz
    r = np.exp(-sigma * tau) * (np.cos(wd * tau) + sigma / wd * np.sin(wd * tau))
    r = r * hann_lag_window(k / segment_length)
    r[1:] *= 2
    return np.cos(2 * np.pi * np.outer(f, tau)) @ r


def _sdof_estimate(
    bell_power: np.ndarray,
    lo: int,
    df_hz: float,
    sample_rate_hz: float,
    segment_length: int | None,
    envelope_range: tuple[float, float],
) -> tuple[float, float]:
    """The estimate of :func:`sdof_from_bell` without the truncation correction."""
    # the correlation at lags k / (Δf n_fft); n_fft ≥ 16 samples per period of the bell's
    # highest line (zero padding = band-limited interpolation, for the zero crossings)
    n_fft = 2 * max(round(sample_rate_hz / (2 * df_hz)), 8 * (lo + bell_power.size))
    full = np.zeros(n_fft // 2 + 1)
    full[lo : lo + bell_power.size] = bell_power
    # lags up to a quarter of the period 1 / Δf: beyond, the sampled spectrum's correlation
    # is aliased (R(τ) + R(1/Δf − τ); with a Hann lag window the alias stays below ~1 %)
    corr = np.fft.irfft(full, n=n_fft)[: n_fft // 4 + 1]
    dt = 1.0 / (df_hz * n_fft)
    if segment_length is not None:
        lag_s = np.arange(corr.size) * dt
        corr = corr / hann_lag_window(lag_s * sample_rate_hz / segment_length)
    if corr[0] <= 0:
        raise InputError("EFDD bell has no power", field="efdd")
    corr = corr / corr[0]
    start, stop = envelope_range
    ext = _extrema(corr)
    amp = np.abs(corr[ext])
    below = np.flatnonzero(amp < stop)
    end = below[0] if below.size else ext.size  # first extremum under the stop level
    first = np.flatnonzero(amp[:end] <= start)
    if first.size == 0:
        raise InputError("EFDD correlation does not decay within the record", field="efdd")
    use = ext[first[0] : end]
    if use.size < 3:
        raise InputError("EFDD bell too short to estimate the decay", field="efdd")
    # zero crossings between the first and last extremum used, linearly interpolated
    sign = np.signbit(corr)
    cross = np.flatnonzero(sign[:-1] != sign[1:])
    cross = cross[(cross >= use[0]) & (cross < use[-1])]
    if cross.size < 2:
        raise InputError("EFDD bell too short to estimate the frequency", field="efdd")
    t_cross = (cross + corr[cross] / (corr[cross] - corr[cross + 1])) * dt
    # weighted least squares: the estimation noise of the correlation function is about the
    # same at every lag past the first periods, so a crossing's time jitter is that noise
    # over the slope there (∝ envelope · ω) and the error of ln|R| at an extremum is the
    # noise over the extremum; both fits weight by the envelope (``w = 1 / σ``)
    env_cross = np.interp(cross, use, np.abs(corr[use]))
    half_period = np.polyfit(np.arange(t_cross.size), t_cross, 1, w=env_cross)[0]
    omega_d = np.pi / half_period
    # extrema times refined by a parabola through |R|; decay rate from log of the extrema
    a = np.abs(corr)
    y0, y1, y2 = a[use - 1], a[use], a[use + 1]
    denom = y0 - 2 * y1 + y2
    shift = np.where(denom != 0, 0.5 * (y0 - y2) / np.where(denom != 0, denom, 1.0), 0.0)
    peak_val = y1 - 0.25 * (y0 - y2) * shift
    t_ext = (use + shift) * dt
    sigma = -np.polyfit(t_ext, np.log(peak_val), 1, w=peak_val)[0]
    omega_n = float(np.hypot(omega_d, sigma))
    return omega_n / (2 * np.pi), float(sigma / omega_n)


def fdd_peaks(
    spectra: CrossSpectra,
    fmin_hz: float,
    fmax_hz: float,
    min_prominence_db: float = 6.0,
    second_mac_max: float = 0.5,
    bell_mac: float = BELL_MAC,
) -> list[tuple[int, int]]:
    """Automatic FDD peak picking with MAC bells (see the module docstring).

    Parameters
    ----------
    spectra : CrossSpectra
        Full Welch spectral matrix.
    fmin_hz, fmax_hz : float
        Band in Hz.
    min_prominence_db : float
        Prominence (dB) a peak of ``s₁`` or ``s₂`` needs.
    second_mac_max : float
        A peak of ``s₂`` is a close mode when its vector's MAC with the ``s₁`` peak whose
        bell contains it is below this.
    bell_mac : float
        MAC threshold of the bells.

    Returns
    -------
    list of (line, singular_index)
        Line index and singular value index (0 or 1) of each peak, sorted by frequency.
    """
    return [
        (b.peak_line, b.singular_index)
        for b in _peaks_and_bells(
            spectra, fmin_hz, fmax_hz, min_prominence_db, second_mac_max, bell_mac
        )
    ]


def _peaks_and_bells(
    spectra: CrossSpectra,
    fmin_hz: float,
    fmax_hz: float,
    min_prominence_db: float,
    second_mac_max: float,
    bell_mac: float,
) -> list[Bell]:
    """Return the SDOF bells of the ``s₁`` peaks, weak close ``s₁`` peaks and ``s₂`` peaks."""
    from scipy.signal import find_peaks  # lazy: keeps the import of this module light

    s, u = singular_value_spectra(spectra)
    f = spectra.frequencies_hz
    band = np.flatnonzero((f >= fmin_hz) & (f <= fmax_hz))
    if band.size < 3:
        return []
    level = 10 * np.log10(np.maximum(s[band, 0], 1e-300))
    lines = band[find_peaks(level, prominence=min_prominence_db)[0]]
    bells: list[Bell] = []
    for line in sorted(lines, key=lambda i: -s[i, 0]):
        same = [
            b
            for b in bells
            if b.lo <= line <= b.hi
            and mac_matrix(u[line, :, 0], u[b.peak_line, :, b.singular_index])[0, 0] >= bell_mac
        ]
        if not same:
            bells.append(sdof_bell(s, u, int(line), 0, bell_mac))
    # weaker s₁ peaks (half the prominence) next to a stronger mode: their own mode when they
    # lie in its bell with a clearly different vector (a close pair whose dip is shallow)
    weak = band[find_peaks(level, prominence=min_prominence_db / 2)[0]]
    for line in sorted(set(weak.tolist()) - set(lines.tolist()), key=lambda i: -s[i, 0]):
        host = [b for b in bells if b.singular_index == 0 and b.lo <= line <= b.hi]
        if host and all(
            mac_matrix(u[line, :, 0], u[b.peak_line, :, 0])[0, 0] < second_mac_max for b in host
        ):
            bells.append(sdof_bell(s, u, int(line), 0, bell_mac))
    if s.shape[1] > 1:
        level2 = 10 * np.log10(np.maximum(s[band, 1], 1e-300))
        for line in band[find_peaks(level2, prominence=min_prominence_db)[0]]:
            host = [b for b in bells if b.singular_index == 0 and b.lo <= line <= b.hi]
            if not host or s[line, 1] < 0.05 * s[line, 0]:
                continue
            b = max(host, key=lambda b: s[b.peak_line, 0])
            if mac_matrix(u[line, :, 1], u[b.peak_line, :, 0])[0, 0] < second_mac_max:
                bells.append(sdof_bell(s, u, int(line), 1, bell_mac))
    return sorted(bells, key=lambda b: (b.peak_line, b.singular_index))


def efdd_modes(
    spectra: CrossSpectra,
    fmin_hz: float,
    fmax_hz: float,
    frequencies_hz: Sequence[float] | None = None,
    bell_mac: float = BELL_MAC,
    segment_length: int | None = None,
) -> list[Mode]:
    """Identify modes by EFDD at automatically picked (or given) peaks.

    Parameters
    ----------
    spectra : CrossSpectra
        Full Welch spectral matrix (Hann window).
    fmin_hz, fmax_hz : float
        Band in Hz.
    frequencies_hz : sequence of float, optional
        Approximate frequencies (Hz) to use instead of automatic peak picking.
    bell_mac : float
        MAC threshold (dimensionless) defining the SDOF bell.
    segment_length : int, optional
        Welch segment length in samples (default ``round(fs / Δf)``); its Hann lag window is
        divided out of the bells' correlation functions.

    Returns
    -------
    list of Mode
        Sorted by frequency; ``extra`` holds ``mpc``, ``mpd``, ``complexity``,
        ``fdd_peak_hz``, ``fdd_singular_index`` (0 or 1) and ``fdd_bell_hz`` (low, high).
    """
    f = spectra.frequencies_hz
    if f.size < 3:
        return []
    df = float(f[1] - f[0])
    fs = spectra.sample_rate_hz
    if frequencies_hz:
        s, u = singular_value_spectra(spectra)
        bells = []
        for target in frequencies_hz:
            window = np.flatnonzero(np.abs(f - target) <= max(0.02 * target, 2 * df))
            if window.size == 0:
                raise InputError(f"{target:g} Hz is outside the spectrum", field="frequencies_hz")
            bells.append(sdof_bell(s, u, int(window[np.argmax(s[window, 0])]), 0, bell_mac))
    else:
        s, u = singular_value_spectra(spectra)
        bells = _peaks_and_bells(spectra, fmin_hz, fmax_hz, 6.0, 0.5, bell_mac)
    n_seg = segment_length or round(fs / df)
    first_line = round(f[0] / df)
    modes = []
    for b in bells:
        try:
            fn, zeta = sdof_from_bell(b.power, first_line + b.lo, df, fs, n_seg)
        except InputError:
            continue
        if not (np.isfinite(zeta) and zeta > 0 and f[b.lo] <= fn <= f[b.hi] + df):
            continue
        shape = normalize_shape(u[b.peak_line, :, b.singular_index])
        extra = {
            **shape_indicators(shape),
            "fdd_peak_hz": float(f[b.peak_line]),
            "fdd_singular_index": b.singular_index,
            "fdd_bell_hz": (float(f[b.lo]), float(f[b.hi])),
        }
        modes.append(Mode(fn, zeta, shape, extra=extra))
    modes.sort(key=lambda mode: mode.frequency_hz)
    return modes
