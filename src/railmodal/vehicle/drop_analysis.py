"""A whole drop-test study as the paper does it: simulate each condition, split its energy
over the modes (MEM), identify the damped natural frequencies from the free decay, and
check the result against the eigen solution and against what the paper states.

For each condition the result holds

* the energy shares of every damped mode and of every motion type in the initial window
  (the first ``initial_window_s`` after the last wheel has dropped; the paper's 0.5 s) and
  after it, beside the paper's own statements for that condition
  (:mod:`railmodal.vehicle.narrative`);
* the per-motion FFT peaks (:mod:`railmodal.vehicle.motion_id`) and the ERA modes of the
  sensor accelerations, each ERA mode labelled from its *own* shape (rigid-body fit of the
  sensors, kinetic-energy shares with the model's mass matrix), never from the theory;
* checks of the linear model's assumptions (:mod:`railmodal.vehicle.validity`).

The study's :attr:`DropStudy.motion_rows` is the paper's Table 3: one row per motion type,
identified from the condition where that motion peaks highest, scored against the eigen
solution afterwards.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from railmodal.errors import InputError
from railmodal.identify.fft_peaks import SpectrumPeaks
from railmodal.modal import Mode, ModeSet
from railmodal.progress import ProgressCallback, report
from railmodal.vehicle.droptest import (
    DropCondition,
    DropResponse,
    DropSettings,
    SensorPoint,
    simulate_drop,
)
from railmodal.vehicle.energy import ModalEnergy, motion_mode_energy
from railmodal.vehicle.model import VehicleModel
from railmodal.vehicle.modes import VehicleModes, vehicle_modes
from railmodal.vehicle.motion_id import (
    MotionPeak,
    MotionRow,
    condition_motion_peaks,
    motion_type,
    score_motion_rows,
    select_motion_rows,
)
from railmodal.vehicle.sensors import RigidBodyFit, motion_accelerations, rigid_body_fit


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
    free_decay_start_s : float
        When the last dropping wheel has reached the rail (s); the windows start here.
    shares_initial, shares_decay, shares_total : dict of str to float
        Energy shares (0–1) per mode label in the initial window, after it, and from the
        free-decay start to the end.
    motion_shares_initial, motion_shares_decay : dict of str to float
        The same summed per motion type (``"carbody bounce"`` … ``"equipment roll"``).
    excited : tuple of str
        Labels of the modes above the excitation threshold in either window.
    dominant_decay : str
        The mode with the largest share after the initial window.
    identified : tuple of IdentifiedMode
        For every excited mode, one row per method (``"era"``, ``"fft"``).
    era_modes : ModeSet or None
        All ERA modes (coordinates = sensor names), labelled from their own shapes.
    motion_peaks : dict of str to MotionPeak
        Per-motion FFT peaks (``"<body>.<motion>"`` → peak).
    fit : RigidBodyFit or None
        Rigid-body fit of the sensors.
    validity : ValidityReport or None
        Checks of the linear model's assumptions.
    narrative : ConditionNarrative or None
        The MEM findings beside the paper's statements.
    identify : bool
        Whether the identification was run.
    """

    condition: DropCondition
    response: DropResponse
    energy: ModalEnergy
    free_decay_start_s: float
    shares_initial: dict[str, float]
    shares_decay: dict[str, float]
    shares_total: dict[str, float]
    motion_shares_initial: dict[str, float]
    motion_shares_decay: dict[str, float]
    excited: tuple[str, ...]
    dominant_decay: str
    identified: tuple[IdentifiedMode, ...]
    era_modes: ModeSet | None = field(default=None, repr=False)
    motion_peaks: dict[str, MotionPeak] = field(default_factory=dict, repr=False)
    fit: RigidBodyFit | None = field(default=None, repr=False)
    validity: Any = field(default=None, repr=False)
    narrative: Any = field(default=None, repr=False)
    identify: bool = True

    @cached_property
    def spectrum_peaks(self) -> SpectrumPeaks | None:
        """Peaks of the combined spectrum of all sensor accelerations in the free decay
        (computed on first use, for the spectrum figures; the identification does not use
        it)."""
        if not self.identify:
            return None
        from railmodal.identify.fft_peaks import fft_peak_frequencies

        fs = 1.0 / self.response.settings.dt_s
        first = round((self.free_decay_start_s - self.response.time_s[0]) * fs)
        return fft_peak_frequencies(
            self.response.sensor_acceleration_m_s2.T[:, first:], fs, fmax_hz=20.0
        )

    def to_dict(self) -> dict:
        """Return a JSON-ready summary (no time histories).

        Returns
        -------
        dict
            The condition, drop times and free-decay start (s), energy shares, excited
            modes and identified modes.
        """
        return {
            "condition": self.condition.name,
            "description": self.condition.description,
            "wheels": list(self.condition.wheels),
            "target_motions": list(self.condition.target),
            "drop_times_s": [
                None if not np.isfinite(t) else float(t) for t in self.response.wheels.drop_times_s
            ],
            "free_decay_start_s": self.free_decay_start_s,
            "energy_shares": {
                "initial_window": self.shares_initial,
                "after_initial_window": self.shares_decay,
                "whole_record": self.shares_total,
            },
            "motion_type_energy_shares": {
                "initial_window": self.motion_shares_initial,
                "after_initial_window": self.motion_shares_decay,
            },
            "excited_modes": list(self.excited),
            "dominant_mode_after_initial_window": self.dominant_decay,
            "motion_fft_peaks": {
                name: {
                    "peak_frequency_hz": p.peak_frequency_hz,
                    "half_power_damping_ratio": p.damping_ratio,
                    "damped_frequency_hz": p.damped_frequency_hz,
                    "magnitude": p.magnitude,
                    "relative_level": p.relative_level,
                }
                for name, p in self.motion_peaks.items()
            },
            "era_modes": []
            if self.era_modes is None
            else [
                {
                    "label": m.label,
                    "damped_frequency_hz": m.damped_frequency_hz,
                    "damping_ratio": m.damping_ratio,
                }
                for m in self.era_modes
            ],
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
            "sensor_fit": None if self.fit is None else self.fit.to_dict(),
            "validity": None if self.validity is None else self.validity.to_dict(),
            "paper_comparison": None if self.narrative is None else self.narrative.to_dict(),
        }


