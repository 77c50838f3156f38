"""Measured against simulated drop test (the paper's Figure 13, for every motion).

Given a recording of a drop test, the sensor layout (:mod:`railmodal.vehicle.sensors`) and
the vehicle model, :func:`compare_measured` does what one does with a field record:

1. **channels**: picks the layout's channels from the recording (converted to m/s² when
   their unit says otherwise);
2. **offsets**: removes each channel's mean over the quiet part before the drop;
3. **drop instant**: finds the onset (the first 5 ms frame whose RMS over all channels,
   each scaled by its quiet-part RMS, exceeds ``onset_factor`` times the quiet level and
   a tenth of the strongest frame's),
   then refines it by cross-correlating the measured and simulated motion accelerations
   over ±0.25 s; the simulated first drop is put there;
4. **sensor check**: every sensor on a body with four or more sensors is predicted from
   the others by the rigid-body fit; a sensor whose record correlates with that
   prediction below ``-0.5`` is taken as mis-oriented, reported and its sign flipped;
   one that correlates below 0.5 either way is reported as inconsistent;
5. **motions**: rigid-body fit of measured and simulated sensors into the bounce, pitch
   and roll of each body;
6. **identification** of both records the same way (per-motion FFT peak with half-power
   damping, ERA labelled from its own shapes: :mod:`railmodal.vehicle.drop_analysis`);
7. **agreement** per motion: measured and simulated damped frequency and damping (FFT
   and ERA) and their differences, and the waveform agreement of the motion acceleration
   over ``compare_s`` after the drop — correlation coefficient and normalised RMS error
   ``‖a_meas − a_sim‖ / ‖a_sim‖``.

Only motions that carry at least ``min_motion_share`` of their body's simulated RMS are
tabulated (a bounce drop says nothing about roll). The theoretical frequencies are used
nowhere.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from railmodal.errors import InputError
from railmodal.modal import Mode
from railmodal.recording import Recording
from railmodal.vehicle.droptest import DropCondition, DropSettings, simulate_drop
from railmodal.vehicle.model import VehicleModel
from railmodal.vehicle.motion_id import MotionPeak, condition_motion_peaks, motion_type
from railmodal.vehicle.sensors import (
    RigidBodyFit,
    SensorPoint,
    motion_accelerations,
    rigid_body_fit,
)


@dataclass(frozen=True)
class SensorFinding:
    """A sensor that disagrees with the rigid-body fit of the others on its body.

    Attributes
    ----------
    sensor : str
    correlation : float
        Correlation of its record with the prediction from the other sensors (–).
    action : str
        ``"flipped"`` (mis-oriented: sign reversed) or ``"kept"`` (inconsistent, reported).
    """

    sensor: str
    correlation: float
    action: str


@dataclass(frozen=True)
class MotionAgreement:
    """Measured against simulated, one motion.

    Attributes
    ----------
    motion : str
        ``"<body>.<motion>"``.
    measured_fft_hz, simulated_fft_hz : float or None
        Per-motion FFT damped-frequency estimates (Hz).
    fft_difference_percent : float or None
        ``100 (measured − simulated) / simulated``.
    measured_damping, simulated_damping : float or None
        Half-power damping ratios (–).
    measured_era_hz, simulated_era_hz : float or None
        ERA damped frequency of the mode of this motion type nearest the FFT estimate (Hz).
    era_difference_percent : float or None
    measured_era_damping, simulated_era_damping : float or None
    correlation : float
        Waveform correlation coefficient over the comparison window (–).
    nrmse : float
        ``‖a_meas − a_sim‖ / ‖a_sim‖`` over the window (–).
    snr_db : float or None
        Signal-to-noise ratio of the measured motion: its RMS over the comparison window
        against its RMS in the quiet part before the drop (dB); None for a noiseless
        record.
    """

    motion: str
    measured_fft_hz: float | None
    simulated_fft_hz: float | None
    fft_difference_percent: float | None
    measured_damping: float | None
    simulated_damping: float | None
    measured_era_hz: float | None
    simulated_era_hz: float | None
    era_difference_percent: float | None
    measured_era_damping: float | None
    simulated_era_damping: float | None
    correlation: float
    nrmse: float
    snr_db: float | None = None


@dataclass(frozen=True, eq=False)
class MeasuredComparison:
    """Result of :func:`compare_measured`.

    Attributes
    ----------
    condition : DropCondition
    drop_time_s : float
        Drop instant found in the recording (s, recording time).
    alignment_lag_s : float
        Refinement of the onset by cross-correlation (s).
    offsets : dict of str to float
        Removed offsets per channel (m/s²).
    sensor_findings : tuple of SensorFinding
    fit : RigidBodyFit
    rows : tuple of MotionAgreement
    time_s : numpy.ndarray
        Common time base, s after the drop.
    measured_motions, simulated_motions : dict of str to numpy.ndarray
        Motion accelerations on that time base (m/s², rad/s²).
    """

    condition: DropCondition
    drop_time_s: float
    alignment_lag_s: float
    offsets: dict[str, float]
    sensor_findings: tuple[SensorFinding, ...]
    fit: RigidBodyFit
    rows: tuple[MotionAgreement, ...]
    time_s: np.ndarray = field(repr=False)
    measured_motions: dict[str, np.ndarray] = field(repr=False)
    simulated_motions: dict[str, np.ndarray] = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready summary (no time histories).

        Returns
        -------
        dict
            Condition, drop time and alignment lag (s), sensor offsets (m/s²), sensor
            findings, the rigid-body fit and one row per motion.
        """
        from dataclasses import asdict

        return {
            "condition": self.condition.name,
            "drop_time_s": self.drop_time_s,
            "alignment_lag_s": self.alignment_lag_s,
            "offsets_m_s2": self.offsets,
            "sensor_findings": [asdict(f) for f in self.sensor_findings],
            "sensor_fit": self.fit.to_dict(),
            "motions": [asdict(r) for r in self.rows],
        }


