"""Synthetic ambient (output-only) accelerations from a modal model, exact in discrete time.

Each mode ``r`` is a single-degree-of-freedom oscillator in its modal coordinate ``q_r`` (m):

    q̈_r + 2 ζ_r ω_r q̇_r + ω_r² q_r = Σ_k γ_rk u_k(t)

driven by ``n_inputs`` independent white Gaussian forces ``u_k`` that are held constant
over each sample interval (zero-order hold). The accelerations of the channels are

    y(t) = Σ_r φ_r q̈_r(t) + noise + harmonics.

The zero-order-hold discretisation is exact: the sampled response equals the continuous
response to the piecewise-constant forces, so the discrete poles are exactly
``exp(s_r Δt)`` with ``s_r = −ζ_r ω_r ± j ω_r sqrt(1 − ζ_r²)`` and the identified
continuous poles can be compared with the model without discretisation error. A burn-in
of ``ln(1e10) / min(ζ ω)`` seconds is simulated and discarded so that the record is
stationary to 1e-10 of its initial transient.

Measurement noise is white Gaussian with standard deviation ``noise_ratio`` times each
channel's clean RMS value. Harmonics are added as ``a_c cos(2π f t + ϕ)`` per channel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import linalg, signal

from railmodal.errors import InputError
from railmodal.recording import Channel, Recording


@dataclass(frozen=True)
class ModalModel:
    """Modal model of the structure that the generator excites.

    Parameters
    ----------
    frequencies_hz : numpy.ndarray
        Undamped natural frequencies in Hz, ``(n_modes,)``.
    damping_ratios : numpy.ndarray
        Viscous damping ratios (dimensionless, 0 < ζ < 1), ``(n_modes,)``.
    shapes : numpy.ndarray
        Real mode shapes as columns, ``(n_channels, n_modes)`` (acceleration per unit modal
        acceleration, dimensionless).
    participation : numpy.ndarray, optional
        Modal force of each input, ``(n_modes, n_inputs)`` (N of modal force per unit input);
        defaults to the identity (one independent unit white force per mode).
    """

    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    shapes: np.ndarray
    participation: np.ndarray | None = None

    def __post_init__(self) -> None:
        f = np.atleast_1d(np.asarray(self.frequencies_hz, dtype=float))
        z = np.atleast_1d(np.asarray(self.damping_ratios, dtype=float))
        phi = np.asarray(self.shapes, dtype=float)
        if phi.ndim == 1:
            phi = phi[:, None]
        if f.shape != z.shape or phi.shape[1] != f.size:
            raise InputError(
                f"{f.size} frequencies, {z.size} damping ratios and {phi.shape[1]} shapes; "
                "expected one of each per mode",
                field="modal_model",
            )
        if np.any(f <= 0) or np.any((z <= 0) | (z >= 1)):
            raise InputError(
                "frequencies must be > 0 Hz and damping ratios in (0, 1)", field="modal_model"
            )
        gamma = (
            np.eye(f.size)
            if self.participation is None
            else np.asarray(self.participation, dtype=float)
        )
        if gamma.ndim != 2 or gamma.shape[0] != f.size:
            raise InputError(
                f"participation must be (n_modes={f.size}, n_inputs)", field="participation"
            )
        object.__setattr__(self, "frequencies_hz", f)
        object.__setattr__(self, "damping_ratios", z)
        object.__setattr__(self, "shapes", phi)
        object.__setattr__(self, "participation", gamma)

    @property
    def n_modes(self) -> int:
        """Number of modes."""
        return int(self.frequencies_hz.size)

    @property
    def n_channels(self) -> int:
        """Number of output channels."""
        return int(self.shapes.shape[0])

    @property
    def poles(self) -> np.ndarray:
        """Continuous poles with positive imaginary part, rad/s, ``(n_modes,)``."""
        wn = 2 * np.pi * self.frequencies_hz
        z = self.damping_ratios
        return -z * wn + 1j * wn * np.sqrt(1 - z * z)


@dataclass(frozen=True)
class Harmonic:
    """A deterministic sinusoid added to the outputs (e.g. a rotating-machine order).

    Parameters
    ----------
    frequency_hz : float
        Frequency in Hz.
    amplitudes : numpy.ndarray
        Amplitude per channel in the channels' unit (m/s²), ``(n_channels,)``.
    phase_rad : float
        Phase at t = 0 in rad.
    """

    frequency_hz: float
    amplitudes: np.ndarray
    phase_rad: float = 0.0


@dataclass(frozen=True)
class AmbientSettings:
    """Settings of :func:`ambient_accelerations`.

    Parameters
    ----------
    sample_rate_hz : float
        Sampling rate in Hz.
    duration_s : float
        Record length in s.
    noise_ratio : float
        Standard deviation of the white measurement noise as a fraction of each channel's
        clean RMS (0.05 = 5 %).
    harmonics : sequence of Harmonic
        Sinusoids to add.
    """

    sample_rate_hz: float = 1024.0
    duration_s: float = 30.0
    noise_ratio: float = 0.05
    harmonics: Sequence[Harmonic] = field(default_factory=tuple)


def modal_acceleration_filter(
    frequency_hz: float, damping_ratio: float, sample_rate_hz: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold filter from modal force to modal acceleration.

    Parameters
    ----------
    frequency_hz : float
        Undamped natural frequency in Hz.
    damping_ratio : float
        Damping ratio (dimensionless).
    sample_rate_hz : float
        Sampling rate in Hz.

    Returns
    -------
    b : numpy.ndarray
        Numerator of the discrete transfer function (``scipy.signal.lfilter`` convention),
        modal acceleration (m/s²) per unit modal force.
    a : numpy.ndarray
        Denominator, ``(3,)``, monic; its roots are ``exp(s Δt)`` exactly.
    """
    wn = 2 * math.pi * frequency_hz
    dt = 1.0 / sample_rate_hz
    a_c = np.array([[0.0, 1.0], [-wn * wn, -2 * damping_ratio * wn]])
    b_c = np.array([[0.0], [1.0]])
    a_d = linalg.expm(a_c * dt)
    b_d = np.linalg.solve(a_c, (a_d - np.eye(2)) @ b_c)
    c = np.array([[-wn * wn, -2 * damping_ratio * wn]])
    d = np.array([[1.0]])
    num, den = signal.ss2tf(a_d, b_d, c, d)
    return np.asarray(num[0], dtype=float), np.asarray(den, dtype=float)