@dataclass(frozen=True, eq=False)
class DropStudy:
    """Result of :func:`drop_study`.

    The eigen solution, every condition's analysis and the per-motion table (the paper's
    Table 3).

    Attributes
    ----------
    model : VehicleModel
        The vehicle.
    modes : VehicleModes
        Its eigen solution.
    settings : DropSettings
        The simulation settings (height in m, times in s).
    conditions : tuple of ConditionAnalysis
        One analysis per drop condition.
    initial_window_s : float
        Length of the initial energy window, s.
    excitation_threshold : float
        Minimum energy share (0–1) for a mode to count as excited.
    motion_rows : tuple of MotionRow
        The per-motion table: FFT and ERA frequencies (Hz) and damping ratios.
    contact_results : tuple
        :class:`railmodal.vehicle.contact.ContactDrop` per condition with the contact
        model, else empty.
    """

    model: VehicleModel
    modes: VehicleModes
    settings: DropSettings
    conditions: tuple[ConditionAnalysis, ...]
    initial_window_s: float
    excitation_threshold: float
    motion_rows: tuple[MotionRow, ...] = ()
    contact_results: tuple[Any, ...] = ()

    @property
    def warnings(self) -> list[str]:
        """One line per validity warning, over all conditions (deduplicated)."""
        lines: list[str] = []
        for analysis in self.conditions:
            if analysis.validity is not None:
                for line in analysis.validity.lines():
                    if line not in lines:
                        lines.append(line)
        return lines

    def to_dict(self) -> dict:
        """Return a JSON-ready summary.

        Returns
        -------
        dict
            Vehicle, settings, warnings, theoretical modes, every condition's summary and
            the per-motion table.
        """
        from dataclasses import asdict

        return {
            "vehicle": self.model.parameters.name,
            "settings": asdict(self.settings),
            "initial_window_s": self.initial_window_s,
            "excitation_threshold": self.excitation_threshold,
            "warnings": self.warnings,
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
            "motion_identification": [row.to_dict() for row in self.motion_rows],
            "contact_model": [c.to_dict() for c in self.contact_results] or None,
            "conditions": [c.to_dict() for c in self.conditions],
        }


