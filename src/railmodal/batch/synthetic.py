"""A synthetic fleet: ambient recordings with known, drifting modal frequencies.

Vehicle ``v`` (0-based), load condition ``AWk`` and day ``d`` (0-based) get the true
frequencies

    f_r(v, k, d) = f_r⁰ · (1 + drift_per_day_r(v) · d) / sqrt(1 + load_mass_ratio · k)

(the load scales the frequencies like an added mass fraction ``load_mass_ratio`` per step),
with ``drift_per_day`` given per vehicle and mode (relative change per day, e.g. −0.002 =
−0.2 %/day: a stiffness loss). Each recording is an exact discrete-time ambient response
(:func:`railmodal.oma.synthetic.ambient_accelerations`) of the vehicle's modal model; the
shapes are fixed per vehicle. Files are NPZ with the metadata keys of
:data:`railmodal.batch.windows.METADATA_KEYS`; a CSV manifest lists them.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass, field
from datetime import datetime, timedelta
from pathlib import Path

import numpy as np

from railmodal.batch.manifest import CONDITIONS
from railmodal.io.atomic import atomic_write_bytes, atomic_write_text


@dataclass(frozen=True)
class FleetSpec:
    """Size and truth of a synthetic fleet.

    Attributes
    ----------
    vehicles : tuple of str
        Vehicle names.
    conditions : tuple of str
        Load conditions recorded every day (``AW0`` … ``AW3``).
    days : int
        Recording days (one recording per vehicle, condition and day).
    windows_per_recording : int
        Windows of ``window_length_s`` in each recording (no overlap).
    window_length_s : float
        Window length in s.
    sample_rate_hz : float
        Sampling rate in Hz.
    n_channels : int
        Accelerometer channels.
    frequencies_hz : tuple of float
        Mode frequencies at AW0, day 0 (Hz).
    damping_ratios : tuple of float
        Damping ratios (dimensionless).
    drift_per_day : dict of str to tuple of float
        Relative frequency change per day per mode, by vehicle (missing: no drift).
    load_mass_ratio : float
        Added mass fraction per load step (AW0 → AW1 …).
    noise_ratio : float
        Measurement noise relative to each channel's RMS.
    speed_kmh : float
        Running speed written to every recording (km/h).
    start : str
        ISO time of day 0, 08:00.
    seed : int
        Random seed of the fleet.
    """

    vehicles: tuple[str, ...] = ("V1", "V2")
    conditions: tuple[str, ...] = ("AW0", "AW3")
    days: int = 5
    windows_per_recording: int = 10
    window_length_s: float = 4.0
    sample_rate_hz: float = 400.0
    n_channels: int = 4
    frequencies_hz: tuple[float, ...] = (43.8, 62.0, 102.6)
    damping_ratios: tuple[float, ...] = (0.012, 0.008, 0.020)
    drift_per_day: dict[str, tuple[float, ...]] = field(
        default_factory=lambda: {"V2": (-0.004, 0.0, 0.0)}
    )
    load_mass_ratio: float = 0.08
    noise_ratio: float = 0.05
    speed_kmh: float = 80.0
    start: str = "2026-01-05T08:00:00"
    seed: int = 1

    @property
    def n_windows(self) -> int:
        """Total windows of the fleet."""
        return len(self.vehicles) * len(self.conditions) * self.days * self.windows_per_recording

    def true_frequencies_hz(self, vehicle: str, condition: str, day: int) -> np.ndarray:
        """Return the true mode frequencies of a vehicle in a load condition on a day.

        Parameters
        ----------
        vehicle : str
            Vehicle name (one of the spec's).
        condition : str
            Load condition (one of the spec's).
        day : int
            Day index from the first recording (0-based).

        Returns
        -------
        numpy.ndarray
            Mode frequencies in Hz.
        """
        base = np.asarray(self.frequencies_hz, dtype=float)
        drift = np.asarray(self.drift_per_day.get(vehicle, (0.0,) * base.size), dtype=float)
        k = CONDITIONS.index(condition)
        return base * (1 + drift * day) / math.sqrt(1 + self.load_mass_ratio * k)


def _shapes(spec: FleetSpec, vehicle_index: int) -> np.ndarray:
    rng = np.random.default_rng([spec.seed, vehicle_index, 7])
    shapes = rng.standard_normal((spec.n_channels, len(spec.frequencies_hz)))
    q, _ = np.linalg.qr(shapes)
    return q / np.max(np.abs(q), axis=0)


def write_fleet(spec: FleetSpec, folder: str | os.PathLike[str]) -> Path:
    """Write the fleet's NPZ recordings and ``manifest.csv`` into ``folder``.

    Parameters
    ----------
    spec : FleetSpec
        The fleet: vehicles, conditions, days, true modes (Hz) and recording settings.
    folder : str or os.PathLike
        Output folder (created if missing).

    Returns
    -------
    Path
        The manifest.
    """
    from railmodal.oma.synthetic import AmbientSettings, ModalModel, ambient_accelerations

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    start = datetime.fromisoformat(spec.start)
    rows = []
    names = [f"acc{i + 1}" for i in range(spec.n_channels)]
    for v, vehicle in enumerate(spec.vehicles):
        shapes = _shapes(spec, v)
        for c, condition in enumerate(spec.conditions):
            for day in range(spec.days):
                model = ModalModel(
                    spec.true_frequencies_hz(vehicle, condition, day),
                    np.asarray(spec.damping_ratios),
                    shapes,
                )
                settings = AmbientSettings(
                    sample_rate_hz=spec.sample_rate_hz,
                    duration_s=spec.windows_per_recording * spec.window_length_s,
                    noise_ratio=spec.noise_ratio,
                )
                recording = ambient_accelerations(
                    model, settings, rng=np.random.default_rng([spec.seed, v, c, day])
                )
                stamp = (start + timedelta(days=day, hours=2 * c)).isoformat()
                name = f"{vehicle}_{condition}_day{day:02d}.npz"
                buffer = io.BytesIO()
                np.savez(
                    buffer,
                    data=recording.data.astype(np.float32),
                    fs=spec.sample_rate_hz,
                    channels=np.array(names),
                    vehicle=vehicle,
                    bogie="B1",
                    condition=condition,
                    speed_kmh=spec.speed_kmh,
                    timestamp=stamp,
                    wheel_state="in service",
                    wheel_diameter_m=0.84,
                )
                atomic_write_bytes(out / name, buffer.getvalue())
                rows.append(
                    [name, vehicle, "B1", condition, spec.speed_kmh, stamp, "in service", 0.84]
                )
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(
        [
            "path",
            "vehicle",
            "bogie",
            "condition",
            "speed_kmh",
            "timestamp",
            "wheel_state",
            "wheel_diameter_m",
        ]
    )
    writer.writerows(rows)
    manifest = out / "manifest.csv"
    atomic_write_text(manifest, text.getvalue())
    return manifest


FAST_CONFIG_YAML = """\
# Fast settings for small synthetic windows (4 channels, 400 Hz, a few seconds):
# a low PolyMAX order and few lags keep one window near 0.1-0.2 s on one core.
oma:
  method: polymax
  fmin_hz: 30
  fmax_hz: 130
  max_order: 10
  selection_max_order: 10
  n_lags: 64
  n_references: 2
  band_extension: 1.1
windows:
  length_s: {length_s}
  overlap: 0
tracking:
  frequency_tolerance: 0.05
  min_mac: 0.8
  baseline_windows: {baseline_windows}
alarms:
  avoid_bands_hz: [[40.0, 42.5]]
  warn_margin_percent: 5
  max_drift_percent: 1.5
"""
"""A batch configuration for :class:`FleetSpec` fleets (format with ``length_s`` and
``baseline_windows``)."""


def fast_config_text(length_s: float = 4.0, baseline_windows: int = 10) -> str:
    """Return :data:`FAST_CONFIG_YAML` for windows of ``length_s`` s.

    Parameters
    ----------
    length_s : float
        Window length in s.
    baseline_windows : int
        Windows of the tracking baseline.

    Returns
    -------
    str
        The YAML text of a batch configuration.
    """
    return FAST_CONFIG_YAML.format(length_s=length_s, baseline_windows=baseline_windows)
