"""The paper's identification: FFT of each motion's acceleration and peak picking (P-P).

For every drop condition the sensor accelerations are turned into the bounce, pitch and
roll accelerations of each body (:func:`railmodal.vehicle.sensors.motion_accelerations`).
The free decay of each motion acceleration (from the moment the last wheel has dropped) is
Fourier transformed (flat window with an end taper, zero padding ×4) and its highest peak
in the band is located between bins (parabola through the log power of three bins). The
half-power (−3 dB) bandwidth gives a damping ratio, which the paper does not report.

**What the peak estimates.** A free decay that starts from a displacement with no velocity
— the step drop — has the acceleration transform ``A(s) = -x₀ ω_n² s / (s² + 2ζω_n s +
ω_n²)`` per mode, a mobility-type function whose magnitude peaks exactly at the
*undamped* natural frequency ``f_n`` and whose half-power bandwidth is exactly ``2ζ f_n``.
The damped natural frequency is then ``f_d = f_peak √(1 − ζ²)``, which this module reports
beside the raw peak. For the bogie modes with ζ ≈ 0.25–0.29 the raw peak lies 3–4 % above
``f_d`` (the paper's Table 3 compares the peaks with ``f_d``).

**Which condition gives which motion.** As in the paper, a motion type is identified from
the condition in which its acceleration spectrum peaks highest ("as the response function
of this motion-mode acceleration peaks in the corresponding excitation condition"); for the
bogie types, from the bogie frame whose spectrum peaks highest. Nothing in the
identification looks at the theoretical frequencies: they are only used afterwards to score
(:func:`score_motion_rows`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from railmodal.identify.fft_peaks import SpectrumPeaks, fft_peak_frequencies
from railmodal.modal import ModeSet
from railmodal.vehicle.sensors import MOTION_TYPES


def motion_type(name: str) -> str:
    """Return the Table 3 motion type of a body motion or a mode label.

    ``"front_bogie.pitch"`` → ``"bogie pitch"``; ``"bogies bounce, in-phase"`` →
    ``"bogie bounce"``; ``"equipment roll (2)"`` → ``"equipment roll"``.

    Parameters
    ----------
    name : str
        A body motion (``"<body>.<motion>"``) or a mode label.

    Returns
    -------
    str
        ``"<body> <motion>"`` with the body generic (``"bogie"`` for either bogie).
    """
    text = name.split(" (")[0].split(",")[0].replace(".", " ").replace("_", " ")
    words = text.split()
    motion = words[-1]
    body = "bogie" if any("bogie" in w for w in words[:-1]) else words[0]
    return f"{body} {motion}"


@dataclass(frozen=True)
class MotionPeak:
    """The spectral peak of one body motion's free-decay acceleration.

    Attributes
    ----------
    motion : str
        ``"<body>.<motion>"`` (e.g. ``"front_bogie.pitch"``).
    peak_frequency_hz : float
        Interpolated peak frequency (Hz): the paper's P-P value.
    damping_ratio : float or None
        Half-power estimate (–); None where the −3 dB points are not bracketed.
    damped_frequency_hz : float
        ``f_peak √(1 − ζ²)`` (Hz), the raw peak where ζ is unknown.
    magnitude : float
        Spectrum magnitude at the peak bin (m/s² · s or rad/s² · s).
    resolution_hz : float
        Bin spacing after zero padding (Hz).
    relative_level : float
        Peak magnitude over the largest of its body's three motions in the same record,
        rotations counted at the lever arm of the body's outermost sensor (–). Peaks under
        :data:`MIN_RELATIVE_LEVEL` are round-off or another motion's coupling and are not
        used.
    """

    motion: str
    peak_frequency_hz: float
    damping_ratio: float | None
    damped_frequency_hz: float
    magnitude: float
    resolution_hz: float
    relative_level: float = 1.0


def motion_peak(
    motion: str,
    signal: np.ndarray,
    sample_rate_hz: float,
    *,
    fmin_hz: float = 0.3,
    fmax_hz: float = 20.0,
    zero_padding: int = 4,
) -> tuple[MotionPeak | None, SpectrumPeaks | None]:
    """The highest spectral peak of one motion acceleration (module docstring).

    Parameters
    ----------
    motion : str
        Name to carry (``"<body>.<motion>"``).
    signal : numpy.ndarray
        Free-decay acceleration (T,), m/s² or rad/s², starting at the free decay.
    sample_rate_hz : float
        Hz.
    fmin_hz, fmax_hz : float
        Search band in Hz.
    zero_padding : int
        FFT length as a multiple of the record length.

    Returns
    -------
    (MotionPeak or None, SpectrumPeaks or None)
        None when the signal is zero or has no peak in the band.
    """
    signal = np.asarray(signal, dtype=float)
    if signal.size < 16 or not np.any(signal):
        return None, None
    peaks = fft_peak_frequencies(
        signal,
        sample_rate_hz,
        fmin_hz=fmin_hz,
        fmax_hz=fmax_hz,
        zero_padding=zero_padding,
        max_peaks=1,
    )
    if not len(peaks):
        return None, peaks
    f_peak = float(peaks.frequency_hz[0])
    zeta = float(peaks.half_power_damping_ratio[0])
    zeta_value = zeta if math.isfinite(zeta) and 0 < zeta < 1 else None
    f_d = f_peak * math.sqrt(1 - zeta_value**2) if zeta_value is not None else f_peak
    magnitude = float(peaks.spectrum.magnitude[0, peaks.bin_index[0]])
    return MotionPeak(
        motion, f_peak, zeta_value, f_d, magnitude, peaks.spectrum.resolution_hz
    ), peaks


MIN_RELATIVE_LEVEL = 0.01
"""Smallest relative level (–) of a motion's peak for it to count (see MotionPeak)."""


