"""Stabilization diagram: classify the poles of a model-order sweep.

Each pole of order ``n`` is compared with the pole nearest in frequency among those of the
next lower order present in the sweep (``n − 1`` for PolyMAX, ``n − 2`` for SSI).
It is *stable in frequency* if ``|Δf| / f ≤ frequency_tolerance``, additionally *stable in
damping* if ``|Δζ| / ζ ≤ damping_tolerance`` and *stable in vector* if the MAC of the
participation vectors (PolyMAX) or of the shapes (SSI, or when there is no participation)
is ``≥ min_vector_mac``. Hard criteria (damping range, MPC, MPD of the quick shape) are
applied independently and reported as a separate mask.

The pole-status vocabulary of railmodal is :class:`PoleStatus`, defined here once and used
by every renderer (:mod:`railmodal.plots.stabilization`, :mod:`railmodal.report`) and by the
ERA stabilization of :mod:`railmodal.identify.era`:

====  =============  ====================  ================================================
code  key            label                 meaning (against the next lower order)
====  =============  ====================  ================================================
0     ``new``        new / unstable        no pole within the frequency tolerance
1     ``frequency``  stable f              frequency within tolerance only
2     ``damping``    stable f and ζ        frequency and damping within tolerance
3     ``vector``     stable f and shape    frequency and vector (MAC) within tolerance
4     ``stable``     stable (f, ζ, shape)  frequency, damping and vector within tolerance
====  =============  ====================  ================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from railmodal.errors import InputError
from railmodal.modal import mean_phase_deviation, modal_phase_collinearity
from railmodal.oma.poles import PoleSet, rowwise_mac


class PoleStatus(IntEnum):
    """Stability class of a pole against the next lower model order.

    The integer value is the status code stored in :attr:`StabilizationDiagram.status`;
    a larger code is a stronger class except that ``VECTOR`` (3) and ``DAMPING`` (2) are
    not ordered against each other (both are frequency plus one more criterion).
    :attr:`key` is the lower-case name used in JSON and report data, :attr:`label` the
    text a legend shows and :attr:`meaning` the definition (see the module's table).

    Parameters
    ----------
    value : int
        Status code to look up, 0–4 (``PoleStatus(4)`` is ``STABLE``).
    names, module, qualname, type, start, boundary : optional
        Arguments of the functional API of :class:`enum.Enum` (creating a new enumeration);
        not used by railmodal.
    """

    NEW = 0
    FREQUENCY = 1
    DAMPING = 2
    VECTOR = 3
    STABLE = 4

    @property
    def key(self) -> str:
        """Lower-case name, as in :data:`STATUS_NAMES`.

        One of ``"new"``, ``"frequency"``, ``"damping"``, ``"vector"``, ``"stable"``.
        """
        return self.name.lower()

    @property
    def label(self) -> str:
        """Short legend text (``"stable f and ζ"`` …)."""
        return _STATUS_LABELS[self]

    @property
    def meaning(self) -> str:
        """One-sentence definition of the class."""
        return _STATUS_MEANINGS[self]


_STATUS_LABELS = {
    PoleStatus.NEW: "new / unstable",
    PoleStatus.FREQUENCY: "stable f",
    PoleStatus.DAMPING: "stable f and ζ",
    PoleStatus.VECTOR: "stable f and shape",
    PoleStatus.STABLE: "stable (f, ζ, shape)",
}
_STATUS_MEANINGS = {
    PoleStatus.NEW: "no pole of the next lower order within the frequency tolerance",
    PoleStatus.FREQUENCY: "frequency within tolerance of the next lower order, damping and "
    "vector not",
    PoleStatus.DAMPING: "frequency and damping within tolerance of the next lower order",
    PoleStatus.VECTOR: "frequency and vector (MAC) within tolerance of the next lower order",
    PoleStatus.STABLE: "frequency, damping and vector within tolerance of the next lower order",
}

STATUS_NAMES = tuple(status.key for status in PoleStatus)
"""Keys of the status codes 0–4, ``STATUS_NAMES[code] == PoleStatus(code).key``."""

STABLE = int(PoleStatus.STABLE)
"""Status code of a pole stable in frequency, damping and vector (``PoleStatus.STABLE``)."""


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
            raise InputError(
                "damping_range must be (low, high) with low < high",
                field="stabilization.damping_range",
            )


@dataclass(frozen=True)
class StabilizationDiagram:
    """Poles with their stability status, plus the spectrum to draw underneath.

    The one stabilization type of railmodal: OMA (PolyMAX, SSI-cov,
    :func:`stabilization_diagram`) and ERA on free decays
    (:func:`railmodal.identify.era.era_free_decay`, ``poles.method == "era"``) both return
    it, and :func:`railmodal.plots.stabilization.plot_stabilization` draws both.

    Parameters
    ----------
    poles : PoleSet
        All poles of the sweep. ERA also keeps real (non-oscillating) decays, stored as
        real negative ``s`` (rad/s): their ``frequencies_hz`` is the pseudo-frequency
        ``−s/2π`` and their damping ratio 1.
    status : numpy.ndarray
        Status code per pole (a :class:`PoleStatus` value), ``(n_poles,)`` int. ERA tests
        frequency and damping only, so its poles are ``DAMPING`` or ``NEW``.
    hard_ok : numpy.ndarray
        True where the pole passes the hard criteria, ``(n_poles,)`` bool (all True for
        ERA, which has no hard criteria on the stored poles).
    mpc : numpy.ndarray
        MPC of each pole's quick shape (0–1); NaN where the method keeps no shapes (ERA).
    mpd_deg : numpy.ndarray
        MPD of each pole's quick shape in degrees; NaN where there are no shapes.
    criteria : StabilizationCriteria or None
        The thresholds used; None for ERA (its tolerances are in ``poles.metadata``).
    spectrum_frequencies_hz : numpy.ndarray
        Frequency lines of the spectrum in Hz (empty if none).
    spectrum : numpy.ndarray
        Sum of the power spectra (or the first singular value) on those lines (units²·s).
    mode_index : numpy.ndarray, optional
        Index of the identified mode each pole was assigned to, −1 if none,
        ``(n_poles,)`` int (ERA).
    band_index : numpy.ndarray, optional
        Index of the analysis band of each pole, ``(n_poles,)`` int (ERA; the bands in Hz
        are ``poles.metadata["bands_hz"]``).
    """

    poles: PoleSet
    status: np.ndarray
    hard_ok: np.ndarray
    mpc: np.ndarray
    mpd_deg: np.ndarray
    criteria: StabilizationCriteria | None
    spectrum_frequencies_hz: np.ndarray
    spectrum: np.ndarray
    mode_index: np.ndarray | None = None
    band_index: np.ndarray | None = None

    @property
    def real(self) -> np.ndarray:
        """True for real (non-oscillating) decays, ``(n_poles,)`` bool."""
        return self.poles.poles.imag == 0

    @property
    def damped_frequencies_hz(self) -> np.ndarray:
        """Damped natural frequency ``Im s / 2π`` of each pole in Hz.

        For a real decay (ERA) the pseudo-frequency ``−s/2π`` in Hz; ``(n_poles,)``.
        """
        s = self.poles.poles
        return np.where(self.real, -s.real, s.imag) / (2 * np.pi)

    def counts(self) -> dict[str, int]:
        """Return the number of poles of each status.

        Returns
        -------
        dict of str to int
            :attr:`PoleStatus.key` → number of poles with that status, every status listed
            (0 when none), in the order of the codes.
        """
        return {s.key: int(np.sum(self.status == s)) for s in PoleStatus}


def shape_quality(shapes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the MPC and MPD of each row of ``shapes``.

    Vectorised forms of :func:`railmodal.modal.modal_phase_collinearity` and
    :func:`railmodal.modal.mean_phase_deviation` (same definitions; the tests check that
    they agree).

    Parameters
    ----------
    shapes : numpy.ndarray
        Complex shapes as rows, ``(n, n_channels)`` (any unit).

    Returns
    -------
    mpc : numpy.ndarray
        Modal phase collinearity of each row, ``(n,)``, dimensionless 0–1 (1 for a real
        shape; 0 for a zero row).
    mpd : numpy.ndarray
        Mean phase deviation of each row from its principal direction, ``(n,)``, in
        degrees.
    """
    shapes = np.asarray(shapes, dtype=complex)
    if shapes.shape[0] == 0:
        return np.zeros(0), np.zeros(0)
    re, im = shapes.real, shapes.imag
    sxx = np.sum(re * re, axis=1)
    syy = np.sum(im * im, axis=1)
    sxy = np.sum(re * im, axis=1)
    total = sxx + syy
    spread = (sxx - syy) ** 2 + 4 * sxy**2
    with np.errstate(invalid="ignore", divide="ignore"):
        mpc = np.where(total > 0, spread / np.where(total > 0, total, 1.0) ** 2, 0.0)
    # principal direction of the points (re, im): eigenvector of the larger eigenvalue
    angle = 0.5 * np.arctan2(2 * sxy, sxx - syy)
    line = np.exp(1j * angle)
    rotated = shapes * np.conj(line)[:, None]
    deviation = np.abs(np.arctan2(rotated.imag, rotated.real))
    deviation = np.minimum(deviation, np.pi - deviation)
    weights = np.abs(shapes)
    wsum = weights.sum(axis=1)
    mpd = np.degrees(np.sum(weights * deviation, axis=1) / np.where(wsum > 0, wsum, 1.0))
    return np.clip(mpc, 0.0, 1.0), mpd


def _reference_quality(shape: np.ndarray) -> tuple[float, float]:
    """Scalar MPC and MPD from :mod:`railmodal.modal` (used to check the vector forms)."""
    return modal_phase_collinearity(shape), mean_phase_deviation(shape)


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
        Every pole with its :class:`PoleStatus` code, hard-criteria flag, MPC and MPD
        (degrees), the criteria used and the spectrum (Hz, units²·s) to draw under it.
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
        pos = (
            np.clip(np.searchsorted(f_sorted, freq[current]), 1, f_sorted.size - 1)
            if f_sorted.size > 1
            else np.zeros(current.size, dtype=int)
        )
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
        code = np.where(f_ok, int(PoleStatus.FREQUENCY), int(PoleStatus.NEW))
        code = np.where(f_ok & d_ok, int(PoleStatus.DAMPING), code)
        code = np.where(f_ok & v_ok, int(PoleStatus.VECTOR), code)
        code = np.where(f_ok & d_ok & v_ok, int(PoleStatus.STABLE), code)
        status[current] = code
    mpc, mpd = shape_quality(poles.shapes)
    low, high = criteria.damping_range
    hard_ok = (
        (damp >= low) & (damp <= high) & (mpc >= criteria.min_mpc) & (mpd <= criteria.max_mpd_deg)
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
