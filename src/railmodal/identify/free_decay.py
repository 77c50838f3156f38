"""Free-decay identification front: both methods on one recording window.

:func:`identify_free_decay` takes a :class:`~railmodal.recording.Recording` (or a samples
array with its rate), skips the impact transient (``start_s``), and runs

- the drop-test paper's method, FFT peak picking
  (:func:`railmodal.identify.fft_peaks.fft_peak_frequencies`): damped frequencies only;
- the parametric method, ERA with stabilization and least-squares refinement
  (:func:`railmodal.identify.era.era_free_decay`): damped frequency, damping ratio
  and complex shape per mode.

:func:`compare_with_reference` pairs both with reference modes (e.g. the eigen solution
of a vehicle model) and gives the errors in percent, the layout of the paper's Table 3
extended with damping.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from railmodal.errors import InputError
from railmodal.identify.era import EraResult, EraSettings, era_free_decay
from railmodal.identify.fft_peaks import SpectrumPeaks, fft_peak_frequencies
from railmodal.modal import ModeSet
from railmodal.progress import ProgressCallback
from railmodal.quality import DecayTest, QualityFinding, decay_test, gate_channels
from railmodal.recording import Recording


@dataclass(frozen=True, eq=False)
class FreeDecayIdentification:
    """Both identifications of one free-decay window.

    Parameters
    ----------
    parametric : ModeSet
        Modes from ERA (coordinates: channel names), increasing damped frequency.
    fft : SpectrumPeaks
        Peaks of the combined FFT spectrum (damped frequency estimates).
    era : EraResult
        The full ERA result (stabilization data, analysis rates, fit residuals).
    channel_names : tuple of str
        Channels analysed, in row order.
    sample_rate_hz : float
        Sampling rate of the input in Hz.
    start_s : float
        Start of the analysed window, in s on the input's time axis.
    stop_s : float
        End of the analysed window in s (same axis).
    settings : dict
        Options used by each method.
    findings : tuple of QualityFinding
        What the quality gate found (excluded channels and warnings).
    decay : DecayTest or None
        The free-decay test of the window (None without the gate).
    """

    parametric: ModeSet
    fft: SpectrumPeaks
    era: EraResult
    channel_names: tuple[str, ...]
    sample_rate_hz: float
    start_s: float
    stop_s: float
    settings: dict[str, Any] = field(default_factory=dict)
    findings: tuple[QualityFinding, ...] = ()
    decay: DecayTest | None = None

    def modes_table(self) -> list[dict[str, Any]]:
        """Return one row per identified mode and method (JSON-ready).

        Returns
        -------
        list of dict
            ERA rows first, then FFT rows, each in increasing frequency. Keys: ``method``
            (``"era"`` or ``"fft-peak"``), ``damped_frequency_hz`` (Hz), ``frequency_hz``
            (undamped, Hz; None for FFT), ``damping_ratio`` (ERA; half-power estimate or
            None for FFT), ``damped_frequency_std_hz`` (Hz), ``damping_ratio_std``,
            ``energy_share`` (ERA: energy of the mode alone over that of the band's
            RMS-scaled signals; can exceed 1 for close modes that partly cancel) or
            ``relative_power`` (FFT: combined power at the peak over the in-band maximum).
        """
        rows: list[dict[str, Any]] = []
        for mode in self.parametric:
            rows.append(
                {
                    "method": "era",
                    "damped_frequency_hz": float(mode.damped_frequency_hz or 0.0),
                    "frequency_hz": float(mode.frequency_hz),
                    "damping_ratio": float(mode.damping_ratio),
                    "damped_frequency_std_hz": _none_if_nan(
                        mode.extra.get("damped_frequency_std_hz")
                    ),
                    "damping_ratio_std": _none_if_nan(mode.extra.get("damping_ratio_std")),
                    "energy_share": float(mode.extra.get("energy_share", math.nan)),
                }
            )
        for index, frequency in enumerate(self.fft.frequency_hz):
            rows.append(
                {
                    "method": "fft-peak",
                    "damped_frequency_hz": float(frequency),
                    "frequency_hz": None,
                    "damping_ratio": _none_if_nan(self.fft.half_power_damping_ratio[index]),
                    "relative_power": float(self.fft.relative_power[index]),
                }
            )
        return rows

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready summary of the identification.

        Returns
        -------
        dict
            ``sample_rate_hz`` (Hz), ``start_s`` and ``stop_s`` (s), ``channels``,
            ``settings``, ``quality`` (the quality findings), ``decay_test``, ``modes``
            (:meth:`modes_table`) and ``era_modes`` (the ERA mode set, shapes as mapping
            channel → [re, im]).
        """
        return {
            "sample_rate_hz": self.sample_rate_hz,
            "start_s": self.start_s,
            "stop_s": self.stop_s,
            "channels": list(self.channel_names),
            "settings": self.settings,
            "quality": [asdict(f) for f in self.findings],
            "decay_test": None if self.decay is None else asdict(self.decay),
            "modes": self.modes_table(),
            "era_modes": self.parametric.to_dict(),
        }


