"""Reference channels that see every mode at every peak, also modes seen by one sensor.

:func:`railmodal.signal.spectra.choose_references` picks references greedily by the energy
they see of the first two singular vectors at the spectral peaks, weighted by ``s_k / s_1``.
When one part of a structure (a second chain, a local resonator) is seen by a single
sensor and its modes sit in a close pair with a stronger mode of another part, that part
shows only in the *second* singular vector, with a small weight: energy then prefers a
second sensor of a part already covered, and PolyMAX/SSI miss the part's modes.

:func:`independent_references` asks instead that the references *observe every
significant singular vector* of every peak. Each channel is scaled to a unit noise floor
(the 10th percentile of its auto spectrum in the band, as in ``choose_references``), so a
singular value above ``SIGNIFICANT`` (6 dB above the unit floor) is a mode, not noise. At
each of the ``n_peaks`` most prominent peaks ``p`` of the first singular value (peaks less
prominent than six standard deviations of a Welch level, ``6 · 4.34 / √n_averages`` dB,
are ripples of the estimate and left out), ``U_p`` holds the significant singular vectors
(at most ``n_references``). References are added greedily to maximise

    Σ_p log det(U_p[refs]ᴴ U_p[refs] + ε I),   ε = 10⁻³,

the log-volume of each peak's modal subspace seen through the references: it grows
most by observing a direction no reference sees yet, however weak its mode.
"""

from __future__ import annotations

import numpy as np

from railmodal.signal.spectra import (
    CrossSpectra,
    choose_references,
    noise_floor_singular_vectors,
    prominent_peaks,
)

SIGNIFICANT = 4.0
"""A singular value of the noise-floor-scaled spectral matrix at or above this (6 dB above
the unit floor) counts as a mode."""

PARTNER_RATIO = 0.1
"""A further singular vector at a peak counts only within 10 dB of the first: a close
partner mode, not the tail of a distant one."""

MIN_COVERAGE = 0.05
"""The energy-based choice is kept when it sees every significant direction of every peak
with at least this fraction of its energy (22 % in amplitude)."""

EPSILON = 1e-3
"""Regularisation of the coverage determinant (a direction seen with 10⁻³ of its energy
counts as unseen)."""


def independent_references(
    spectra: CrossSpectra,
    n_references: int = 3,
    fmin_hz: float = 0.0,
    fmax_hz: float | None = None,
    n_peaks: int = 12,
) -> tuple[int, ...]:
    """Choose reference channels that observe every significant mode at every peak.

    Parameters
    ----------
    spectra : CrossSpectra
        Full Welch spectral matrix (all channels as references), units²/Hz.
    n_references : int
        Number of references wanted (1 … number of channels).
    fmin_hz, fmax_hz : float
        Band searched for peaks, Hz (default: all lines).
    n_peaks : int
        Number of spectral peaks (most prominent in dB) considered.

    Returns
    -------
    tuple of int
        Chosen channel rows, in the order they were picked.
    """
    u, s = noise_floor_singular_vectors(spectra, n_references, fmin_hz, fmax_hz)
    # a peak must stand out of the estimate's own scatter: the standard deviation of a
    # Welch level is 10 / ln(10) / sqrt(n_averages) dB; ripples below 6 of these are noise
    min_prominence = 6 * 10 / np.log(10) / np.sqrt(max(1, spectra.n_averages))
    peaks = prominent_peaks(s[:, 0], n_peaks, min_prominence)
    bases = []
    for p in peaks:
        # beyond the noise floor (1 after scaling), an estimate of a strong mode leaks
        # about sqrt(s₁ / n_averages) into the other singular values
        level = SIGNIFICANT * max(1.0, float(np.sqrt(s[p, 0] / max(1, spectra.n_averages))))
        level = max(level, PARTNER_RATIO * float(s[p, 0]))
        k = int(np.clip(np.count_nonzero(s[p] >= level), 1, n_references))
        bases.append(u[p, :, :k])
    energy_choice = choose_references(spectra, n_references, fmin_hz, fmax_hz, n_peaks)
    if reference_coverage(bases, energy_choice) >= MIN_COVERAGE:
        return energy_choice
    chosen: list[int] = []
    for _ in range(n_references):
        best, best_score = -1, -np.inf
        for c in range(spectra.n_channels):
            if c in chosen:
                continue
            rows = [*chosen, c]
            score = 0.0
            for basis in bases:
                seen = basis[rows]
                gram = seen.conj().T @ seen + EPSILON * np.eye(basis.shape[1])
                score += float(np.linalg.slogdet(gram)[1])
            if score > best_score:
                best, best_score = c, score
        chosen.append(best)
    return tuple(chosen)


def reference_coverage(bases: list[np.ndarray], references: tuple[int, ...]) -> float:
    """Smallest fraction of energy with which the references see any significant direction.

    Parameters
    ----------
    bases : list of numpy.ndarray
        Per peak, the significant singular vectors ``(n_channels, k)`` (orthonormal).
    references : tuple of int
        Reference rows.

    Returns
    -------
    float
        ``min_p λ_min(U_p[refs]ᴴ U_p[refs])`` (0 … 1).
    """
    rows = list(references)
    values = [float(np.linalg.eigvalsh(b[rows].conj().T @ b[rows])[0]) for b in bases]
    return min(values) if values else 1.0
