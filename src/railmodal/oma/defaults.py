"""Analysis parameters derived from the record: length, sample rate and band of interest.

Nothing here is tuned to one kind of record; every value follows from three numbers of the
record — its duration ``D`` (s), its sample rate ``fs`` (Hz) — and the band of interest
``[fmin, fmax]`` (Hz). The *design frequency* ``f_lo`` is ``fmin`` when it is given and
``fmax / 10`` otherwise: the lowest frequency whose modes the analysis must resolve.

* **Decimation** ``q = max(1, ⌊fs / (2 · 1.25 · band_extension · fmax)⌋)``: the fitting band
  (up to ``band_extension · fmax``) then fills at most 80 % of the new Nyquist frequency.
  A 100 Hz record analysed up to 5 Hz is fitted at 33 Hz; a 1024 Hz bogie record analysed
  up to 130 Hz is not decimated. Decimation is a linear-phase FIR low-pass of ``20 q + 1``
  taps with its delay removed (:func:`scipy.signal.decimate`, ``ftype="fir"``), the same
  filter on every channel, so phases between channels are untouched.
* **Lag span** ``T = clip(15 / f_lo, 3 / f_lo, D / 20)`` s: 15 periods of the design
  frequency, so that a mode with 1 % damping has decayed to ``exp(−2π·0.01·15) ≈ 40 %`` of
  its correlation amplitude over the lags and the exponential window (which adds
  ``−ln(window_end) / T`` to every decay rate) stays comparable to the modal damping; never
  more than 1/20 of the record, so that every lag is an average over at least 20 lag spans.
  (A fixed cap of 4 s, as before, is 7.5 periods of a 1.9 Hz mode: the window then added
  several times the modal damping and the poles no longer stabilised.) The record must
  therefore hold at least ``60 / f_lo`` seconds (60 periods of the design frequency);
  shorter records are refused, not analysed with an unsound span.
* **SSI block rows** ``i = max(⌈fs′ / (2 f_lo)⌉, 30)`` (fs′ the decimated rate, and at most
  ``(n_lags − 1) / 2``): the usual rule ``i ≥ fs / (2 f_min)`` — the Hankel matrix spans
  half a period of the design frequency — and at least 30 block rows, so that with three
  references the Hankel matrix holds the 80 states of the default sweep.
* **FDD segment** ``clip(60 / f_lo, 8 / f_lo, D / 12)`` s: 60 periods of the design frequency
  (resolution ``f_lo / 60``, i.e. the half-power width of a mode with 0.8 % damping spans
  two lines), but at least 12 segments (≈ 23 with 50 % overlap) for the average.
* **References** are chosen (:func:`railmodal.oma.references.independent_references`) on a coarse
  spectrum with segments of 15 periods of ``f_lo``: coarse enough that each mode is one
  peak, not a cluster of noise ripples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from railmodal.errors import InputError

LAG_PERIODS = 15.0
"""Lag span in periods of the design frequency."""

MIN_LAG_PERIODS = 3.0
"""Shortest acceptable lag span in periods of the design frequency."""

RECORD_PER_LAG_SPAN = 20.0
"""The record must be at least this many lag spans long."""

FDD_PERIODS = 60.0
"""FDD segment length in periods of the design frequency."""

REFERENCE_PERIODS = 15.0
"""Segment of the coarse spectrum that chooses the references, in periods of ``f_lo``."""

FDD_MIN_SEGMENTS = 12.0
"""The record holds at least this many FDD segments (without overlap)."""


@dataclass(frozen=True)
class RecordPlan:
    """Parameters chosen from the record for one analysis.

    Parameters
    ----------
    design_frequency_hz : float
        ``f_lo`` in Hz: ``fmin`` or ``fmax / 10``.
    decimation : int
        Integer decimation factor ``q`` (1 = none).
    sample_rate_hz : float
        Rate after decimation, ``fs / q`` in Hz.
    n_lags : int
        Correlation lags at the decimated rate.
    ssi_block_rows : int
        Block rows of the SSI Hankel matrix (the analysis raises the lags to ``2 i + 1``
        when needed).
    fdd_segment_s : float
        Welch segment length for FDD in s.
    reference_segment_s : float
        Welch segment length in s of the coarse spectrum used to choose references.
    """

    design_frequency_hz: float
    decimation: int
    sample_rate_hz: float
    n_lags: int
    ssi_block_rows: int
    fdd_segment_s: float
    reference_segment_s: float

    @property
    def lag_span_s(self) -> float:
        """Duration of the lags in s."""
        return self.n_lags / self.sample_rate_hz


def plan_record(
    n_samples: int,
    sample_rate_hz: float,
    fmin_hz: float,
    fmax_hz: float,
    band_extension: float = 2.3,
    n_lags: int | None = None,
    decimate: bool = True,
) -> RecordPlan:
    """Choose decimation, lags, block rows and FDD segment from the record and band.

    Parameters
    ----------
    n_samples : int
        Samples per channel.
    sample_rate_hz : float
        Sample rate in Hz.
    fmin_hz, fmax_hz : float
        Band of interest in Hz (``0 ≤ fmin < fmax``).
    band_extension : float
        Factor (dimensionless, ≥ 1) by which the fitting band extends beyond ``fmax``.
    n_lags : int, optional
        Lags imposed by the user (at the *decimated* rate); checked, not chosen.
    decimate : bool
        Allow decimation.

    Returns
    -------
    RecordPlan
        The decimation factor, the lags (at the decimated rate), the SSI block rows and the
        FDD segment length chosen for the record and band.

    Raises
    ------
    InputError
        If the record is too short for the band (fewer than 60 periods of ``f_lo``), or
        ``n_lags`` does not fit the record.
    """
    duration = n_samples / sample_rate_hz
    f_lo = fmin_hz if fmin_hz > 0 else fmax_hz / 10.0
    needed = RECORD_PER_LAG_SPAN * MIN_LAG_PERIODS / f_lo
    if duration < needed and n_lags is None:
        raise InputError(
            f"record of {duration:.3g} s is too short for the band from {f_lo:.3g} Hz: "
            f"needs ≥ {needed:.3g} s ({RECORD_PER_LAG_SPAN * MIN_LAG_PERIODS:g} periods); "
            "raise --fmin or give a longer record",
            field="record",
        )
    q = 1
    if decimate:
        q = max(1, math.floor(sample_rate_hz / (2 * 1.25 * band_extension * fmax_hz)))
        q = min(q, max(1, n_samples // 4096))  # keep enough samples
    fs = sample_rate_hz / q
    n_dec = n_samples // q
    if n_lags is None:
        span = min(max(LAG_PERIODS / f_lo, MIN_LAG_PERIODS / f_lo), duration / RECORD_PER_LAG_SPAN)
        lags = max(64, round(span * fs))
    else:
        lags = int(n_lags)
    if not 8 <= lags <= n_dec // 2:
        raise InputError(
            f"{lags} lags do not fit a record of {n_dec} samples at {fs:g} Hz "
            f"(allowed 8..{n_dec // 2})",
            field="n_lags",
        )
    block_rows = int(min(max(30, math.ceil(fs / (2 * f_lo))), (lags - 1) // 2))
    segment = min(max(FDD_PERIODS / f_lo, 8.0 / f_lo), duration / FDD_MIN_SEGMENTS)
    reference = min(REFERENCE_PERIODS / f_lo, duration / FDD_MIN_SEGMENTS)
    return RecordPlan(
        float(f_lo), int(q), float(fs), int(lags), block_rows, float(segment), float(reference)
    )