def _quiet_part(data: np.ndarray, rate: float, onset_factor: float) -> tuple[int, int]:
    """(end of the quiet part, onset sample) from frame RMS of the scaled channels."""
    frame = max(4, round(0.005 * rate))
    n_frames = data.shape[1] // frame
    if n_frames < 20:
        raise InputError("recording too short to find the drop", field="measured")
    frames = data[:, : n_frames * frame].reshape(data.shape[0], n_frames, frame)
    centred = frames - np.median(frames.mean(axis=2), axis=1)[:, None, None]
    rms = np.sqrt(np.mean(centred**2, axis=2))  # (channels, frames)
    quiet = np.median(rms[:, : max(5, n_frames // 20)], axis=1)
    level = np.sqrt(np.mean((rms / np.maximum(quiet, 1e-12)[:, None]) ** 2, axis=0))
    # above the quiet level by the factor, and a tenth of the strongest frame's level (so
    # that processing ringing or a noisy start is not taken for the drop)
    above = np.flatnonzero(level > max(onset_factor, 0.1 * float(level.max())))
    if above.size == 0:
        raise InputError(
            f"no drop found: no frame rises above the quiet level by the factor {onset_factor:g}",
            field="measured",
        )
    onset = int(above[0]) * frame
    return max(frame, onset - 2 * frame), onset


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    a, b = a - a.mean(), b - b.mean()
    denominator = np.sqrt(np.sum(a * a) * np.sum(b * b))
    return float(np.sum(a * b) / denominator) if denominator > 0 else 0.0


def _check_sensors(
    data: np.ndarray, sensors: list[SensorPoint], window: slice
) -> tuple[list[SensorPoint], list[SensorFinding]]:
    findings = []
    corrected = list(sensors)
    for i, sensor in enumerate(sensors):
        others = [j for j, s in enumerate(sensors) if s.body == sensor.body and j != i]
        if len(others) < 3:
            continue
        a = np.array(
            [
                [s.direction, -s.direction * s.x_m, s.direction * s.y_m]
                for s in (sensors[j] for j in others)
            ]
        )
        motion = np.linalg.lstsq(a, data[others, window], rcond=None)[0]
        predicted = sensor.direction * np.array([1.0, -sensor.x_m, sensor.y_m]) @ motion
        rho = _correlation(data[i, window], predicted)
        if rho < -0.5:
            corrected[i] = replace(sensor, direction=-sensor.direction)
            findings.append(SensorFinding(sensor.name, rho, "flipped"))
        elif rho < 0.5:
            findings.append(SensorFinding(sensor.name, rho, "kept"))
    return corrected, findings


def compare_measured(
    recording: Recording,
    sensors: list[SensorPoint],
    model: VehicleModel,
    condition: DropCondition,
    settings: DropSettings | None = None,
    *,
    onset_factor: float = 8.0,
    compare_s: float = 3.0,
    min_motion_share: float = 0.05,
    fmax_hz: float = 20.0,
    refine: bool = True,
) -> MeasuredComparison:
    """Compare a measured drop with the model's simulation of it (module docstring).

    Parameters
    ----------
    recording : Recording
        The measured record (accelerations; channel names as in the layout).
    sensors : list of SensorPoint
        The layout; the simulation uses the same sensors.
    model : VehicleModel
        The vehicle model to simulate.
    condition : DropCondition
        The condition the record was taken in.
    settings : DropSettings, optional
        Simulation settings; ``duration_s`` is shortened to the recorded free decay.
    onset_factor : float
        Onset threshold as a multiple of the quiet level.
    compare_s : float
        Length of the waveform comparison window after the drop (s).
    min_motion_share : float
        Motions below this fraction of their body's largest simulated RMS are not
        tabulated.
    fmax_hz : float
        Upper band limit of the identification (Hz).
    refine : bool
        ERA's nonlinear least-squares refinement of the poles (on by default: with
        measurement noise it removes most of the plain ERA's scatter on the heavily
        damped carbody modes).

    Returns
    -------
    MeasuredComparison
        Alignment, sensor findings and, per motion, measured against simulated
        frequencies (Hz), damping and waveform agreement.
    """
    from railmodal.vehicle.drop_analysis import era_identified_modes, free_decay_start_s

    missing = [s.name for s in sensors if s.name not in recording.channel_names]
    if missing:
        raise InputError(
            f"channels {missing} of the sensor layout are not in the recording "
            f"(it has {recording.channel_names[:8]}…)",
            field="sensors",
        )
    rec = recording.select([s.name for s in sensors])
    units = {c.unit for c in rec.channels}
    if units - {"", "m/s^2", "m/s2", "m s-2"}:
        rec = rec.converted("m/s^2")
    data = np.asarray(rec.data, dtype=float)
    rate = rec.sample_rate_hz
    quiet_end, onset = _quiet_part(data, rate, onset_factor)
    offsets = data[:, :quiet_end].mean(axis=1)
    data = data - offsets[:, None]

    settings = settings or DropSettings()
    available = (data.shape[1] - onset) / rate
    sim = simulate_drop(
        model,
        condition,
        replace(settings, pre_drop_s=0.0, duration_s=max(1.0, available)),
        sensors=list(sensors),
    )
    sim_time = sim.time_s
    decay_delay = free_decay_start_s(sim) - sim_time[0]

    window = slice(onset, min(data.shape[1], onset + round(compare_s * rate)))
    corrected, findings = _check_sensors(data, list(sensors), window)
    fit = rigid_body_fit(corrected, model.bodies)
    measured_motions = motion_accelerations(fit, data, model)

    # simulated sensors on the recording's time base; refine the onset by correlation
    sim_fit = rigid_body_fit(list(sensors), model.bodies)
    sim_motions_native = motion_accelerations(sim_fit, sim.sensor_acceleration_m_s2.T, model)
    n_after = data.shape[1] - onset
    t_rec = np.arange(n_after) / rate
    lags = np.arange(-round(0.25 * rate), round(0.25 * rate) + 1)
    reference = [name for name in fit.motion_names if name in sim_motions_native]
    span = min(n_after, round(compare_s * rate))
    best_lag, best_score = 0, -np.inf
    sim_on_rec = {
        name: np.interp(t_rec[:span], sim_time, sim_motions_native[name]) for name in reference
    }
    for lag in lags:
        start = onset + lag
        if start < 0 or start + span > data.shape[1]:
            continue
        score = 0.0
        for name in reference:
            m = measured_motions[name][start : start + span]
            s = sim_on_rec[name]
            norm = np.sqrt(np.sum(m * m) * np.sum(s * s))
            if norm > 0:
                score += float(np.sum(m * s) / norm) * np.sqrt(np.sum(s * s))
        if score > best_score:
            best_lag, best_score = int(lag), score
    drop_index = onset + best_lag
    n_after = data.shape[1] - drop_index
    time = np.arange(n_after) / rate
    measured = {name: sig[drop_index:] for name, sig in measured_motions.items()}
    simulated = {
        name: np.interp(time, sim_time, sim_motions_native[name], right=0.0)
        for name in sim_motions_native
    }

    first = round(decay_delay * rate)
    peaks_meas = condition_motion_peaks(measured, rate, first, fit.lever_arms_m, fmax_hz=fmax_hz)
    peaks_sim = condition_motion_peaks(
        simulated, rate, first, sim_fit.lever_arms_m, fmax_hz=fmax_hz
    )
    # ERA on the rigid-body projection of the sensors: noise outside the bodies' rigid
    # motion (3 of the carbody's 10 dimensions) is removed, the labels are unchanged
    data_after = (fit.reconstruction @ fit.operator @ data)[:, drop_index:]
    era_meas = era_identified_modes(
        data_after,
        rate,
        [s.name for s in corrected],
        measured,
        decay_delay,
        fit,
        model,
        fmax_hz=fmax_hz,
        refine=refine,
        peaks=peaks_meas,
    )
    sim_sensors = np.vstack(
        [
            np.interp(time, sim_time, sim.sensor_acceleration_m_s2[:, i], right=0.0)
            for i in range(len(sensors))
        ]
    )
    era_sim = era_identified_modes(
        sim_sensors,
        rate,
        [s.name for s in sensors],
        simulated,
        decay_delay,
        sim_fit,
        model,
        fmax_hz=fmax_hz,
        refine=refine,
        peaks=peaks_sim,
    )

    span = min(n_after, round(compare_s * rate))
    rms = {name: float(np.sqrt(np.mean(simulated[name][:span] ** 2))) for name in simulated}
    rows = []
    for name in fit.motion_names:
        if name not in simulated:
            continue
        body = name.split(".")[0]
        body_max = max(v for k, v in rms.items() if k.startswith(body + "."))
        if body_max <= 0 or rms[name] < min_motion_share * body_max:
            continue
        pm, ps = peaks_meas.get(name), peaks_sim.get(name)
        em = _era_near(era_meas, name, pm)
        es = _era_near(era_sim, name, ps)
        m, s = measured[name][:span], simulated[name][:span]
        (fft_m_hz, fft_m_zeta), (fft_s_hz, fft_s_zeta) = _estimate(pm), _estimate(ps)
        (era_m_hz, era_m_zeta), (era_s_hz, era_s_zeta) = _estimate(em), _estimate(es)
        rows.append(
            MotionAgreement(
                motion=name,
                measured_fft_hz=fft_m_hz,
                simulated_fft_hz=fft_s_hz,
                fft_difference_percent=_diff(fft_m_hz, fft_s_hz),
                measured_damping=fft_m_zeta,
                simulated_damping=fft_s_zeta,
                measured_era_hz=era_m_hz,
                simulated_era_hz=era_s_hz,
                era_difference_percent=_diff(era_m_hz, era_s_hz),
                measured_era_damping=era_m_zeta,
                simulated_era_damping=era_s_zeta,
                correlation=_correlation(m, s),
                nrmse=float(np.linalg.norm(m - s) / max(float(np.linalg.norm(s)), 1e-300)),
                snr_db=_snr_db(m, measured_motions[name][:quiet_end]),
            )
        )
    return MeasuredComparison(
        condition=condition,
        drop_time_s=float(rec.start_time_s + drop_index / rate),
        alignment_lag_s=best_lag / rate,
        offsets={s.name: float(o) for s, o in zip(sensors, offsets, strict=True)},
        sensor_findings=tuple(findings),
        fit=fit,
        rows=tuple(rows),
        time_s=time,
        measured_motions=measured,
        simulated_motions=simulated,
    )


def _snr_db(signal: np.ndarray, quiet: np.ndarray) -> float | None:
    noise = float(np.sqrt(np.mean((quiet - quiet.mean()) ** 2))) if quiet.size > 1 else 0.0
    level = float(np.sqrt(np.mean(signal**2)))
    if noise <= 0:
        return None
    return 20.0 * float(np.log10(max(level, 1e-300) / noise))


def _estimate(found: MotionPeak | Mode | None) -> tuple[float | None, float | None]:
    """(damped frequency in Hz, damping ratio) of an FFT peak or an ERA mode, if any."""
    if found is None:
        return None, None
    return found.damped_frequency_hz, found.damping_ratio


def _diff(measured: float | None, simulated: float | None) -> float | None:
    if not measured or not simulated:
        return None
    return 100.0 * (measured - simulated) / simulated


def _era_near(modes: Any, motion: str, peak: MotionPeak | None):
    """The ERA mode of ``motion``'s type nearest the FFT estimate; None without an FFT peak
    or when the nearest differs from it by more than the consistency limit (then the
    motion's peak belongs to another body's mode, e.g. a bogie following the carbody)."""
    from railmodal.vehicle.motion_id import ERA_FFT_CONSISTENCY

    kind = motion_type(motion)
    same = [m for m in modes if motion_type(m.label) == kind]
    if not same or peak is None:
        return None
    best = min(same, key=lambda m: abs(m.damped_frequency_hz - peak.damped_frequency_hz))
    if abs(best.damped_frequency_hz / peak.damped_frequency_hz - 1) > ERA_FFT_CONSISTENCY:
        return None
    return best