@dataclass(frozen=True)
class ModeComparison:
    """A reference mode beside its identified values (one row of a Table-3-like table).

    Parameters
    ----------
    label : str
        Reference mode label.
    theoretical_damped_frequency_hz : float
        Reference damped natural frequency in Hz.
    theoretical_damping_ratio : float
        Reference damping ratio.
    parametric_damped_frequency_hz, parametric_damping_ratio : float or None
        Paired ERA values (Hz, dimensionless), None if no ERA mode was close enough.
    parametric_error_percent : float or None
        ``100 (f_identified / f_reference − 1)`` for ERA.
    damping_error_percent : float or None
        ``100 (ζ_identified / ζ_reference − 1)`` for ERA.
    fft_damped_frequency_hz : float or None
        Paired FFT peak in Hz.
    fft_error_percent : float or None
        Its relative error in percent.
    """

    label: str
    theoretical_damped_frequency_hz: float
    theoretical_damping_ratio: float
    parametric_damped_frequency_hz: float | None
    parametric_damping_ratio: float | None
    parametric_error_percent: float | None
    damping_error_percent: float | None
    fft_damped_frequency_hz: float | None
    fft_error_percent: float | None

    def to_dict(self) -> dict[str, Any]:
        """Return the fields as a plain dict.

        Returns
        -------
        dict
            Field name → value (frequencies in Hz, errors in percent).
        """
        return asdict(self)