def free_decay_start_s(response: DropResponse) -> float:
    """Return the time after which the wheel inputs are constant: the free decay begins.

    Parameters
    ----------
    response : DropResponse
        A simulated drop.

    Returns
    -------
    float
        The time in s (the first sample's if the wheels never move).
    """
    moving = np.any(np.diff(response.wheels.displacement_m, axis=0) != 0, axis=1)
    if not moving.any():
        return float(response.time_s[0])
    last = np.flatnonzero(moving)[-1] + 1
    return float(response.time_s[last])


def _percent(value: float | None, reference: float) -> float | None:
    if value is None or reference == 0:
        return None
    return 100.0 * (value - reference) / reference


def _scored(
    theory: Mode, method: str, damped_frequency_hz: float | None, damping_ratio: float | None
) -> IdentifiedMode:
    """One method's estimate (Hz, ζ; None where it found none) against a theoretical mode."""
    return IdentifiedMode(
        label=theory.label,
        method=method,
        theoretical_damped_frequency_hz=theory.damped_frequency_hz,
        theoretical_damping_ratio=theory.damping_ratio,
        identified_damped_frequency_hz=damped_frequency_hz,
        identified_damping_ratio=damping_ratio,
        error_percent=_percent(damped_frequency_hz, theory.damped_frequency_hz),
        damping_error_percent=_percent(damping_ratio, theory.damping_ratio),
    )


def label_identified_modes(era: ModeSet, fit: RigidBodyFit, model: VehicleModel) -> ModeSet:
    """Label identified modes from their own sensor shapes.

    Each shape (complex, over the sensors) is turned into body motions by the rigid-body
    fit and labelled like the theoretical modes (:func:`railmodal.vehicle.modes.label_mode`:
    the DOF with the largest kinetic-energy share ``Re(φ̄ (Mφ))`` under the model's mass
    matrix). Bodies without a fit count as not moving. Repeated labels get ``" (2)"``….

    Parameters
    ----------
    era : ModeSet
        Identified modes with complex shapes over the sensors.
    fit : RigidBodyFit
        Rigid-body fit of the sensor layout (sensor shapes to body motions in m and rad).
    model : VehicleModel
        The model whose mass matrix weighs the energy shares.

    Returns
    -------
    ModeSet
        The same modes, labelled.
    """
    from railmodal.vehicle.modes import label_mode

    index = [model.dof_names.index(name) for name in fit.motion_names]
    coordinates = list(era.coordinates)
    order = [coordinates.index(s.name) for s in fit.sensors]
    labelled = []
    counts: dict[str, int] = {}
    for mode in era:
        q = np.zeros(model.n_dof, dtype=complex)
        q[index] = fit.operator @ np.asarray(mode.shape)[order]
        label, share = label_mode(model, q) if np.any(q) else ("unknown", 0.0)
        counts[label] = counts.get(label, 0) + 1
        if counts[label] > 1:
            label = f"{label} ({counts[label]})"
        labelled.append(replace(mode, label=label, dominant_share=share))
    return replace(era, modes=tuple(labelled))