def condition_motion_peaks(
    motions: Mapping[str, np.ndarray],
    sample_rate_hz: float,
    first_sample: int,
    lever_arms_m: Mapping[str, tuple[float, float]] | None = None,
    *,
    fmin_hz: float = 0.3,
    fmax_hz: float = 20.0,
) -> dict[str, MotionPeak]:
    """Find the :func:`motion_peak` of every body motion from ``first_sample`` on.

    Motions whose peak is under :data:`MIN_RELATIVE_LEVEL` of their body's largest are
    left out.

    Parameters
    ----------
    motions : mapping of str to numpy.ndarray
        ``"<body>.<motion>"`` → acceleration (T,).
    sample_rate_hz : float
        Hz.
    first_sample : int
        Index where the free decay starts.
    lever_arms_m : mapping of str to (float, float), optional
        Per body, the largest |x| and |y| of its sensors (m), to compare rotations with
        bounce; default 1 m.
    fmin_hz, fmax_hz : float
        Band searched for the peak (Hz), passed to :func:`motion_peak`.

    Returns
    -------
    dict of str to MotionPeak
        Motion name → its peak (frequency in Hz, damping ratio, level).
    """
    import scipy.signal

    names = list(motions)
    if not names:
        return {}
    data = np.vstack([np.asarray(motions[n], dtype=float)[first_sample:] for n in names])
    rate = float(sample_rate_hz)
    fmax = float(fmax_hz)
    factor = int(rate // (5 * fmax))
    if factor >= 2 and data.shape[1] > 64 * factor:
        # Polyphase FIR low-pass and decimation (linear phase, delay compensated): the
        # FFT of the band of interest at a fraction of the cost; no effect on the peaks.
        data = scipy.signal.resample_poly(data, 1, factor, axis=1)
        rate /= factor
    found = {}
    for name, signal in zip(names, data, strict=True):
        peak, _ = motion_peak(name, signal, rate, fmin_hz=fmin_hz, fmax_hz=fmax_hz)
        if peak is not None:
            found[name] = peak
    arms = lever_arms_m or {}

    def scaled(peak: MotionPeak) -> float:
        body, motion = peak.motion.split(".")
        lx, ly = arms.get(body, (1.0, 1.0))
        return peak.magnitude * {"bounce": 1.0, "pitch": lx, "roll": ly}[motion]

    out = {}
    for name, peak in found.items():
        body = name.split(".")[0]
        top = max(scaled(p) for n, p in found.items() if n.split(".")[0] == body)
        level = scaled(peak) / top if top > 0 else 0.0
        if level >= MIN_RELATIVE_LEVEL:
            out[name] = replace(peak, relative_level=level)
    return out


@dataclass(frozen=True)
class MotionRow:
    """One row of the per-motion identification table (the paper's Table 3).

    Attributes
    ----------
    motion_type : str
        One of :data:`railmodal.vehicle.sensors.MOTION_TYPES`.
    condition : str or None
        Condition it was identified from (None: no peak in any condition).
    body : str or None
        Body whose motion gave the peak (e.g. ``"front_bogie"``).
    peak_frequency_hz, damping_ratio, damped_frequency_hz, magnitude, relative_level :
        see MotionPeak.
    era_frequency_hz, era_damping_ratio : float or None
        ERA's damped frequency (Hz) and damping ratio of the pole of this motion type in the
        same condition (labelled from its own shape, nearest to the FFT estimate; None when
        it differs from that estimate by more than :data:`ERA_FFT_CONSISTENCY`).
    era_label : str or None
        That pole's label.
    era_condition : str or None
        Condition of the ERA pole (another one when the FFT's condition has none).
    theory_label : str or None
        Theoretical mode it is scored against (filled by :func:`score_motion_rows`).
    theory_damped_frequency_hz, theory_frequency_hz, theory_damping_ratio : float or None
        Its ``f_d`` (Hz), ``f_n`` (Hz) and ζ.
    error_percent : float or None
        ``100 (f_d,FFT − f_d) / f_d``.
    peak_error_percent : float or None
        ``100 (f_peak − f_d) / f_d``: the raw P-P value against ``f_d``, as the paper does.
    era_error_percent : float or None
        ``100 (f_d,ERA − f_d) / f_d``.
    era_damping_error_percent : float or None
        ``100 (ζ_ERA − ζ) / ζ``.
    """

    motion_type: str
    condition: str | None = None
    body: str | None = None
    peak_frequency_hz: float | None = None
    damping_ratio: float | None = None
    damped_frequency_hz: float | None = None
    magnitude: float | None = None
    relative_level: float | None = None
    era_frequency_hz: float | None = None
    era_damping_ratio: float | None = None
    era_label: str | None = None
    era_condition: str | None = None
    theory_label: str | None = None
    theory_damped_frequency_hz: float | None = None
    theory_frequency_hz: float | None = None
    theory_damping_ratio: float | None = None
    error_percent: float | None = None
    peak_error_percent: float | None = None
    era_error_percent: float | None = None
    era_damping_error_percent: float | None = None

    def to_dict(self) -> dict:
        """Return the row as a JSON-ready dict.

        Returns
        -------
        dict
            Every field by name (frequencies in Hz, errors in %).
        """
        from dataclasses import asdict

        return asdict(self)


ERA_FFT_CONSISTENCY = 0.10
"""Largest relative difference between the ERA pole and the FFT estimate of one motion
for the ERA value to be tabulated (both come from the same record; the theory is not
involved)."""


def select_motion_rows(
    peaks_by_condition: Mapping[str, Mapping[str, MotionPeak]],
    era_by_condition: Mapping[str, ModeSet | None] | None = None,
) -> list[MotionRow]:
    """One row per motion type: the condition and body whose spectrum peaks highest.

    Parameters
    ----------
    peaks_by_condition : mapping
        Condition name → (``"<body>.<motion>"`` → MotionPeak).
    era_by_condition : mapping, optional
        Condition name → ERA modes whose labels come from their own shapes
        (:func:`railmodal.vehicle.drop_analysis.label_identified_modes`).

    Returns
    -------
    list of MotionRow
        In :data:`MOTION_TYPES` order; a row without a condition where no condition
        shows the motion.
    """
    rows = []
    for kind in MOTION_TYPES:
        best: tuple[str, MotionPeak] | None = None
        for condition, peaks in peaks_by_condition.items():
            for name, peak in peaks.items():
                if motion_type(name) != kind:
                    continue
                if best is None or peak.magnitude > best[1].magnitude:
                    best = (condition, peak)
        if best is None:
            rows.append(MotionRow(kind))
            continue
        condition, peak = best
        row = MotionRow(
            kind,
            condition,
            peak.motion.split(".")[0],
            peak.peak_frequency_hz,
            peak.damping_ratio,
            peak.damped_frequency_hz,
            peak.magnitude,
            peak.relative_level,
        )
        era_sets = era_by_condition or {}
        era = era_sets.get(condition)
        same = [m for m in era if motion_type(m.label) == kind] if era is not None else []
        era_condition = condition
        if same:
            pole = min(same, key=lambda m: abs(m.damped_frequency_hz - peak.damped_frequency_hz))
        else:  # not in that condition's ERA modes: the strongest such pole of any condition
            others = [
                (m.extra.get("energy_share", 0.0), name, m)
                for name, modes in era_sets.items()
                if modes is not None
                for m in modes
                if motion_type(m.label) == kind
            ]
            pole = None
            if others:
                _, era_condition, pole = max(others, key=lambda item: item[0])
        if (
            pole is not None
            and abs(pole.damped_frequency_hz / peak.damped_frequency_hz - 1) > ERA_FFT_CONSISTENCY
        ):
            pole = None  # the two identifications disagree: no ERA value for this motion
        if pole is not None:
            row = replace(
                row,
                era_frequency_hz=pole.damped_frequency_hz,
                era_damping_ratio=pole.damping_ratio,
                era_label=pole.label,
                era_condition=era_condition,
            )
        rows.append(row)
    return rows


def _percent(value: float | None, reference: float | None) -> float | None:
    if value is None or not reference:
        return None
    return 100.0 * (value - reference) / reference


def score_motion_rows(rows: Sequence[MotionRow], theory: ModeSet) -> list[MotionRow]:
    """Score each row against the eigen solution (scoring only).

    A row is scored against the theoretical mode with ERA's label if ERA found one with a
    label the theory has, else against the theoretical mode of the same motion type whose
    damped frequency is nearest the FFT estimate.

    Parameters
    ----------
    rows : sequence of MotionRow
        Identified rows (:func:`select_motion_rows`).
    theory : ModeSet
        The model's damped modes.

    Returns
    -------
    list of MotionRow
        The rows with the ``theory_*`` and ``*_error_percent`` fields filled in.
    """
    out = []
    by_label = {m.label: m for m in theory}
    for row in rows:
        if row.condition is None or row.damped_frequency_hz is None:  # no FFT peak
            out.append(row)
            continue
        row_hz = row.damped_frequency_hz
        candidates = [
            m for m in theory if motion_type(m.label) == row.motion_type and not m.overdamped
        ]
        if not candidates:
            out.append(row)
            continue
        mode = by_label.get(row.era_label) if row.era_label else None
        if mode is None or motion_type(mode.label) != row.motion_type:
            mode = min(candidates, key=lambda m: abs(m.damped_frequency_hz - row_hz))
        zeta_err = None
        if row.era_damping_ratio is not None and mode.damping_ratio:
            zeta_err = 100 * (row.era_damping_ratio - mode.damping_ratio) / mode.damping_ratio
        out.append(
            replace(
                row,
                theory_label=mode.label,
                theory_damped_frequency_hz=mode.damped_frequency_hz,
                theory_frequency_hz=mode.frequency_hz,
                theory_damping_ratio=mode.damping_ratio,
                error_percent=_percent(row.damped_frequency_hz, mode.damped_frequency_hz),
                peak_error_percent=_percent(row.peak_frequency_hz, mode.damped_frequency_hz),
                era_error_percent=_percent(row.era_frequency_hz, mode.damped_frequency_hz),
                era_damping_error_percent=zeta_err,
            )
        )
    return out
