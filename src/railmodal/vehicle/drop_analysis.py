"""A whole drop-test study: simulate each condition, split its energy over the modes (MEM)
and identify the damped natural frequencies from the free decay, against the eigen
solution (the paper's Table 3, with damping added).

For each condition the result lists the modes it *excites* — those holding at least
``excitation_threshold`` of the modal energy in the initial window (the first
``initial_window_s`` after the drop) or in the rest of the decay — the mode dominating the
decay after the initial window, and for each excited mode the identified damped frequency
by the FFT peak-picking method and by ERA, with errors in percent.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from railmodal.identify.fft_peaks import SpectrumPeaks
from railmodal.modal import Mode, ModeSet, mac_matrix
from railmodal.progress import ProgressCallback, report
from railmodal.vehicle.droptest import (
    DropCondition,
    DropResponse,
    DropSettings,
    SensorPoint,
    sensor_matrix,
    simulate_drop,
)
from railmodal.vehicle.energy import ModalEnergy, motion_mode_energy
from railmodal.vehicle.model import VehicleModel
from railmodal.vehicle.modes import VehicleModes, vehicle_modes


@dataclass(frozen=True)
class IdentifiedMode:
    """One row of the identification table.

    Attributes
    ----------
    label : str
        Theoretical mode label.
    method : str
        ``"fft"`` (peak picking) or ``"era"`` (eigensystem realization).
    theoretical_damped_frequency_hz, theoretical_damping_ratio : float
        From the eigen solution (Hz, –).
    identified_damped_frequency_hz : float or None
        Identified value in Hz; None when the method found no matching peak/pole.
    identified_damping_ratio : float or None
        Identified damping ratio (ERA; FFT gives the half-power estimate where bracketed).
    error_percent : float or None
        ``100 (f_id - f_th) / f_th``.
    damping_error_percent : float or None
        ``100 (ζ_id - ζ_th) / ζ_th``.
    mac : float or None
        MAC between the identified and theoretical sensor shapes (ERA only).
    """

    label: str
    method: str
    theoretical_damped_frequency_hz: float
    theoretical_damping_ratio: float
    identified_damped_frequency_hz: float | None
    identified_damping_ratio: float | None
    error_percent: float | None
    damping_error_percent: float | None
    mac: float | None = None


@dataclass(frozen=True, eq=False)
class ConditionAnalysis:
    """Everything computed for one drop condition.

    Attributes
    ----------
    condition : DropCondition
    response : DropResponse
    energy : ModalEnergy
    shares_initial, shares_decay, shares_total : dict of str to float
        Energy shares (0–1) per mode label in the initial window, after it, and overall.
    excited : tuple of str
        Labels of the modes above the excitation threshold in either window.
    dominant_decay : str
        The mode with the largest share after the initial window.
    identified : tuple of IdentifiedMode
        For every excited mode, one row per method.
    era_modes : ModeSet or None
        All ERA modes (coordinates = sensor names).
    spectrum_peaks : SpectrumPeaks or None
        The FFT peak picking (combined spectrum and peaks).
    """

    condition: DropCondition
    response: DropResponse
    energy: ModalEnergy
    shares_initial: dict[str, float]
    shares_decay: dict[str, float]
    shares_total: dict[str, float]
    excited: tuple[str, ...]
    dominant_decay: str
    identified: tuple[IdentifiedMode, ...]
    era_modes: ModeSet | None = field(default=None, repr=False)
    spectrum_peaks: SpectrumPeaks | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        """JSON-ready summary (no time histories)."""
        return {
            "condition": self.condition.name,
            "description": self.condition.description,
            "wheels": list(self.condition.wheels),
            "energy_shares": {
                "initial_window": self.shares_initial,
                "after_initial_window": self.shares_decay,
                "whole_record": self.shares_total,
            },
            "excited_modes": list(self.excited),
            "dominant_mode_after_initial_window": self.dominant_decay,
            "identified_modes": [
                {
                    "label": row.label,
                    "method": row.method,
                    "theoretical_damped_frequency_hz": row.theoretical_damped_frequency_hz,
                    "identified_damped_frequency_hz": row.identified_damped_frequency_hz,
                    "error_percent": row.error_percent,
                    "theoretical_damping_ratio": row.theoretical_damping_ratio,
                    "damping_ratio": row.identified_damping_ratio,
                    "damping_error_percent": row.damping_error_percent,
                    "mac": row.mac,
                }
                for row in self.identified
            ],
        }


@dataclass(frozen=True, eq=False)
class DropStudy:
    """Result of :func:`drop_study`: the eigen solution and every condition's analysis."""

    model: VehicleModel
    modes: VehicleModes
    settings: DropSettings
    conditions: tuple[ConditionAnalysis, ...]
    initial_window_s: float
    excitation_threshold: float

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        from dataclasses import asdict

        return {
            "vehicle": self.model.parameters.name,
            "settings": asdict(self.settings),
            "initial_window_s": self.initial_window_s,
            "excitation_threshold": self.excitation_threshold,
            "theoretical_modes": [
                {
                    "label": m.label,
                    "frequency_hz": m.frequency_hz,
                    "damped_frequency_hz": m.damped_frequency_hz,
                    "damping_ratio": m.damping_ratio,
                    "overdamped": m.overdamped,
                }
                for m in self.modes.damped
            ],
            "conditions": [c.to_dict() for c in self.conditions],
        }