def identify_free_decay(
    source: Recording | ArrayLike,
    sample_rate_hz: float | None = None,
    *,
    channels: Sequence[str | int] | None = None,
    start_s: float | None = None,
    stop_s: float | None = None,
    fmin_hz: float = 0.3,
    fmax_hz: float = 20.0,
    fft_options: Mapping[str, Any] | None = None,
    era_settings: EraSettings | None = None,
    progress: ProgressCallback | None = None,
    quality_gate: bool = True,
    source_name: str | None = None,
) -> FreeDecayIdentification:
    """Identify the modes of a free decay with FFT peak picking and with ERA.

    Parameters
    ----------
    source : Recording or array_like
        A recording, or samples ``(n_channels, n_samples)`` (then ``sample_rate_hz`` is
        required), e.g. accelerations in m/s².
    sample_rate_hz : float, optional
        Sampling rate in Hz for an array ``source``.
    channels : sequence of str or int, optional
        Channels to use (names or 0-based indices); default all.
    start_s : float, optional
        Start of the free decay in s on the source's time axis (a recording's
        ``time_s``; 0 at the first sample of an array). Default: the first sample. Put it
        after the impact (for a drop: after the wheels have landed).
    stop_s : float, optional
        End of the window in s on the same axis; default the end.
    fmin_hz, fmax_hz : float
        Band searched by both methods in Hz (default 0.3–20 Hz).
    fft_options : mapping, optional
        Extra keyword arguments of :func:`~railmodal.identify.fft_peaks.fft_peak_frequencies`.
    era_settings : EraSettings, optional
        ERA settings (:class:`~railmodal.identify.era.EraSettings`); its window and band
        are replaced by ``start_s``, ``stop_s``, ``fmin_hz`` and ``fmax_hz`` above.
    progress : ProgressCallback, optional
        Passed to ERA.
    quality_gate : bool
        Check the window first (:mod:`railmodal.quality`): dead, NaN, clipped and duplicated
        channels are left out (the findings are in the result), and a window that holds
        no usable channel, is too short for ``fmin_hz``, or whose band energy does not
        fall significantly over time (stationary noise, not a free decay) is refused.
    source_name : str, optional
        File named in a refusal.

    Returns
    -------
    FreeDecayIdentification
        The FFT peaks and ERA modes of the window, with the window (s), sampling rate
        (Hz), channels, settings and quality findings.

    Raises
    ------
    InputError
        Bad window or band, or a refusal of the quality gate.
    """
    if not (math.isfinite(fmin_hz) and fmin_hz >= 0):
        raise InputError(f"expected a frequency ≥ 0 Hz, got {fmin_hz:g}", field="fmin_hz")
    if not (math.isfinite(fmax_hz) and fmax_hz > fmin_hz):
        raise InputError(
            f"expected a frequency above fmin_hz = {fmin_hz:g} Hz, got {fmax_hz:g}", field="fmax_hz"
        )
    recording = _as_recording(source, sample_rate_hz)
    if channels:
        recording = recording.select(list(channels))
    rate = recording.sample_rate_hz
    first_time = recording.start_time_s
    start = first_time if start_s is None else float(start_s)
    stop = first_time + recording.duration_s if stop_s is None else float(stop_s)
    if not (first_time <= start < stop <= first_time + recording.duration_s + 0.5 / rate):
        raise InputError(
            f"window {start:g}–{stop:g} s is not inside the recording "
            f"({first_time:g}–{first_time + recording.duration_s:g} s)",
            field="start_s",
        )
    offset_start = start - first_time
    offset_stop = None if stop_s is None else stop - first_time
    first = round(offset_start * rate)
    last = recording.n_samples if offset_stop is None else round(offset_stop * rate)
    gate = None
    decay = None
    if quality_gate:
        window = Recording(
            data=recording.data[:, first:last],
            sample_rate_hz=rate,
            channels=recording.channels,
            start_time_s=start,
        )
        gate = gate_channels(window, fmin_hz=fmin_hz, source=source_name)
        if len(gate.usable) < recording.n_channels:
            recording = recording.select(list(gate.usable))
        decay = decay_test(recording.data[:, first:last], rate, fmin_hz, min(fmax_hz, rate / 2))
        if not decay.significant:
            ratio = "n/a" if math.isnan(decay.energy_ratio) else f"{decay.energy_ratio:.3g}"
            raise InputError(
                f"no free decay in {fmin_hz:g}–{fmax_hz:g} Hz: the band energy does not fall "
                f"over the window (fitted first/last segment energy ratio {ratio}, t = "
                f"{decay.t_statistic:.3g}, needs < {decay.threshold:.3g}); no mode can be told "
                "from the noise (for ambient vibration use `railmodal oma`)",
                source=source_name,
            )
    era = era_free_decay(
        recording.data,
        rate,
        era_settings,
        channel_names=recording.channel_names,
        start_s=offset_start,
        stop_s=offset_stop,
        fmin_hz=fmin_hz,
        fmax_hz=fmax_hz,
        progress=progress,
    )
    fft = fft_peak_frequencies(
        recording.data[:, first:last],
        rate,
        fmin_hz=fmin_hz,
        fmax_hz=min(fmax_hz, rate / 2),
        **dict(fft_options or {}),
    )
    return FreeDecayIdentification(
        parametric=era.modes,
        fft=fft,
        era=era,
        channel_names=tuple(recording.channel_names),
        sample_rate_hz=rate,
        start_s=start,
        stop_s=stop,
        settings={"era": era.settings, "fft": fft.settings},
        findings=() if gate is None else gate.findings,
        decay=decay,
    )


