"""Correlation functions, Welch cross-power spectra and positive power spectra (half spectra).

Conventions (used by every OMA method of railmodal):

* The correlation of output ``i`` with reference ``j`` at lag ``τ ≥ 0`` (samples) is
  ``R_ij(τ) = E[y_i(k + τ) y_j(k)]`` — the *output* is the delayed signal. It is estimated
  without bias as ``1/(N − τ) Σ_{k=0}^{N−1−τ} y_i(k+τ) y_j(k)`` (Eq. 1, bogie-frame OMA
  paper, with the unbiased normalisation).
* The two-sided cross-power spectrum is ``S_ij(ω) = Σ_τ R_ij(τ) e^{−jωτΔt}`` (units² · s);
  Welch's estimate is ``E[X_i X_j*] / (fs Σ w²)`` for a window ``w``.
* The positive power spectrum (half spectrum) is
  ``S⁺_ij(ω) = Δt [R_ij(0)/2 + Σ_{τ≥1} w(τ) R_ij(τ) e^{−jωτΔt}]`` with the exponential
  window ``w(τ) = exp(−α τ Δt)``; ``2 Re S⁺`` is the (windowed) power spectrum. The window
  turns every pole ``s`` into ``s − α``; OMA methods add ``α`` back (``s_true = s_est + α``).

All estimators stream over blocks of the record, so the cost is linear in the record length
and the memory does not depend on it. The FFTs are numpy's (pocketfft, the same library
``scipy.fft`` wraps): importing ``scipy.fft`` costs about 0.2 s of command-line start-up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from railmodal.errors import InputError
from railmodal.progress import ProgressCallback, report

_CHUNK_ELEMENTS = 1 << 21
"""Complex elements per streamed chunk of FFT blocks (≈ 32 MB)."""


def _next_fast_length(target: int) -> int:
    """Return the smallest 5-smooth integer (``2^a 3^b 5^c``) not below ``target``.

    The FFT lengths that pocketfft transforms fastest for real input; the same number as
    ``scipy.fft.next_fast_len(target, real=True)``.

    Parameters
    ----------
    target : int
        Minimum length (≥ 1), in samples.

    Returns
    -------
    int
        The length, in samples.
    """
    target = int(target)
    if target < 1:
        raise InputError(f"must be ≥ 1, got {target}", field="target")
    if target <= 6:
        return target
    best = 1 << (target - 1).bit_length()  # the next power of two is always a candidate
    power5 = 1
    while power5 < best:
        power35 = power5
        while power35 < best:
            # the smallest 2^a · power35 ≥ target
            quotient = -(-target // power35)
            candidate = power35 << (quotient - 1).bit_length()
            if candidate < best:
                best = candidate
                if best == target:
                    return best
            power35 *= 3
        power5 *= 5
    return best


@dataclass(frozen=True)
class Correlations:
    """Correlation functions between all channels and some reference channels.

    Parameters
    ----------
    values : numpy.ndarray
        ``R_ij(τ)`` of shape ``(n_lags, n_channels, n_references)`` in units² (lag 0 first).
    sample_rate_hz : float
        Sampling rate in Hz (lag spacing ``1 / sample_rate_hz`` s).
    reference_indices : tuple of int
        Row indices of the reference channels in the input data.
    n_samples : int
        Record length the estimate was made from.
    """

    values: np.ndarray
    sample_rate_hz: float
    reference_indices: tuple[int, ...]
    n_samples: int

    @property
    def n_lags(self) -> int:
        """Number of lags (0 … n_lags − 1)."""
        return int(self.values.shape[0])

    @property
    def lags_s(self) -> np.ndarray:
        """Lag times in s."""
        return np.arange(self.n_lags) / self.sample_rate_hz


@dataclass(frozen=True)
class CrossSpectra:
    """Spectra between all channels and reference channels on a frequency grid.

    Parameters
    ----------
    frequencies_hz : numpy.ndarray
        Frequency lines in Hz, ``(n_lines,)``, equally spaced.
    values : numpy.ndarray
        Complex spectra ``(n_lines, n_channels, n_references)`` in units²·s (see the module
        conventions).
    reference_indices : tuple of int
        Row indices of the reference channels.
    sample_rate_hz : float
        Sampling rate of the record in Hz.
    kind : str
        ``"welch"`` (two-sided power spectra) or ``"positive"`` (half spectra).
    window_decay_per_s : float
        Decay rate ``α`` (1/s) of the exponential lag window of positive spectra (0 for
        Welch spectra); estimated poles are shifted by ``−α``.
    n_averages : int
        Number of averaged segments (Welch) or blocks (positive spectra).
    """

    frequencies_hz: np.ndarray
    values: np.ndarray
    reference_indices: tuple[int, ...]
    sample_rate_hz: float
    kind: str
    window_decay_per_s: float = 0.0
    n_averages: int = 1

    @property
    def n_channels(self) -> int:
        """Number of output channels."""
        return int(self.values.shape[1])

    @property
    def n_references(self) -> int:
        """Number of reference channels."""
        return int(self.values.shape[2])

    def band(self, fmin_hz: float, fmax_hz: float) -> CrossSpectra:
        """Return the spectra restricted to ``fmin_hz ≤ f ≤ fmax_hz``.

        Parameters
        ----------
        fmin_hz, fmax_hz : float
            Band in Hz (inclusive).

        Returns
        -------
        CrossSpectra
            The lines within the band, same kind and references.

        Raises
        ------
        InputError
            The band holds fewer than 4 spectral lines.
        """
        keep = (self.frequencies_hz >= fmin_hz) & (self.frequencies_hz <= fmax_hz)
        if np.count_nonzero(keep) < 4:
            raise InputError(
                f"band {fmin_hz:g}–{fmax_hz:g} Hz holds fewer than 4 spectral lines",
                field="band",
            )
        return CrossSpectra(
            self.frequencies_hz[keep],
            self.values[keep],
            self.reference_indices,
            self.sample_rate_hz,
            self.kind,
            self.window_decay_per_s,
            self.n_averages,
        )

    def spectrum_sum(self) -> np.ndarray:
        """Return the sum of the magnitudes of all spectra (for diagrams).

        Returns
        -------
        numpy.ndarray
            ``(n_lines,)``, in the spectra's units ((unit)²/Hz).
        """
        if self.kind == "positive":
            return np.sum(np.abs(2 * self.values.real), axis=(1, 2))
        return np.sum(np.abs(self.values), axis=(1, 2))


def _as_samples(data: np.ndarray) -> np.ndarray:
    array = np.asarray(data)
    if array.ndim == 1:
        array = array[None, :]
    if array.ndim != 2:
        raise InputError("expected samples as (channels × samples)", field="data")
    if not np.issubdtype(array.dtype, np.floating):
        array = array.astype(float)
    if not np.all(np.isfinite(array)):
        raise InputError("samples contain NaN or infinite values", field="data")
    return array


def _reference_rows(references: Sequence[int] | None, n_channels: int) -> tuple[int, ...]:
    if references is None:
        return tuple(range(n_channels))
    rows = tuple(int(r) for r in references)
    if not rows or any(not 0 <= r < n_channels for r in rows):
        raise InputError(
            f"reference indices {list(rows)} must be within 0..{n_channels - 1}",
            field="references",
        )
    return rows


def correlation_functions(
    data: np.ndarray,
    sample_rate_hz: float,
    n_lags: int,
    references: Sequence[int] | None = None,
    progress: ProgressCallback | None = None,
) -> Correlations:
    """Unbiased correlation functions ``R_ij(τ)``, τ = 0 … n_lags − 1, streamed over blocks.

    The record is cut into blocks of ``B = 3·n_lags`` reference samples; for each block the
    products ``Σ_k y_i(k+τ) y_j(k)`` are formed exactly by zero-padded FFTs that include the
    following ``n_lags − 1`` output samples, and summed over blocks. The result equals the
    direct sum to rounding error; cost is ``O(N log n_lags)``, memory ``O(n_lags)``.

    Parameters
    ----------
    data : numpy.ndarray
        Samples ``(n_channels, n_samples)``.
    sample_rate_hz : float
        Sampling rate in Hz.
    n_lags : int
        Number of lags (≥ 2, < n_samples / 2).
    references : sequence of int, optional
        Reference channel rows (default: all channels).
    progress : ProgressCallback, optional
        Called as ``progress("correlations", done_blocks, total_blocks)``.

    Returns
    -------
    Correlations
        ``values`` of shape ``(n_lags, n_channels, n_references)``.
    """
    y = _as_samples(data)
    n_channels, n_samples = y.shape
    n_lags = int(n_lags)
    if n_lags < 2 or 2 * n_lags > n_samples:
        raise InputError(
            f"n_lags must be within 2..{n_samples // 2} for {n_samples} samples, got {n_lags}",
            field="n_lags",
        )
    refs = _reference_rows(references, n_channels)
    block = 3 * n_lags
    n_fft = _next_fast_length(block + n_lags - 1)
    n_blocks = math.ceil(n_samples / block)
    per_chunk = max(1, _CHUNK_ELEMENTS // (n_channels * (n_fft // 2 + 1)))
    ref_rows = np.asarray(refs)
    accumulated = np.zeros((n_fft // 2 + 1, n_channels, len(refs)), dtype=complex)
    padded = np.zeros((n_channels, per_chunk, n_fft), dtype=y.dtype)
    for first in range(0, n_blocks, per_chunk):
        count = min(per_chunk, n_blocks - first)
        padded[:] = 0.0
        for b in range(count):
            start = (first + b) * block
            stop = min(n_samples, start + block + n_lags - 1)
            padded[:, b, : stop - start] = y[:, start:stop]
        spectra_out = np.fft.rfft(padded[:, :count], axis=-1)  # ch × blocks × lines
        spectra_ref = np.fft.rfft(padded[ref_rows, :count, :block], n=n_fft, axis=-1)
        # Σ_blocks X_i(f) conj(X_j(f)) → lines × channels × references
        accumulated += np.moveaxis(spectra_out, 2, 0) @ np.moveaxis(
            spectra_ref, 2, 0
        ).conj().transpose(0, 2, 1)
        report(progress, "correlations", min(first + count, n_blocks), n_blocks)
    sums = np.fft.irfft(accumulated, n=n_fft, axis=0)[:n_lags]
    counts = (n_samples - np.arange(n_lags)).astype(float)
    values = sums / counts[:, None, None]
    return Correlations(values, float(sample_rate_hz), refs, n_samples)


def exponential_window_decay(n_lags: int, sample_rate_hz: float, end_value: float) -> float:
    """Return the decay rate of an exponential lag window ending at ``end_value``.

    ``w(τ) = exp(−α τ Δt)`` with ``w(n_lags − 1) = end_value``.

    Parameters
    ----------
    n_lags : int
        Number of lags of the window (≥ 2).
    sample_rate_hz : float
        Sampling rate ``1/Δt`` in Hz.
    end_value : float
        Window value at the last lag, in (0, 1].

    Returns
    -------
    float
        ``α`` in 1/s.
    """
    if not 0 < end_value <= 1:
        raise InputError(f"must be in (0, 1], got {end_value!r}", field="window_end")
    return -math.log(end_value) * sample_rate_hz / (n_lags - 1)


def positive_power_spectra(
    correlations: Correlations,
    window_end: float = 0.1,
    n_fft: int | None = None,
) -> CrossSpectra:
    """Positive power spectra (half spectra) from correlation functions.

    ``S⁺_ij(ω) = Δt [R_ij(0)/2 + Σ_{τ≥1} w(τ) R_ij(τ) e^{−jωτΔt}]`` with the exponential
    window ``w(τ) = exp(−α τ Δt)``, ``w(n_lags − 1) = window_end``.

    Parameters
    ----------
    correlations : Correlations
        Output of :func:`correlation_functions`.
    window_end : float
        Window value at the last lag (0 < window_end ≤ 1; 1 means no window).
    n_fft : int, optional
        FFT length over the lags (zero padding; default ``2 · n_lags``); the line spacing is
        ``sample_rate_hz / n_fft``.

    Returns
    -------
    CrossSpectra
        ``kind="positive"`` with ``window_decay_per_s = α`` in 1/s.
    """
    fs = correlations.sample_rate_hz
    n_lags = correlations.n_lags
    alpha = exponential_window_decay(n_lags, fs, window_end) if window_end < 1 else 0.0
    window = np.exp(-alpha * np.arange(n_lags) / fs)
    window[0] = 0.5
    n_fft = 2 * n_lags if n_fft is None else int(n_fft)
    if n_fft < n_lags:
        raise InputError(f"n_fft must be ≥ n_lags = {n_lags}", field="n_fft")
    values = np.fft.rfft(correlations.values * window[:, None, None], n=n_fft, axis=0) / fs
    frequencies = np.arange(values.shape[0]) * fs / n_fft
    return CrossSpectra(
        frequencies,
        values,
        correlations.reference_indices,
        fs,
        "positive",
        alpha,
        max(1, correlations.n_samples // (3 * n_lags)),
    )


def welch_cross_spectra(
    data: np.ndarray,
    sample_rate_hz: float,
    segment_length: int,
    references: Sequence[int] | None = None,
    overlap: float = 0.5,
    fmax_hz: float | None = None,
    progress: ProgressCallback | None = None,
    fmin_hz: float = 0.0,
) -> CrossSpectra:
    """Welch cross-power spectra ``S_ij = E[X_i X_j*] / (fs Σw²)`` with a Hann window.

    Segments are transformed and accumulated in chunks, so memory is independent of the
    record length.

    Parameters
    ----------
    data : numpy.ndarray
        Samples ``(n_channels, n_samples)``.
    sample_rate_hz : float
        Sampling rate in Hz.
    segment_length : int
        Samples per segment (line spacing ``fs / segment_length``).
    references : sequence of int, optional
        Reference rows (default: all channels, i.e. the full spectral matrix).
    overlap : float
        Fractional overlap of consecutive segments (0 ≤ overlap < 1).
    fmax_hz : float, optional
        Keep only lines up to this frequency in Hz (saves memory and time).
    progress : ProgressCallback, optional
        Called as ``progress("spectra", done, total)``.
    fmin_hz : float
        Keep only lines from this frequency on, Hz.

    Returns
    -------
    CrossSpectra
        ``kind="welch"``, values ``(n_lines, n_channels, n_references)``.
    """
    y = _as_samples(data)
    n_channels, n_samples = y.shape
    segment_length = int(segment_length)
    if segment_length < 8 or segment_length > n_samples:
        raise InputError(
            f"segment_length must be within 8..{n_samples}, got {segment_length}",
            field="segment_length",
        )
    if not 0 <= overlap < 1:
        raise InputError(f"overlap must be in [0, 1), got {overlap!r}", field="overlap")
    refs = _reference_rows(references, n_channels)
    step = max(1, round(segment_length * (1 - overlap)))
    starts = np.arange(0, n_samples - segment_length + 1, step)
    # periodic Hann window, w[n] = 0.5 − 0.5 cos(2πn/N) (scipy's get_window("hann", N))
    window = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(segment_length) / segment_length)
    if segment_length == 1:
        window = np.ones(1)
    frequencies = np.fft.rfftfreq(segment_length, 1.0 / sample_rate_hz)
    n_keep = (
        frequencies.size if fmax_hz is None else int(np.searchsorted(frequencies, fmax_hz, "right"))
    )
    n_first = int(np.searchsorted(frequencies, fmin_hz, "left"))
    frequencies = frequencies[n_first:n_keep]
    per_chunk = max(1, _CHUNK_ELEMENTS // (n_channels * segment_length))
    ref_rows = np.asarray(refs)
    total = np.zeros((frequencies.size, n_channels, len(refs)), dtype=complex)
    for first in range(0, starts.size, per_chunk):
        chunk = starts[first : first + per_chunk]
        index = chunk[:, None] + np.arange(segment_length)[None, :]
        segments = y[:, index] * window
        spectra = np.fft.rfft(segments, axis=-1)[..., n_first:n_keep]  # ch × seg × lines
        spectra_t = np.ascontiguousarray(spectra.transpose(2, 0, 1))  # lines × ch × seg
        total += spectra_t @ spectra_t[:, ref_rows].conj().transpose(0, 2, 1)
        report(progress, "spectra", min(first + per_chunk, starts.size), starts.size)
    scale = 1.0 / (sample_rate_hz * np.sum(window**2) * starts.size)
    return CrossSpectra(
        frequencies, total * scale, refs, float(sample_rate_hz), "welch", 0.0, int(starts.size)
    )


def choose_references(
    spectra: CrossSpectra,
    n_references: int = 3,
    fmin_hz: float = 0.0,
    fmax_hz: float | None = None,
    n_peaks: int = 12,
) -> tuple[int, ...]:
    """Choose reference channels that together see every dominant mode.

    From the full spectral matrix, the ``n_peaks`` most prominent local maxima (in dB) of the
    first singular value in the band are taken; at each, the first two singular vectors
    (weighted by their singular value relative to the first) describe which channels see
    the mode(s) there. The references are picked greedily to maximise
    ``Σ_peaks w log(10⁻³ + Σ_refs |u_c|²)``, which rewards covering every peak rather than
    seeing one mode very well. Channels are first scaled to a unit noise floor (the 10th
    percentile of their auto spectrum in the band), so the choice depends on each channel's
    signal-to-noise ratio, not on its units or on one channel that is loud everywhere.

    Parameters
    ----------
    spectra : CrossSpectra
        Full Welch spectral matrix (all channels as references).
    n_references : int
        Number of references wanted (≤ number of channels).
    fmin_hz, fmax_hz : float
        Band in Hz searched for peaks.
    n_peaks : int
        Number of spectral peaks considered.

    Returns
    -------
    tuple of int
        Chosen channel rows, in the order they were picked.
    """
    u, s = noise_floor_singular_vectors(spectra, n_references, fmin_hz, fmax_hz)
    # peaks ranked by prominence in dB, so that noise ripples on the flank of one big peak
    # do not take the places of weaker modes
    peaks = prominent_peaks(s[:, 0], n_peaks)
    n_vectors = min(2, s.shape[1])
    weights = s[peaks, :n_vectors] / s[peaks, :1]  # peaks × vectors
    energy = np.abs(u[peaks, :, :n_vectors]) ** 2  # peaks × channels × vectors
    chosen: list[int] = []
    covered = np.zeros((peaks.size, n_vectors))
    for _ in range(n_references):
        candidates = [c for c in range(spectra.n_channels) if c not in chosen]
        scores = [
            float(np.sum(weights * np.log(1e-3 + covered + energy[:, c, :]))) for c in candidates
        ]
        best = candidates[int(np.argmax(scores))]
        chosen.append(best)
        covered = covered + energy[:, best, :]
    return tuple(chosen)


def noise_floor_singular_vectors(
    spectra: CrossSpectra,
    n_references: int,
    fmin_hz: float = 0.0,
    fmax_hz: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Singular vectors and values, line by line, of the noise-floor-scaled spectral matrix.

    The opening shared by the reference choosers (:func:`choose_references`,
    :func:`railmodal.oma.references.independent_references`): the request is checked, the
    band selected and each channel scaled to a unit noise floor (the 10th percentile of its
    auto spectrum in the band), so that a channel loud everywhere (a light local mass,
    another unit) does not own the first singular vector at every line while a channel that
    sees a mode with a high signal-to-noise ratio keeps its advantage.

    Parameters
    ----------
    spectra : CrossSpectra
        Full Welch spectral matrix (all channels as references), units²/Hz.
    n_references : int
        Number of references wanted (checked to be within 1 … number of channels).
    fmin_hz, fmax_hz : float
        Band in Hz (default: all lines).

    Returns
    -------
    u : numpy.ndarray
        Left singular vectors ``(n_band_lines, n_channels, n_channels)`` complex.
    s : numpy.ndarray
        Singular values ``(n_band_lines, n_channels)``, descending, in units of the unit
        noise floor (dimensionless).
    """
    if spectra.n_references != spectra.n_channels:
        raise InputError("choosing references needs the full spectral matrix", field="spectra")
    n_references = int(n_references)
    if not 1 <= n_references <= spectra.n_channels:
        raise InputError(
            f"n_references must be within 1..{spectra.n_channels}", field="n_references"
        )
    fmax_hz = spectra.frequencies_hz[-1] if fmax_hz is None else fmax_hz
    band = (spectra.frequencies_hz >= fmin_hz) & (spectra.frequencies_hz <= fmax_hz)
    matrix = spectra.values[band]
    floor = np.percentile(np.real(np.einsum("fii->fi", matrix)), 10, axis=0)
    scale = 1.0 / np.sqrt(np.where(floor > 0, floor, 1.0))
    matrix = matrix * scale[None, :, None] * scale[None, None, :]
    u, s, _ = np.linalg.svd(matrix, hermitian=True)
    return u, s