def ambient_accelerations(
    model: ModalModel,
    settings: AmbientSettings | None = None,
    rng: np.random.Generator | int | None = None,
    channel_names: Sequence[str] | None = None,
) -> Recording:
    """Generate a stationary output-only acceleration record.

    Parameters
    ----------
    model : ModalModel
        Modes, shapes and input participation.
    settings : AmbientSettings, optional
        Sampling rate (Hz), duration (s), noise ratio and harmonics.
    rng : numpy.random.Generator or int, optional
        Random generator or seed.
    channel_names : sequence of str, optional
        Names of the channels (default ``ch1 … chN``).

    Returns
    -------
    Recording
        Accelerations ``(n_channels, n_samples)`` in m/s²; ``metadata["synthetic"]`` holds
        the true frequencies (Hz), damping ratios and noise ratio.
    """
    settings = settings or AmbientSettings()
    rng = np.random.default_rng(rng)
    fs = float(settings.sample_rate_hz)
    n = round(settings.duration_s * fs)
    if n < 16:
        raise InputError("duration too short (fewer than 16 samples)", field="duration_s")
    sigma_min = float(np.min(model.damping_ratios * 2 * np.pi * model.frequencies_hz))
    n_burn = math.ceil(math.log(1e10) / sigma_min * fs)
    gamma = np.asarray(model.participation)
    forces = gamma @ rng.standard_normal((gamma.shape[1], n + n_burn))
    modal = np.empty((model.n_modes, n))
    for r in range(model.n_modes):
        b, a = modal_acceleration_filter(model.frequencies_hz[r], model.damping_ratios[r], fs)
        modal[r] = signal.lfilter(b, a, forces[r])[n_burn:]
    clean = model.shapes @ modal
    rms = np.sqrt(np.mean(clean * clean, axis=1, keepdims=True))
    data = clean + settings.noise_ratio * rms * rng.standard_normal(clean.shape)
    t = np.arange(n) / fs
    for harmonic in settings.harmonics:
        amplitude = np.broadcast_to(np.asarray(harmonic.amplitudes, float), (model.n_channels,))
        data += (
            amplitude[:, None]
            * np.cos(2 * np.pi * harmonic.frequency_hz * t + harmonic.phase_rad)[None, :]
        )
    names = list(channel_names) if channel_names else [f"ch{i + 1}" for i in range(len(data))]
    return Recording(
        data=data,
        sample_rate_hz=fs,
        channels=tuple(Channel(name, unit="m/s^2") for name in names),
        metadata={
            "synthetic": {
                "frequencies_hz": model.frequencies_hz.tolist(),
                "damping_ratios": model.damping_ratios.tolist(),
                "noise_ratio": settings.noise_ratio,
                "harmonics_hz": [h.frequency_hz for h in settings.harmonics],
            }
        },
    )


def bogie_frame_model(
    n_channels: int = 18, rng: np.random.Generator | int | None = 0
) -> ModalModel:
    """The six-mode test model of the OMA benchmark (REFERENCES §5).

    Modes at 43.8, 62.0, 82.8, 84.2, 102.6 and 118.0 Hz with damping 1.2, 0.8, 1.5, 1.0,
    2.0 and 2.5 %; random real shapes with the 82.8/84.2 Hz pair made exactly orthogonal.

    Parameters
    ----------
    n_channels : int
        Number of output channels (≥ 6).
    rng : numpy.random.Generator or int, optional
        Generator or seed for the shapes.

    Returns
    -------
    ModalModel
        Model with unit participation of one independent input per mode.
    """
    rng = np.random.default_rng(rng)
    frequencies = np.array([43.8, 62.0, 82.8, 84.2, 102.6, 118.0])
    damping = np.array([0.012, 0.008, 0.015, 0.010, 0.020, 0.025])
    shapes = rng.standard_normal((n_channels, frequencies.size))
    pair = shapes[:, 2:4]
    q, _ = np.linalg.qr(pair)
    shapes[:, 2:4] = q * np.linalg.norm(pair, axis=0)
    shapes /= np.max(np.abs(shapes), axis=0)
    return ModalModel(frequencies, damping, shapes)