def era_identified_modes(
    data: np.ndarray,
    sample_rate_hz: float,
    channel_names: Sequence[str],
    motions: dict[str, np.ndarray],
    start_s: float,
    fit: RigidBodyFit,
    model: VehicleModel,
    fmax_hz: float = 20.0,
    refine: bool = False,
    peaks: dict[str, MotionPeak] | None = None,
) -> ModeSet:
    """ERA of a free decay, modes labelled from their own shapes.

    ERA runs twice: on the sensor accelerations (labels from the rigid-body fit of each
    shape, :func:`label_identified_modes`), and on the equipment's three motions relative
    to the carbody, where its weakly excited modes are not swamped by the carbody's and
    the bogies' (labels: the relative motion with the largest kinetic energy under the
    equipment's mass and inertias). An equipment mode of the second run is added where the
    first run has no mode within 1 % (the relative motions also carry the bogie modes that
    drive the carbody; those belong to the first run).

    Parameters
    ----------
    data : numpy.ndarray
        Sensor accelerations ``(n_sensors, T)``, m/s².
    sample_rate_hz : float
        Hz.
    channel_names : sequence of str
        Sensor names.
    motions : dict
        :func:`railmodal.vehicle.sensors.motion_accelerations` of ``data``.
    start_s : float
        Free-decay start from the first sample, s.
    fit : RigidBodyFit
        Rigid-body fit of the sensor layout.
    model : VehicleModel
        The vehicle (the equipment's mass in kg and inertias in kg·m²).
    fmax_hz : float
        Upper band limit, Hz.
    refine : bool
        ERA's nonlinear refinement.
    peaks : dict of str to MotionPeak, optional
        The record's per-motion FFT peaks: the second run is skipped when every equipment
        motion with a peak already has an ERA mode of its type (without ``peaks`` it always
        runs).

    Returns
    -------
    ModeSet
        The identified modes (Hz, damping ratios, shapes over the sensors), labelled,
        sorted by damped frequency.
    """
    from railmodal.identify.era import EraSettings, era_free_decay
    from railmodal.vehicle.model import MOTIONS

    era = label_identified_modes(
        era_free_decay(
            data,
            sample_rate_hz,
            EraSettings(start_s=start_s, fmax_hz=fmax_hz, refine=refine),
            channel_names=list(channel_names),
        ).modes,
        fit,
        model,
    )
    e = model.parameters.equipment
    names = [f"equipment.{m}" for m in MOTIONS]
    if e is None or not all(n in motions for n in names) or "carbody.bounce" not in motions:
        return era
    if peaks is not None:
        found = {motion_type(m.label) for m in era}
        if all(motion_type(n) in found for n in names if n in peaks):
            return era
    relative = np.vstack([motions[n] for n in names])
    if not np.any(relative):
        return era
    try:
        extra = era_free_decay(
            relative,
            sample_rate_hz,
            EraSettings(start_s=start_s, fmin_hz=5.0, fmax_hz=fmax_hz, max_order=20, refine=refine),
            channel_names=names,
        ).modes
    except InputError:
        return era
    weights = np.array([e.mass_kg, e.pitch_inertia_kg_m2, e.roll_inertia_kg_m2])
    added = list(era)
    for mode in extra:
        energy = weights * np.abs(np.asarray(mode.shape)) ** 2
        label = f"equipment {MOTIONS[int(np.argmax(energy))]}"
        near = [m for m in era if abs(m.damped_frequency_hz / mode.damped_frequency_hz - 1) < 0.01]
        if not near:
            added.append(
                replace(
                    mode,
                    label=label,
                    shape=np.zeros(len(channel_names), dtype=complex),
                    extra={**mode.extra, "from": "equipment relative motion"},
                )
            )
    added.sort(key=lambda m: m.damped_frequency_hz)
    return replace(era, modes=tuple(added))