def prominent_peaks(
    first_singular_values: np.ndarray, n_peaks: int, min_prominence_db: float = 0.0
) -> np.ndarray:
    """The ``n_peaks`` most prominent peaks (in dB) of a first-singular-value spectrum.

    Parameters
    ----------
    first_singular_values : numpy.ndarray
        First singular value per line ``(n_lines,)`` (any positive unit).
    n_peaks : int
        Number of peaks kept at most.
    min_prominence_db : float
        Peaks less prominent than this (dB) are left out.

    Returns
    -------
    numpy.ndarray of int
        Line indices, most prominent first; the line of the largest value when no peak
        passes.
    """
    first = np.asarray(first_singular_values, dtype=float)
    level = 10 * np.log10(np.maximum(first, np.finfo(float).tiny))
    peaks, prominences = peak_prominences(level)
    real = prominences >= min_prominence_db
    peaks, prominences = peaks[real], prominences[real]
    if peaks.size == 0:
        return np.array([int(np.argmax(first))])
    return peaks[np.argsort(prominences, kind="stable")[::-1][:n_peaks]]


def peak_prominences(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local maxima of a 1-D sequence and their topographic prominence.

    A local maximum is a sample higher than its left neighbour and at least as high as its
    right one; a flat top counts once, at its middle (the left of the two middle samples).
    Its prominence is its height above the higher of its two bases, a base being the lowest
    value between the peak and the nearest strictly higher sample on that side (or the end
    of the sequence). The definition is that of :func:`scipy.signal.find_peaks` with
    ``prominence=0``; this version needs no ``scipy.signal`` import (about 1 s at start-up).

    Parameters
    ----------
    values : numpy.ndarray
        The sequence (any unit, e.g. dB).

    Returns
    -------
    peaks : numpy.ndarray of int
        Indices of the local maxima, ascending.
    prominences : numpy.ndarray of float
        Their prominences, in the unit of ``values``.
    """
    x = np.asarray(values, dtype=float).reshape(-1)
    n = x.size
    peaks: list[int] = []
    i = 1
    while i < n - 1:
        if x[i - 1] < x[i]:
            j = i
            while j + 1 < n - 1 and x[j + 1] == x[i]:
                j += 1
            if x[j + 1] < x[i]:
                peaks.append((i + j) // 2)
            i = j + 1
        else:
            i += 1
    if not peaks:
        return np.zeros(0, dtype=int), np.zeros(0)
    # nearest strictly higher sample on each side (monotonic stacks), -1 / n where none
    left_higher = np.full(n, -1)
    stack: list[int] = []
    for k in range(n):
        while stack and x[stack[-1]] <= x[k]:
            stack.pop()
        left_higher[k] = stack[-1] if stack else -1
        stack.append(k)
    right_higher = np.full(n, n)
    stack = []
    for k in range(n - 1, -1, -1):
        while stack and x[stack[-1]] <= x[k]:
            stack.pop()
        right_higher[k] = stack[-1] if stack else n
        stack.append(k)
    index = np.asarray(peaks)
    prominences = np.empty(index.size)
    for m, p in enumerate(index):
        left_base = float(np.min(x[left_higher[p] + 1 : p + 1]))
        right_base = float(np.min(x[p : right_higher[p]]))
        prominences[m] = x[p] - max(left_base, right_base)
    return index, prominences
