"""Stabilization diagram: classify the poles of a model-order sweep.

Each pole of order ``n`` is compared with the pole nearest in frequency among those of the
next lower order present in the sweep (``n − 1`` for PolyMAX, ``n − 2`` for SSI).
It is *stable in frequency* if ``|Δf| / f ≤ frequency_tolerance``, additionally *stable in
damping* if ``|Δζ| / ζ ≤ damping_tolerance`` and *stable in vector* if the MAC of the
participation vectors (PolyMAX) or of the shapes (SSI, or when there is no participation)
is ``≥ min_vector_mac``. Hard criteria (damping range, MPC, MPD of the quick shape) are
applied independently and reported as a separate mask.

Status codes (:data:`STATUS_NAMES`): 0 new, 1 frequency, 2 frequency+damping,
3 frequency+vector, 4 stable (all three).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railmodal.errors import InputError
from railmodal.modal import mean_phase_deviation, modal_phase_collinearity
from railmodal.oma.poles import PoleSet, rowwise_mac

STATUS_NAMES = ("new", "frequency", "damping", "vector", "stable")
"""Names of the status codes 0–4 (``"damping"`` = frequency and damping stable,
``"vector"`` = frequency and vector stable, ``"stable"`` = all)."""

STABLE = 4
"""Status code of a pole stable in frequency, damping and vector."""


@dataclass(frozen=True)
class StabilizationCriteria:
    """Thresholds of the stabilization diagram.

    Parameters
    ----------
    frequency_tolerance : float
        Relative frequency change allowed between orders (0.01 = 1 %).
    damping_tolerance : float
        Relative damping change allowed between orders (0.05 = 5 %).
    min_vector_mac : float
        Minimum MAC of participation vectors (or shapes) between orders.
    damping_range : tuple of float
        Hard criterion: accepted damping ratios ``(low, high)`` (dimensionless).
    min_mpc : float
        Hard criterion: minimum modal phase collinearity of the quick shape (0–1).
    max_mpd_deg : float
        Hard criterion: maximum mean phase deviation of the quick shape in degrees.
    """

    frequency_tolerance: float = 0.01
    damping_tolerance: float = 0.05
    min_vector_mac: float = 0.98
    damping_range: tuple[float, float] = (0.0, 0.2)
    min_mpc: float = 0.0
    max_mpd_deg: float = 90.0

    def __post_init__(self) -> None:
        if not (0 < self.frequency_tolerance < 1 and 0 < self.damping_tolerance):
            raise InputError("tolerances must be positive fractions", field="stabilization")
        if not 0 <= self.min_vector_mac <= 1 or not 0 <= self.min_mpc <= 1:
            raise InputError("MAC and MPC limits must be within 0..1", field="stabilization")
        low, high = self.damping_range
        if not low < high:
            raise InputError("damping_range must be (low, high) with low < high",
                             field="stabilization.damping_range")


@dataclass(frozen=True)
class StabilizationDiagram:
    """Poles with their stability status, plus the spectrum to draw underneath.

    Parameters
    ----------
    poles : PoleSet
        All poles of the sweep.
    status : numpy.ndarray
        Status code per pole (see :data:`STATUS_NAMES`), ``(n_poles,)`` int.
    hard_ok : numpy.ndarray
        True where the pole passes the hard criteria, ``(n_poles,)`` bool.
    mpc : numpy.ndarray
        MPC of each pole's quick shape (0–1).
    mpd_deg : numpy.ndarray
        MPD of each pole's quick shape in degrees.
    criteria : StabilizationCriteria
        The thresholds used.
    spectrum_frequencies_hz : numpy.ndarray
        Frequency lines of the spectrum in Hz.
    spectrum : numpy.ndarray
        Sum of the power spectra (or the first singular value) on those lines (units²·s).
    """

    poles: PoleSet
    status: np.ndarray
    hard_ok: np.ndarray
    mpc: np.ndarray
    mpd_deg: np.ndarray
    criteria: StabilizationCriteria
    spectrum_frequencies_hz: np.ndarray
    spectrum: np.ndarray

    def counts(self) -> dict[str, int]:
        """Number of poles of each status."""
        return {name: int(np.sum(self.status == code)) for code, name in enumerate(STATUS_NAMES)}


def shape_quality(shapes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MPC (0–1) and MPD (degrees) of each row of ``shapes`` ``(n, n_channels)``."""
    mpc = np.array([modal_phase_collinearity(s) for s in shapes])
    mpd = np.array([mean_phase_deviation(s) for s in shapes])
    return mpc, mpd