def free_decay_start_s(response: DropResponse) -> float:
    """Time (s) after which the wheel inputs are constant: the free decay begins."""
    moving = np.any(np.diff(response.wheels.displacement_m, axis=0) != 0, axis=1)
    if not moving.any():
        return float(response.time_s[0])
    last = np.flatnonzero(moving)[-1] + 1
    return float(response.time_s[last])


def _percent(value: float | None, reference: float) -> float | None:
    if value is None or reference == 0:
        return None
    return 100.0 * (value - reference) / reference


def identify_condition(
    response: DropResponse,
    modes: VehicleModes,
    model: VehicleModel,
    excited: Sequence[str],
    fmax_hz: float = 20.0,
    match_tolerance: float = 0.15,
    refine: bool = False,
) -> tuple[tuple[IdentifiedMode, ...], ModeSet, SpectrumPeaks]:
    """Identify the damped frequencies of ``excited`` modes from the sensor accelerations.

    Identified poles/peaks are paired with theoretical modes by damped frequency (within
    ``match_tolerance``, relative) and, for ERA, by MAC with the theoretical sensor shapes
    (``S φ``); each identified pole is used at most once. ``refine`` adds ERA's nonlinear
    least-squares refinement; it is off by default because on near-repeated pairs (the two
    bogies' bounce modes, 0.05 % apart) it can split the pair apart, while the plain ERA
    poles are already at the integrator's own period error on simulated decays.
    """
    from railmodal.identify.fft_peaks import fft_peak_frequencies
    from railmodal.identify.parametric import era_free_decay

    fs = 1.0 / response.settings.dt_s
    start = free_decay_start_s(response) - response.time_s[0]
    data = response.sensor_acceleration_m_s2.T
    first = round(start * fs)
    theory = {m.label: m for m in modes.damped}
    targets = [theory[label] for label in excited if not theory[label].overdamped]
    sensors = sensor_matrix(model, list(response.sensors))

    era = era_free_decay(data, fs, channel_names=response.sensor_names, start_s=start,
                         fmax_hz=fmax_hz, refine=refine).modes
    peaks = fft_peak_frequencies(data[:, first:], fs, fmax_hz=fmax_hz)
    rows: list[IdentifiedMode] = []

    era_used: set[int] = set()
    for mode in sorted(targets, key=lambda m: -(m.dominant_share or 0)):
        theoretical_shape = sensors @ mode.shape
        best, best_score, best_mac = None, -np.inf, None
        for j, candidate in enumerate(era):
            if j in era_used:
                continue
            deviation = abs(candidate.damped_frequency_hz / mode.damped_frequency_hz - 1)
            if deviation > match_tolerance:
                continue
            mac = float(mac_matrix(theoretical_shape, candidate.shape)[0, 0])
            score = mac - deviation / match_tolerance
            if score > best_score:
                best, best_score, best_mac = j, score, mac
        found: Mode | None = era[best] if best is not None else None
        if best is not None:
            era_used.add(best)
        rows.append(IdentifiedMode(
            label=mode.label, method="era",
            theoretical_damped_frequency_hz=mode.damped_frequency_hz,
            theoretical_damping_ratio=mode.damping_ratio,
            identified_damped_frequency_hz=None if found is None else found.damped_frequency_hz,
            identified_damping_ratio=None if found is None else found.damping_ratio,
            error_percent=None if found is None else _percent(found.damped_frequency_hz,
                                                              mode.damped_frequency_hz),
            damping_error_percent=None if found is None else _percent(found.damping_ratio,
                                                                      mode.damping_ratio),
            mac=best_mac,
        ))

    fft_used: set[int] = set()
    for mode in sorted(targets, key=lambda m: -(m.dominant_share or 0)):
        candidates = [
            (abs(f / mode.damped_frequency_hz - 1), j)
            for j, f in enumerate(peaks.frequency_hz)
            if j not in fft_used and abs(f / mode.damped_frequency_hz - 1) <= match_tolerance
        ]
        if candidates:
            _, j = min(candidates)
            fft_used.add(j)
            f_id = float(peaks.frequency_hz[j])
            zeta = float(peaks.half_power_damping_ratio[j])
            zeta_id = zeta if np.isfinite(zeta) else None
        else:
            f_id, zeta_id = None, None
        rows.append(IdentifiedMode(
            label=mode.label, method="fft",
            theoretical_damped_frequency_hz=mode.damped_frequency_hz,
            theoretical_damping_ratio=mode.damping_ratio,
            identified_damped_frequency_hz=f_id,
            identified_damping_ratio=zeta_id,
            error_percent=_percent(f_id, mode.damped_frequency_hz),
            damping_error_percent=_percent(zeta_id, mode.damping_ratio),
        ))
    order = {label: i for i, label in enumerate(excited)}
    rows.sort(key=lambda r: (order[r.label], r.method))
    return tuple(rows), era, peaks


