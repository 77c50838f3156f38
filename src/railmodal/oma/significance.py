"""Is an identified mode a mode? Significance against the noise floor, and the harmonic test.

Two independent checks run on every automatically selected mode, after the method has done
its work; neither depends on how the mode was found.

**Noise floor.** In the Welch spectral matrix ``G(f)`` of ``n`` channels averaged over ``K``
segments, uncorrelated sensor noise (and a record of pure noise) gives singular values that
scatter like the eigenvalues of a complex Wishart matrix: their ratio stays below the
Marchenko–Pastur edge ratio ``((1 + √(n/K)) / (1 − √(n/K)))²``. A mode makes the first
singular value stand out of the last. The *significance* of a mode at ``f`` is

    S = 10 log10( max_{|f' − f| ≤ w} σ₁(f') / median_{|f' − f| ≤ w} σ_n(f') )   [dB]

(``w`` = two half-power half-widths, at least two lines), and a mode is kept when ``S``
exceeds the edge ratio of a pure-noise record by ``margin_db`` (default 6 dB). With one
channel the floor is the median of ``σ₁`` over ``±20 %`` of ``f`` instead. A white-noise or
constant record therefore gives no mode, whatever the method proposed.

**Harmonic.** A deterministic sinusoid — a wheel-polygon line, mains hum, even one whose
frequency drifts — has a narrow-band response of nearly constant envelope, whereas the
response of a mode to random excitation is Gaussian with a Rayleigh envelope. The signal
projected on the mode's shape and band-passed to ``f (1 ± 3ζ)`` (at least ±1.5 % of ``f``,
ideal FFT band-pass) has a kurtosis near 3 for a mode and near 1.5 for a
sine (Brincker, Andersen & Møller 2000); candidates with kurtosis below
``harmonic_max_kurtosis`` (2.2) are flagged as harmonics and not reported as modes.

**Drifting line.** A line whose frequency moves with speed spends only part of the record
in any narrow band, so its kurtosis is *high*; it is caught by its drift instead. The record
(projected as above) is cut into ``n_windows`` (16) consecutive windows; in each, the peak
of the projected power spectrum within ``f ± w`` (``w = max(3 ζ f, 0.02 f, 3 lines)``) is
located. A mode's peak wanders at random; a drifting line's peak moves steadily while the
line is in the band. Over the windows whose peak power is at least twice the median (the
line present; when fewer than four are, the windows above half the median), the candidate
is flagged when the peak frequencies correlate with time (``|r| ≥ 0.9``; for 8 windows of
pure chance ``P(|r| ≥ 0.9) ≈ 0.2 %``) and drift by more than ``w / 2`` over the record.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railmodal.signal.spectra import CrossSpectra

MIN_KURTOSIS_SAMPLES = 200.0
"""Fewest independent samples ``2 · bandwidth · duration`` of the band-passed response for
the kurtosis test: the kurtosis of ``N`` Gaussian samples scatters by ``√(24 / N)``, so the
limit 2.2 is then ≥ 2.3 standard deviations below 3 (and a sine's 1.5 is far below it)."""


@dataclass(frozen=True)
class SignificanceSettings:
    """Thresholds of :func:`mode_significance` and :func:`harmonic_kurtosis`.

    Parameters
    ----------
    margin_db : float
        Required excess (dB) of the significance over the pure-noise edge ratio.
    harmonic_max_kurtosis : float
        Kurtosis (Pearson, dimensionless, Gaussian = 3) of the band-passed modal response
        below which a candidate is a harmonic.
    n_windows : int
        Consecutive windows of the drift test.
    drift_min_correlation : float
        Correlation coefficient (dimensionless, 0–1) of peak frequency with time above which
        a candidate drifts.
    """

    margin_db: float = 6.0
    harmonic_max_kurtosis: float = 2.2
    n_windows: int = 16
    drift_min_correlation: float = 0.9


def noise_edge_db(n_channels: int, n_averages: float) -> float:
    """Return the largest-to-smallest eigenvalue ratio of a pure-noise spectral matrix.

    Marchenko–Pastur edge ratio ``((1 + √c) / (1 − √c))²`` with ``c = n / K``; for
    ``c ≥ 1`` (fewer averages than channels) the smallest eigenvalue is 0 and the ratio is
    unbounded (returned as ``inf``).

    Parameters
    ----------
    n_channels : int
        Channels ``n`` of the spectral matrix.
    n_averages : float
        Effective number of independent averages ``K`` of the Welch estimate.

    Returns
    -------
    float
        The edge ratio in dB (``10 log10``); 0 for a single channel, ``inf`` when
        ``c ≥ 1``.
    """
    c = n_channels / max(n_averages, 1e-12)
    if n_channels <= 1:
        return 0.0
    if c >= 1:
        return float("inf")
    root = np.sqrt(c)
    return float(20 * np.log10((1 + root) / (1 - root)))


def mode_significance(
    spectra: CrossSpectra,
    frequencies_hz: np.ndarray,
    damping_ratios: np.ndarray,
) -> np.ndarray:
    """Significance (dB) of each mode against the noise floor of a Welch spectral matrix.

    Parameters
    ----------
    spectra : CrossSpectra
        Full Welch spectral matrix (all channels as references).
    frequencies_hz : numpy.ndarray
        Mode frequencies in Hz.
    damping_ratios : numpy.ndarray
        Mode damping ratios (set the search half-width ``max(2 ζ f, 2 lines)``).

    Returns
    -------
    numpy.ndarray
        Significance in dB per mode (``-inf`` outside the spectrum).
    """
    values = np.linalg.eigvalsh(spectra.values)[:, ::-1]  # lines × channels, descending
    values = np.maximum(values, 0.0)
    f = spectra.frequencies_hz
    df = f[1] - f[0] if f.size > 1 else 1.0
    out = np.full(len(frequencies_hz), -np.inf)
    n = values.shape[1]
    for k, (fk, zk) in enumerate(zip(frequencies_hz, damping_ratios, strict=True)):
        half = max(2.0 * abs(zk) * fk, 2.0 * df)
        window = np.abs(f - fk) <= half
        if not np.any(window):
            continue
        peak = float(np.max(values[window, 0]))
        if n > 1:
            floor = float(np.median(values[window, n - 1]))
        else:
            wide = np.abs(f - fk) <= 0.2 * fk
            floor = float(np.median(values[wide, 0]))
        if peak <= 0:
            continue
        out[k] = 10 * np.log10(peak / max(floor, peak * 1e-30))
    return out


def _projected(data: np.ndarray, shape: np.ndarray) -> np.ndarray | None:
    """The record projected on the best real direction of ``shape`` (None for a 0 shape)."""
    shape = np.asarray(shape, dtype=complex)
    angle = 0.5 * np.angle(np.sum(shape**2))
    real = (shape * np.exp(-1j * angle)).real
    norm = np.linalg.norm(real)
    if norm == 0:
        return None
    return (real / norm) @ data


def frequency_drift(
    data: np.ndarray,
    sample_rate_hz: float,
    shape: np.ndarray,
    frequency_hz: float,
    damping_ratio: float,
    n_windows: int = 16,
) -> tuple[float, float, float]:
    """Drift of a candidate's spectral peak over the record.

    Parameters
    ----------
    data : numpy.ndarray
        Samples ``(n_channels, n_samples)``.
    sample_rate_hz : float
        Rate in Hz.
    shape : numpy.ndarray
        Complex shape over the channels of ``data``.
    frequency_hz, damping_ratio : float
        The candidate (Hz, dimensionless).
    n_windows : int
        Number of consecutive windows.

    Returns
    -------
    drift_hz : float
        Peak-frequency change over the record from a straight-line fit (Hz).
    correlation : float
        Correlation of the peak frequencies with time (``nan`` if undefined).
    half_width_hz : float
        Half-width ``w`` of the searched band (Hz).
    """
    y = _projected(data, shape)
    window = data.shape[1] // n_windows
    if y is None or window < 64:
        return 0.0, float("nan"), 0.0
    segment = min(
        window // 4,
        max(
            64,
            round(
                8 * sample_rate_hz / max(3 * abs(damping_ratio) * frequency_hz, 0.02 * frequency_hz)
            ),
        ),
    )
    df = sample_rate_hz / segment
    half = max(3 * abs(damping_ratio) * frequency_hz, 0.02 * frequency_hz, 3 * df)
    # one batch of non-overlapping Hann segments per window (their mean is the window's PSD)
    per_window = max(1, window // segment)
    blocks = y[: n_windows * window].reshape(n_windows, window)[:, : per_window * segment]
    blocks = blocks.reshape(n_windows, per_window, segment) * np.hanning(segment)
    f = np.fft.rfftfreq(segment, 1.0 / sample_rate_hz)
    band = np.flatnonzero(np.abs(f - frequency_hz) <= half)
    if band.size < 3:
        return 0.0, float("nan"), half
    psd = np.mean(np.abs(np.fft.rfft(blocks, axis=-1)[..., band]) ** 2, axis=1)
    best = np.argmax(psd, axis=1)
    peaks = f[band][best]
    powers = psd[np.arange(n_windows), best]
    # only the windows where the band is loud: a line that passes through the band is
    # there in some windows and absent (random peak) in the others
    powers_arr = np.asarray(powers)
    loud = np.flatnonzero(powers_arr >= 2 * np.median(powers_arr))
    if loud.size < 4:  # no on/off pattern: a mode, or a line in the band most of the time
        loud = np.flatnonzero(powers_arr >= 0.5 * np.median(powers_arr))
    times = loud.astype(float)
    peaks_arr = np.array(peaks)[loud]
    if np.ptp(peaks_arr) == 0:
        return 0.0, float("nan"), half
    slope = np.polyfit(times, peaks_arr, 1)[0]
    correlation = float(np.corrcoef(times, peaks_arr)[0, 1])
    return float(slope * n_windows), correlation, float(half)


def harmonic_kurtosis(
    data: np.ndarray,
    sample_rate_hz: float,
    shape: np.ndarray,
    frequency_hz: float,
    damping_ratio: float,
) -> float:
    """Return the kurtosis (Pearson: Gaussian 3, sine 1.5) of the band-passed modal response.

    Parameters
    ----------
    data : numpy.ndarray
        Samples ``(n_channels, n_samples)`` of the channels the shape is defined on.
    sample_rate_hz : float
        Rate in Hz.
    shape : numpy.ndarray
        Complex shape over those channels; the record is projected on the shape's best
        real direction (the shape rotated so that its imaginary part is smallest).
    frequency_hz : float
        Centre frequency in Hz.
    damping_ratio : float
        Damping ratio ζ (dimensionless); sets the band half-width ``max(3 ζ, 0.015) · f``.

    Returns
    -------
    float
        The kurtosis; ``nan`` if the band does not fit below Nyquist or holds fewer than
        :data:`MIN_KURTOSIS_SAMPLES` independent samples.
    """
    y = _projected(data, shape)
    if y is None:
        return float("nan")
    half = max(3.0 * abs(damping_ratio), 0.015) * frequency_hz
    lo, hi = frequency_hz - half, frequency_hz + half
    nyquist = sample_rate_hz / 2
    if lo <= 0 or hi >= nyquist:
        return float("nan")
    if 2 * (hi - lo) * y.size / sample_rate_hz < MIN_KURTOSIS_SAMPLES:
        return float("nan")  # too few independent samples in the band to tell
    spectrum = np.fft.rfft(y)
    f = np.fft.rfftfreq(y.size, 1.0 / sample_rate_hz)
    spectrum[(f < lo) | (f > hi)] = 0.0  # ideal band-pass (zero phase, no transient)
    band = np.fft.irfft(spectrum, n=y.size)
    # Pearson kurtosis E[(x − μ)⁴] / σ⁴ (biased moments): 3 for Gaussian, 1.5 for a sine.
    centred = band - band.mean()
    variance = float(np.mean(centred**2))
    if variance <= 0.0:
        return float("nan")
    return float(np.mean(centred**4) / variance**2)
