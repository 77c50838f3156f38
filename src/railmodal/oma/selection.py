"""Automatic and manual selection of physical modes from a stabilization diagram.

Automatic selection clusters the stable poles that pass the hard criteria. The distance
between two poles ``i, j`` is

    d_ij = |f_i − f_j| / (f̄ · frequency_scale) + damping_weight · |ζ_i − ζ_j| / max(ζ_i, ζ_j)
           + (1 − MAC(ψ_i, ψ_j))

(``ψ`` the quick shapes), and the poles are grouped by average-linkage hierarchical
clustering cut at ``distance_threshold``. A cluster becomes a mode when it holds poles
from at least ``min_order_fraction`` of the orders considered; its frequency and damping
are the mean over its poles (one per order — the one nearest the cluster median — after
rejecting outliers beyond 3 scaled median absolute deviations) and their standard
deviations are the spread.

A cluster that holds two poles at many orders holds two modes (a mode has at most one pole
per order): it is split at its widest frequency gap when that gap is large against the
poles' own scatter (:func:`_split_by_order`); this separates close pairs whose shapes are
too alike for the shape term of the distance.

A cluster is flagged as a *harmonic* (a deterministic sinusoid, not a mode) when its median
damping is below ``harmonic_max_damping`` and it is present at ``≥ harmonic_min_fraction``
of the orders; when a spectrum is available the peak must also be sharp — its half-power
width below ``harmonic_max_width_lines`` lines — for the flag (a lightly damped mode is
wider than a line). Harmonics are returned separately and never reported as modes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from railmodal.errors import InputError
from railmodal.modal import mac_matrix
from railmodal.oma._linkage import average_linkage, flat_clusters
from railmodal.oma.stabilization import STABLE, StabilizationDiagram


@dataclass(frozen=True)
class SelectionSettings:
    """Settings of :func:`select_modes`.

    Parameters
    ----------
    max_order : int, optional
        Use poles up to this order only (lower orders fit less noise; default: all).
    min_order : int
        Lowest order used.
    frequency_scale : float
        Relative frequency difference that counts as distance 1 (0.01 = 1 %).
    damping_weight : float
        Weight (dimensionless) of the relative damping difference in the distance.
    distance_threshold : float
        Cut level of the cluster tree (the distance is dimensionless).
    min_order_fraction : float
        Minimum fraction of the considered orders a cluster must appear in.
    min_status : int
        Lowest stability status code accepted: 3 = stable in frequency and vector (default;
        damping stability is not a gate — a mode's damping scatters more between orders than
        its frequency and shape, and the real record's modes become damping-stable only at
        some orders), 4 = stable in frequency, damping and vector.
    harmonic_max_damping : float
        Damping ratio below which a persistent cluster is a harmonic candidate.
    harmonic_min_fraction : float
        Fraction of orders a harmonic candidate must appear in.
    harmonic_max_width_lines : float
        Maximum half-power width, in spectral lines, of a harmonic's spectral peak.
    """

    max_order: int | None = None
    min_order: int = 1
    frequency_scale: float = 0.01
    damping_weight: float = 0.5
    distance_threshold: float = 1.0
    min_order_fraction: float = 0.4
    min_status: int = 3
    harmonic_max_damping: float = 0.002
    harmonic_min_fraction: float = 0.6
    harmonic_max_width_lines: float = 3.0


@dataclass(frozen=True)
class SelectedMode:
    """A physical mode chosen from the diagram.

    Parameters
    ----------
    frequency_hz : float
        Mean undamped natural frequency over the cluster in Hz.
    damping_ratio : float
        Mean damping ratio over the cluster.
    frequency_std_hz : float
        Standard deviation of the cluster's frequencies in Hz.
    damping_std : float
        Standard deviation of the cluster's damping ratios.
    pole : complex
        Representative continuous pole ``σ + jω_d`` in rad/s (from the mean values).
    participation : numpy.ndarray
        Phase-invariant average of the members' participation vectors (unit norm).
    shape : numpy.ndarray
        Phase-invariant average of the members' quick shapes (unit norm): the dominant
        singular vector of the stacked member shapes.
    members : numpy.ndarray
        Indices of the cluster's poles in the diagram's pole set.
    n_orders : int
        Number of distinct orders in the cluster.
    """

    frequency_hz: float
    damping_ratio: float
    frequency_std_hz: float
    damping_std: float
    pole: complex
    participation: np.ndarray
    shape: np.ndarray
    members: np.ndarray
    n_orders: int


@dataclass(frozen=True)
class Selection:
    """Result of a selection.

    Parameters
    ----------
    modes : tuple of SelectedMode
        Physical modes, sorted by frequency (manual selection: in the requested order).
    harmonics : tuple of SelectedMode
        Clusters flagged as harmonics (not modes), sorted by frequency.
    settings : SelectionSettings
        Settings used.
    """

    modes: tuple[SelectedMode, ...]
    harmonics: tuple[SelectedMode, ...]
    settings: SelectionSettings


def _pole_from(frequency_hz: float, damping_ratio: float) -> complex:
    wn = 2 * np.pi * frequency_hz
    return complex(-damping_ratio * wn, wn * np.sqrt(max(0.0, 1 - damping_ratio**2)))


def _summarise(diagram: StabilizationDiagram, members: np.ndarray) -> SelectedMode:
    poles = diagram.poles
    freq = poles.frequencies_hz[members]
    damp = poles.damping_ratios[members]
    orders = poles.orders[members]
    median_f = np.median(freq)
    mad = 1.4826 * np.median(np.abs(freq - median_f)) + 1e-12 * median_f
    keep = np.abs(freq - median_f) <= 3 * mad
    median_d = np.median(damp[keep])
    mad_d = 1.4826 * np.median(np.abs(damp[keep] - median_d)) + 1e-12
    keep &= np.abs(damp - median_d) <= 3 * mad_d
    members, freq, damp, orders = members[keep], freq[keep], damp[keep], orders[keep]
    # one pole per order: the one nearest the median frequency
    distance = np.abs(freq - np.median(freq))
    order_sort = np.lexsort((distance, orders))
    _, first = np.unique(orders[order_sort], return_index=True)
    chosen = order_sort[first]
    members, freq, damp = members[chosen], freq[chosen], damp[chosen]
    f_mean, d_mean = float(np.mean(freq)), float(np.mean(damp))
    f_std = float(np.std(freq, ddof=1)) if freq.size > 1 else 0.0
    d_std = float(np.std(damp, ddof=1)) if damp.size > 1 else 0.0
    return SelectedMode(
        f_mean,
        d_mean,
        f_std,
        d_std,
        _pole_from(f_mean, d_mean),
        _principal_vector(poles.participation[members]),
        _principal_vector(poles.shapes[members]),
        members,
        int(freq.size),
    )


def _principal_vector(rows: np.ndarray) -> np.ndarray:
    """Phase-invariant average of complex row vectors: the dominant right singular vector."""
    if rows.shape[1] == 0:
        return np.zeros(0, dtype=complex)
    _, _, vh = np.linalg.svd(rows, full_matrices=False)
    return vh[0]  # each row ≈ σ u_k · vh[0]


def _half_power_width_lines(diagram: StabilizationDiagram, frequency_hz: float) -> float:
    freqs, spec = diagram.spectrum_frequencies_hz, diagram.spectrum
    if freqs.size < 8 or not freqs[0] <= frequency_hz <= freqs[-1]:
        return np.inf
    centre = int(np.argmin(np.abs(freqs - frequency_hz)))
    lo, hi = max(0, centre - 3), min(freqs.size, centre + 4)
    centre = lo + int(np.argmax(spec[lo:hi]))
    half = spec[centre] / 2
    left = centre
    while left > 0 and spec[left] > half:
        left -= 1
    right = centre
    while right < spec.size - 1 and spec[right] > half:
        right += 1
    return float(right - left - 1)


def select_modes(
    diagram: StabilizationDiagram,
    settings: SelectionSettings | None = None,
    fmin_hz: float = 0.0,
    fmax_hz: float = np.inf,
) -> Selection:
    """Automatic selection of physical modes by clustering stable poles.

    Parameters
    ----------
    diagram : StabilizationDiagram
        Classified poles.
    settings : SelectionSettings, optional
        Clustering and rejection settings.
    fmin_hz, fmax_hz : float
        Report only modes within this band (Hz).

    Returns
    -------
    Selection
        Modes sorted by frequency, and flagged harmonics.

    Raises
    ------
    ValueError
        If a cluster is to be checked against the damping range and ``diagram.criteria`` is
        None (an ERA diagram, which has no hard criteria).
    """
    settings = settings or SelectionSettings()
    poles = diagram.poles
    top = poles.max_order if settings.max_order is None else settings.max_order
    in_orders = (poles.orders >= settings.min_order) & (poles.orders <= top)
    n_orders = max(1, np.unique(poles.orders[in_orders]).size)
    in_band = (poles.frequencies_hz >= fmin_hz) & (poles.frequencies_hz <= fmax_hz)
    physical = diagram.hard_ok & (diagram.status >= settings.min_status)
    # a harmonic's damping is ~0 and jitters in relative terms: frequency+vector suffices
    undamped = (np.abs(poles.damping_ratios) < settings.harmonic_max_damping) & (
        diagram.status >= 3
    )
    candidates = np.flatnonzero(in_orders & in_band & (physical | undamped))
    if candidates.size == 0:
        return Selection((), (), settings)
    if candidates.size == 1:
        labels = np.ones(1, dtype=int)
    else:
        freq = poles.frequencies_hz[candidates]
        damp = np.abs(poles.damping_ratios[candidates])
        mean_f = 0.5 * (freq[:, None] + freq[None, :])
        dist = np.abs(freq[:, None] - freq[None, :]) / (mean_f * settings.frequency_scale)
        dist += (
            settings.damping_weight
            * np.abs(damp[:, None] - damp[None, :])
            / np.maximum(np.maximum(damp[:, None], damp[None, :]), 1e-12)
        )
        dist += 1.0 - mac_matrix(poles.shapes[candidates].T)
        np.fill_diagonal(dist, 0.0)
        dist = 0.5 * (dist + dist.T)
        tree = average_linkage(dist)
        labels = flat_clusters(tree, settings.distance_threshold)
    groups = []
    for label in np.unique(labels):
        groups += _split_by_order(
            diagram, candidates[labels == label], settings.min_order_fraction * n_orders
        )
    modes, harmonics = [], []
    for members in groups:
        present = np.unique(poles.orders[members]).size / n_orders
        if present < settings.min_order_fraction:
            continue
        summary = _summarise(diagram, members)
        if summary.n_orders < 2:
            continue
        harmonic_like = (
            abs(float(np.median(poles.damping_ratios[members]))) < settings.harmonic_max_damping
            and present >= settings.harmonic_min_fraction
        )
        if harmonic_like and diagram.spectrum.size:
            width = _half_power_width_lines(diagram, summary.frequency_hz)
            harmonic_like = width <= settings.harmonic_max_width_lines
        if harmonic_like:
            harmonics.append(summary)
            continue
        if diagram.criteria is None:
            raise ValueError(
                "select_modes needs a diagram with stabilization criteria (an ERA diagram has none)"
            )
        low, high = diagram.criteria.damping_range
        if low <= summary.damping_ratio <= high:
            modes.append(summary)
    modes.sort(key=lambda m: m.frequency_hz)
    harmonics.sort(key=lambda m: m.frequency_hz)
    return Selection(tuple(modes), tuple(harmonics), settings)


def _split_by_order(
    diagram: StabilizationDiagram, members: np.ndarray, min_orders: float
) -> list[np.ndarray]:
    """Split a cluster that holds two modes: two poles at the same order, apart in frequency.

    A mode has at most one pole per model order. When at least ``min_orders`` orders hold
    two or more of the cluster's poles, the poles are split at the widest gap of their
    sorted frequencies, provided the gap exceeds six times the larger within-part scatter
    (1.4826 × median absolute deviation) and each part is present at ``min_orders``
    orders; each part is split again the same way. The frequency distance of the
    clustering (``frequency_scale``) is a fixed fraction; this split is set by the scatter
    of the poles themselves.
    """
    poles = diagram.poles
    orders = poles.orders[members]
    _, counts = np.unique(orders, return_counts=True)
    if members.size < 4 or np.count_nonzero(counts >= 2) < min_orders:
        return [members]
    freq = poles.frequencies_hz[members]
    order = np.argsort(freq)
    gaps = np.diff(freq[order])
    cut = int(np.argmax(gaps)) + 1
    low, high = members[order[:cut]], members[order[cut:]]
    parts = []
    for part in (low, high):
        f = poles.frequencies_hz[part]
        parts.append(1.4826 * float(np.median(np.abs(f - np.median(f)))))
        if np.unique(poles.orders[part]).size < min_orders:
            return [members]
    if gaps[cut - 1] <= 6 * max(parts):
        return [members]
    return _split_by_order(diagram, low, min_orders) + _split_by_order(diagram, high, min_orders)


def select_near(
    diagram: StabilizationDiagram,
    frequencies_hz: Sequence[float],
    tolerance: float = 0.02,
    min_status: int = STABLE,
) -> Selection:
    """Manual selection: for each approximate frequency, the stable poles within tolerance.

    Parameters
    ----------
    diagram : StabilizationDiagram
        Classified poles.
    frequencies_hz : sequence of float
        Approximate mode frequencies in Hz.
    tolerance : float
        Relative half-width of the search window around each frequency (dimensionless,
        a fraction of the frequency).
    min_status : int
        Lowest status code accepted.

    Returns
    -------
    Selection
        One mode per given frequency (in the given order).

    Raises
    ------
    InputError
        If no acceptable pole lies near one of the frequencies.
    """
    poles = diagram.poles
    modes = []
    for target in frequencies_hz:
        near = np.flatnonzero(
            (np.abs(poles.frequencies_hz - target) <= tolerance * target)
            & (diagram.status >= min_status)
            & diagram.hard_ok
        )
        if near.size == 0:
            raise InputError(
                f"no stable pole within {100 * tolerance:g} % of {target:g} Hz",
                field="frequencies_hz",
            )
        modes.append(_summarise(diagram, near))
    return Selection(tuple(modes), (), SelectionSettings())