def stabilization_diagram(
    poles: PoleSet,
    criteria: StabilizationCriteria | None = None,
    spectrum_frequencies_hz: np.ndarray | None = None,
    spectrum: np.ndarray | None = None,
) -> StabilizationDiagram:
    """Classify every pole against the previous model order.

    Parameters
    ----------
    poles : PoleSet
        Poles of all orders.
    criteria : StabilizationCriteria, optional
        Thresholds (defaults: 1 % frequency, 5 % damping, MAC ≥ 0.98).
    spectrum_frequencies_hz, spectrum : numpy.ndarray, optional
        Spectrum (Hz, units²·s) drawn under the diagram.

    Returns
    -------
    StabilizationDiagram
    """
    criteria = criteria or StabilizationCriteria()
    n = poles.poles.size
    status = np.zeros(n, dtype=int)
    use_participation = poles.participation.shape[1] > 1
    vectors = poles.participation if use_participation else poles.shapes
    freq = poles.frequencies_hz
    damp = poles.damping_ratios
    orders = poles.orders
    order_values = np.unique(orders)
    index_of = {int(o): np.flatnonzero(orders == o) for o in order_values}
    for position, order in enumerate(order_values):
        if position == 0:
            continue
        current = index_of[int(order)]
        previous = index_of[int(order_values[position - 1])]
        f_prev = freq[previous]
        sort = np.argsort(f_prev)
        f_sorted = f_prev[sort]
        pos = np.clip(np.searchsorted(f_sorted, freq[current]), 1, f_sorted.size - 1) \
            if f_sorted.size > 1 else np.zeros(current.size, dtype=int)
        if f_sorted.size > 1:
            left = sort[pos - 1]
            right = sort[pos]
            choose_right = np.abs(f_prev[right] - freq[current]) < np.abs(
                f_prev[left] - freq[current]
            )
            nearest = previous[np.where(choose_right, right, left)]
        else:
            nearest = np.full(current.size, previous[0])
        df = np.abs(freq[current] - freq[nearest]) / freq[nearest]
        dd = np.abs(damp[current] - damp[nearest]) / np.maximum(np.abs(damp[nearest]), 1e-12)
        mac = rowwise_mac(vectors[current], vectors[nearest])
        f_ok = df <= criteria.frequency_tolerance
        d_ok = dd <= criteria.damping_tolerance
        v_ok = mac >= criteria.min_vector_mac
        code = np.where(f_ok, 1, 0)
        code = np.where(f_ok & d_ok, 2, code)
        code = np.where(f_ok & v_ok, 3, code)
        code = np.where(f_ok & d_ok & v_ok, STABLE, code)
        status[current] = code
    mpc, mpd = shape_quality(poles.shapes)
    low, high = criteria.damping_range
    hard_ok = (
        (damp >= low)
        & (damp <= high)
        & (mpc >= criteria.min_mpc)
        & (mpd <= criteria.max_mpd_deg)
    )
    return StabilizationDiagram(
        poles,
        status,
        hard_ok,
        mpc,
        mpd,
        criteria,
        np.zeros(0) if spectrum_frequencies_hz is None else np.asarray(spectrum_frequencies_hz),
        np.zeros(0) if spectrum is None else np.asarray(spectrum),
    )