def identify_condition(
    response: DropResponse,
    modes: VehicleModes,
    model: VehicleModel,
    excited: Sequence[str],
    fmax_hz: float = 20.0,
    refine: bool = False,
    fit: RigidBodyFit | None = None,
) -> tuple[tuple[IdentifiedMode, ...], ModeSet, dict[str, MotionPeak]]:
    """Identify one condition's free decay: per-motion FFT peaks and ERA.

    ERA runs on all sensor accelerations from the free-decay start; its modes are
    labelled from their own shapes (:func:`label_identified_modes`). The FFT peaks are
    those of each body motion (:mod:`railmodal.vehicle.motion_id`). The theory enters only
    in the returned error rows: for each ``excited`` mode, ERA's pole with the same label
    (or, failing that, of the same motion type and nearest in frequency) and the
    condition's FFT peak of the mode's motion type. ``refine`` adds ERA's nonlinear
    least-squares refinement; it is off by default because on near-repeated pairs (the two
    bogies' bounce modes, 0.05 % apart) it can split the pair apart.

    Parameters
    ----------
    response : DropResponse
        The simulated (or contact-model) drop.
    modes : VehicleModes
        The eigen solution (the theory of the error rows).
    model : VehicleModel
        The vehicle.
    excited : sequence of str
        Labels of the modes the condition excites.
    fmax_hz : float
        Upper band limit of the identification, Hz.
    refine : bool
        ERA's nonlinear least-squares refinement.
    fit : RigidBodyFit, optional
        Rigid-body fit of the sensors; computed when omitted.

    Returns
    -------
    rows : tuple of IdentifiedMode
        Per excited mode, the ERA and FFT estimates (Hz) against the theory (errors in %).
    era : ModeSet
        ERA's modes.
    peaks : dict of str to MotionPeak
        The per-motion FFT peaks.
    """
    fs = 1.0 / response.settings.dt_s
    start = free_decay_start_s(response) - response.time_s[0]
    data = response.sensor_acceleration_m_s2.T
    first = round(start * fs)
    fit = fit or rigid_body_fit(list(response.sensors), model.bodies)
    theory = {m.label: m for m in modes.damped}
    targets = [theory[label] for label in excited if not theory[label].overdamped]

    motions = motion_accelerations(fit, data, model)
    peaks = condition_motion_peaks(motions, fs, first, fit.lever_arms_m, fmax_hz=fmax_hz)
    era = era_identified_modes(
        data,
        fs,
        response.sensor_names,
        motions,
        start,
        fit,
        model,
        fmax_hz=fmax_hz,
        refine=refine,
        peaks=peaks,
    )
    rows: list[IdentifiedMode] = []
    for mode in targets:
        kind = motion_type(mode.label)
        same = [m for m in era if m.label == mode.label]
        if not same:
            same = sorted(
                (m for m in era if motion_type(m.label) == kind),
                key=lambda m: abs(m.damped_frequency_hz - mode.damped_frequency_hz),
            )
        found: Mode | None = same[0] if same else None
        rows.append(
            _scored(
                mode,
                "era",
                None if found is None else found.damped_frequency_hz,
                None if found is None else found.damping_ratio,
            )
        )
        candidates = [p for name, p in peaks.items() if motion_type(name) == kind]
        peak = max(candidates, key=lambda p: p.magnitude) if candidates else None
        rows.append(
            _scored(
                mode,
                "fft",
                None if peak is None else peak.damped_frequency_hz,
                None if peak is None else peak.damping_ratio,
            )
        )
    order = {label: i for i, label in enumerate(excited)}
    rows.sort(key=lambda r: (order[r.label], r.method))
    return tuple(rows), era, peaks


def _motion_shares(labels: Sequence[str], shares: np.ndarray) -> dict[str, float]:
    from railmodal.vehicle.sensors import MOTION_TYPES

    out = dict.fromkeys(MOTION_TYPES, 0.0)
    for label, value in zip(labels, shares, strict=True):
        kind = motion_type(label)
        out[kind] = out.get(kind, 0.0) + float(value)
    return out


def analyse_condition(
    model: VehicleModel,
    modes: VehicleModes,
    condition: DropCondition,
    settings: DropSettings,
    sensors: list[SensorPoint] | None = None,
    initial_window_s: float = 0.5,
    excitation_threshold: float = 0.05,
    identify: bool = True,
    response: DropResponse | None = None,
) -> ConditionAnalysis:
    """Simulate, decompose, identify and check one drop condition (module docstring).

    ``response`` replaces the linear simulation (e.g. the contact model's); the validity
    checks of the linear model are then skipped.

    Parameters
    ----------
    model : VehicleModel
        The vehicle.
    modes : VehicleModes
        Its eigen solution.
    condition : DropCondition
        Which wheels drop.
    settings : DropSettings
        Simulation settings.
    sensors : list of SensorPoint, optional
        Default :func:`railmodal.vehicle.sensors.default_sensors`.
    initial_window_s : float
        Length of the initial energy window in s (the paper uses 0.5 s).
    excitation_threshold : float
        Minimum energy share (0–1) for a mode to count as excited.
    identify : bool
        Run the identification (per-motion FFT and ERA).
    response : DropResponse, optional
        A response to analyse instead of simulating one.

    Returns
    -------
    ConditionAnalysis
        Response, energy shares, excited modes, identification and validity checks.
    """
    from railmodal.vehicle.narrative import compare_with_paper
    from railmodal.vehicle.validity import check_drop

    linear = response is None
    if response is None:
        response = simulate_drop(model, condition, settings, sensors)
    energy = motion_mode_energy(
        model, modes, response.time_s, response.displacement, response.velocity
    )
    t0 = free_decay_start_s(response)
    split = t0 + initial_window_s
    labels = energy.labels
    initial_raw = energy.window_shares(t0, split)
    decay_raw = energy.window_shares(split, None)
    initial = dict(zip(labels, map(float, initial_raw), strict=True))
    decay = dict(zip(labels, map(float, decay_raw), strict=True))
    total = dict(zip(labels, map(float, energy.window_shares(t0, None)), strict=True))
    excited = tuple(
        label for label in labels if max(initial[label], decay[label]) >= excitation_threshold
    )
    dominant = max(decay, key=lambda label: decay[label])
    fit = rigid_body_fit(list(response.sensors), model.bodies)
    identified: tuple[IdentifiedMode, ...] = ()
    era: ModeSet | None = None
    peaks: dict[str, MotionPeak] = {}
    if identify:
        identified, era, peaks = identify_condition(response, modes, model, excited, fit=fit)
    analysis = ConditionAnalysis(
        condition=condition,
        response=response,
        energy=energy,
        free_decay_start_s=t0,
        shares_initial=initial,
        shares_decay=decay,
        shares_total=total,
        motion_shares_initial=_motion_shares(labels, initial_raw),
        motion_shares_decay=_motion_shares(labels, decay_raw),
        excited=excited,
        dominant_decay=dominant,
        identified=identified,
        era_modes=era,
        motion_peaks=peaks,
        fit=fit,
        validity=check_drop(model, modes, response) if linear else None,
        identify=identify,
    )
    return replace(analysis, narrative=compare_with_paper(analysis, modes))