def compare_with_reference(
    identification: FreeDecayIdentification,
    reference: ModeSet,
    max_relative_deviation: float = 0.15,
) -> list[ModeComparison]:
    """Pair identified modes with reference modes by damped frequency.

    Each reference mode is paired with at most one ERA mode and one FFT peak, and each
    identified value with at most one reference mode: pairs are formed greedily in order
    of increasing relative frequency deviation, up to ``max_relative_deviation``.
    Overdamped reference modes (no damped frequency) are skipped.

    Parameters
    ----------
    identification : FreeDecayIdentification
        The identified modes (ERA and FFT peaks) to pair.
    reference : ModeSet
        Reference modes (``damped_frequency_hz`` and ``damping_ratio`` are used).
    max_relative_deviation : float
        Largest accepted ``|f_identified / f_reference − 1|`` (default 0.15).

    Returns
    -------
    list of ModeComparison
        In the order of ``reference``.
    """
    ref_modes = [m for m in reference if not m.overdamped and (m.damped_frequency_hz or 0) > 0]
    ref_freq = np.array([m.damped_frequency_hz for m in ref_modes], dtype=float)
    era_freq = identification.parametric.damped_frequencies_hz
    fft_freq = identification.fft.frequency_hz
    era_pair = _greedy_pairs(ref_freq, era_freq, max_relative_deviation)
    fft_pair = _greedy_pairs(ref_freq, fft_freq, max_relative_deviation)
    rows = []
    for index, mode in enumerate(ref_modes):
        f_ref = float(ref_freq[index])
        era_index = era_pair.get(index)
        fft_index = fft_pair.get(index)
        era_mode = None if era_index is None else identification.parametric[era_index]
        f_era = None if era_mode is None else float(era_mode.damped_frequency_hz)
        z_era = None if era_mode is None else float(era_mode.damping_ratio)
        f_fft = None if fft_index is None else float(fft_freq[fft_index])
        rows.append(
            ModeComparison(
                label=mode.label,
                theoretical_damped_frequency_hz=f_ref,
                theoretical_damping_ratio=float(mode.damping_ratio),
                parametric_damped_frequency_hz=f_era,
                parametric_damping_ratio=z_era,
                parametric_error_percent=None if f_era is None else 100 * (f_era / f_ref - 1),
                damping_error_percent=(
                    None
                    if z_era is None or mode.damping_ratio == 0
                    else 100 * (z_era / mode.damping_ratio - 1)
                ),
                fft_damped_frequency_hz=f_fft,
                fft_error_percent=None if f_fft is None else 100 * (f_fft / f_ref - 1),
            )
        )
    return rows


def _greedy_pairs(reference: np.ndarray, found: np.ndarray, limit: float) -> dict[int, int]:
    if reference.size == 0 or found.size == 0:
        return {}
    deviation = np.abs(found[None, :] / reference[:, None] - 1.0)
    pairs: dict[int, int] = {}
    used: set[int] = set()
    for flat in np.argsort(deviation, axis=None):
        i, j = np.unravel_index(flat, deviation.shape)
        if deviation[i, j] > limit:
            break
        if int(i) in pairs or int(j) in used:
            continue
        pairs[int(i)] = int(j)
        used.add(int(j))
    return pairs


def _as_recording(source: Recording | ArrayLike, sample_rate_hz: float | None) -> Recording:
    if isinstance(source, Recording):
        if sample_rate_hz is not None and float(sample_rate_hz) != source.sample_rate_hz:
            raise InputError(
                f"given {sample_rate_hz} Hz but the recording has {source.sample_rate_hz} Hz",
                field="sample_rate_hz",
            )
        return source
    if sample_rate_hz is None:
        raise InputError(
            "is required when the samples are given as an array", field="sample_rate_hz"
        )
    return Recording(data=np.asarray(source, dtype=float), sample_rate_hz=sample_rate_hz)


def _none_if_nan(value: Any) -> float | None:
    if value is None:
        return None
    number = float(value)
    return None if math.isnan(number) else number