def analyse_condition(
    model: VehicleModel,
    modes: VehicleModes,
    condition: DropCondition,
    settings: DropSettings,
    sensors: list[SensorPoint] | None = None,
    initial_window_s: float = 0.5,
    excitation_threshold: float = 0.05,
    identify: bool = True,
) -> ConditionAnalysis:
    """Simulate, decompose and identify one drop condition (see the module docstring)."""
    response = simulate_drop(model, condition, settings, sensors)
    energy = motion_mode_energy(model, modes, response.time_s, response.displacement,
                                response.velocity)
    t0 = free_decay_start_s(response)
    split = t0 + initial_window_s
    labels = energy.labels
    initial = dict(zip(labels, map(float, energy.window_shares(None, split)), strict=True))
    decay = dict(zip(labels, map(float, energy.window_shares(split, None)), strict=True))
    total = dict(zip(labels, map(float, energy.window_shares()), strict=True))
    excited = tuple(
        label for label in labels
        if max(initial[label], decay[label]) >= excitation_threshold
    )
    dominant = max(decay, key=decay.get)
    identified: tuple[IdentifiedMode, ...] = ()
    era, peaks = None, None
    if identify:
        identified, era, peaks = identify_condition(response, modes, model, excited)
    return ConditionAnalysis(
        condition=condition, response=response, energy=energy, shares_initial=initial,
        shares_decay=decay, shares_total=total, excited=excited, dominant_decay=dominant,
        identified=identified, era_modes=era, spectrum_peaks=peaks,
    )


def drop_study(
    model: VehicleModel,
    conditions: Sequence[DropCondition],
    settings: DropSettings | None = None,
    sensors: list[SensorPoint] | None = None,
    initial_window_s: float = 0.5,
    excitation_threshold: float = 0.05,
    identify: bool = True,
    progress: ProgressCallback | None = None,
) -> DropStudy:
    """Run :func:`analyse_condition` for each condition.

    Parameters
    ----------
    model : VehicleModel
    conditions : sequence of DropCondition
    settings : DropSettings, optional
    sensors : list of SensorPoint, optional
        Default :func:`railmodal.vehicle.droptest.default_sensors`.
    initial_window_s : float
        Length of the initial energy window in s (the paper uses 0.5 s).
    excitation_threshold : float
        Minimum energy share (0–1) for a mode to count as excited.
    identify : bool
        Run the identification (FFT and ERA).
    progress : ProgressCallback, optional
    """
    settings = settings or DropSettings()
    modes = vehicle_modes(model)
    analyses = []
    for done, condition in enumerate(conditions):
        report(progress, "drop conditions", done, len(conditions))
        analyses.append(analyse_condition(model, modes, condition, settings, sensors,
                                          initial_window_s, excitation_threshold, identify))
    report(progress, "drop conditions", len(conditions), len(conditions))
    return DropStudy(model=model, modes=modes, settings=settings, conditions=tuple(analyses),
                     initial_window_s=initial_window_s,
                     excitation_threshold=excitation_threshold)