def drop_study(
    model: VehicleModel,
    conditions: Sequence[DropCondition],
    settings: DropSettings | None = None,
    sensors: list[SensorPoint] | None = None,
    initial_window_s: float = 0.5,
    excitation_threshold: float = 0.05,
    identify: bool = True,
    progress: ProgressCallback | None = None,
    contact: Any = None,
) -> DropStudy:
    """Run :func:`analyse_condition` for each condition and build the per-motion table.

    Parameters
    ----------
    model : VehicleModel
        The vehicle.
    conditions : sequence of DropCondition
        The drop conditions to simulate.
    settings : DropSettings, optional
        Simulation settings; default :class:`DropSettings`.
    sensors : list of SensorPoint, optional
        Default :func:`railmodal.vehicle.sensors.default_sensors`.
    initial_window_s : float
        Length of the initial energy window in s (the paper uses 0.5 s).
    excitation_threshold : float
        Minimum energy share (0–1) for a mode to count as excited.
    identify : bool
        Run the identification (per-motion FFT and ERA).
    progress : ProgressCallback, optional
        Called as ``progress("drop conditions", done, total)``.
    contact : ContactOptions, optional
        Simulate with wheelsets and unilateral contact
        (:func:`railmodal.vehicle.contact.simulate_contact_drop`) instead of the linear
        model; :attr:`DropStudy.contact_results` holds the contact forces and flights.

    Returns
    -------
    DropStudy
        The eigen solution, every condition's analysis and the per-motion table.
    """
    settings = settings or DropSettings()
    modes = vehicle_modes(model)
    analyses = []
    contact_results = []
    for done, condition in enumerate(conditions):
        report(progress, "drop conditions", done, len(conditions))
        response = None
        if contact is not None:
            from railmodal.vehicle.contact import simulate_contact_drop

            result = simulate_contact_drop(model, condition, settings, contact, sensors)
            contact_results.append(result)
            response = result.response
        analyses.append(
            analyse_condition(
                model,
                modes,
                condition,
                settings,
                sensors,
                initial_window_s,
                excitation_threshold,
                identify,
                response=response,
            )
        )
    report(progress, "drop conditions", len(conditions), len(conditions))
    rows: tuple[MotionRow, ...] = ()
    if identify:
        selected = select_motion_rows(
            {a.condition.name: a.motion_peaks for a in analyses},
            {a.condition.name: a.era_modes for a in analyses},
        )
        rows = tuple(score_motion_rows(selected, modes.damped))
    return DropStudy(
        model=model,
        modes=modes,
        settings=settings,
        conditions=tuple(analyses),
        initial_window_s=initial_window_s,
        excitation_threshold=excitation_threshold,
        motion_rows=rows,
        contact_results=tuple(contact_results),
    )
