"""A corpus of ambient records of *physical* structures, exact in discrete time, with truth.

Unlike :mod:`railmodal.oma.synthetic` (a sum of modal oscillators with real shapes, white
forces, many channels), each record here is the response of a lumped mass–spring–dashpot
structure, so that the identification is tested on data it was not built on:

* **Structure.** Two chains ``A`` and ``B`` of three masses each (``a1–a2–a3``,
  ``b1–b2–b3``; ``a1``/``b1`` tied to the ground), chain ``B`` stiffer by ``mistuning``, the
  free ends ``a3–b3`` joined by a weak spring of ``coupling`` times the chain stiffness:
  every chain mode becomes a *close pair* (0.5–1.5 % apart). Optionally a small
  *local* resonator (5 % of a chain mass) hangs on ``a2``: a mode seen mostly by one sensor.
  DOF order ``[a1, a2, a3, b1, b2, b3, (local)]``, displacements in m, positive in the same
  direction for all masses.
* **Damping** is non-proportional: a Rayleigh part plus discrete dashpots ``a1``–ground and
  ``b2``–``b3``, so the modes are complex.
* **Input.** Independent pink forces (power ∝ 1/f over three decades of the sample rate;
  the IIR filter of J. O. Smith) on every mass, held constant over each sample.
* **Exact discretisation.** With the state ``x = [u; u̇]`` and the zero-order-held force,
  ``x[k+1] = e^{A_c Δt} x[k] + A_c⁻¹(e^{A_c Δt} − I) B f[k]`` is the exact sampled solution;
  the accelerations ``ÿ = −M⁻¹(K u + C u̇) + M⁻¹ f`` include the feedthrough of the force.
  The recursion is run in the eigenbasis of ``e^{A_c Δt}`` (the same recursion, diagonal:
  one complex first-order filter per state), after a burn-in that decays every transient to
  ``1e-8``.
* **Truth.** The poles are the eigenvalues ``s`` of ``A_c``: frequency ``|s| / 2π`` Hz,
  damping ``−Re s / |s|``; shapes are the complex displacement parts of the eigenvectors at
  the sensors (acceleration shapes equal them up to the factor ``s²``).
* **Disturbances.** Sensor noise (``noise_ratio`` × each channel's RMS, white), a force line
  whose frequency drifts linearly over the record (wheel polygon at changing speed),
  mains hum added electrically to a subset of channels, a dead (all-zero) channel and a
  clipped channel (flat tops at ``clip_sigma`` standard deviations).

:data:`CORPUS` lists the cases; ``held_out`` cases were kept aside while the defaults were
first tuned (they have been evaluated since, see ``tests/test_oma_corpus.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import linalg, signal

from railmodal.errors import InputError
from railmodal.recording import Channel, Recording

DOF_NAMES = ("a1", "a2", "a3", "b1", "b2", "b3", "local")
"""Degrees of freedom in order (``local`` only when the case has a local resonator)."""

_PINK_B = np.array([0.049922035, -0.095993537, 0.050612699, -0.004408786])
_PINK_A = np.array([1.0, -2.494956002, 2.017265875, -0.522189400])


@dataclass(frozen=True)
class CorpusCase:
    """One generated record of the corpus.

    Parameters
    ----------
    name : str
        Case name.
    sample_rate_hz : float
        Sample rate in Hz.
    duration_s : float
        Record length in s.
    band_hz : tuple of float
        Band of interest ``(fmin, fmax)`` in Hz given to the analysis.
    first_frequency_hz : float
        Sets the chain stiffness so that a single chain's first mode is near this (Hz).
    mistuning : float
        Relative extra stiffness of chain ``B`` (dimensionless, 0.01 = 1 %).
    coupling : float
        Coupling spring ``a3``–``b3`` relative to the chain stiffness (dimensionless).
    sensors : tuple of str
        DOF names measured (see :data:`DOF_NAMES`), one channel each.
    local_frequency_hz : float, optional
        Tuning frequency (Hz) of a local resonator on ``a2`` (none when omitted).
    drift_hz : tuple of float, optional
        Start and end frequency (Hz) of a force line on ``a2`` and ``b2`` that drifts
        linearly over the record.
    drift_force : float
        Amplitude of the drifting force relative to the RMS of one random force
        (dimensionless).
    hum_hz : float, optional
        Mains hum frequency (Hz) added to ``hum_channels``.
    hum_channels : tuple of int
        Channel indices (0-based) carrying the hum.
    hum_ratio : float
        Hum amplitude relative to each hum channel's RMS.
    dead_channel : int, optional
        Channel index set to zero.
    clipped_channel : int, optional
        Channel index clipped at ``clip_sigma`` standard deviations.
    clip_sigma : float
        Clipping level in standard deviations of the channel (dimensionless).
    noise_ratio : float
        Sensor noise RMS relative to each channel's clean RMS.
    seed : int
        Random seed.
    held_out : bool
        True when the case was kept aside until the end (no tuning on it).
    """

    name: str
    sample_rate_hz: float
    duration_s: float
    band_hz: tuple[float, float]
    first_frequency_hz: float
    mistuning: float
    coupling: float
    sensors: tuple[str, ...] = ("a1", "a3", "b1", "b3")
    local_frequency_hz: float | None = None
    drift_hz: tuple[float, float] | None = None
    drift_force: float = 3.0
    hum_hz: float | None = None
    hum_channels: tuple[int, ...] = ()
    hum_ratio: float = 0.5
    dead_channel: int | None = None
    clipped_channel: int | None = None
    clip_sigma: float = 2.5
    noise_ratio: float = 0.3
    seed: int = 0
    held_out: bool = False


@dataclass(frozen=True)
class Structure:
    """Mass, stiffness and damping matrices of a case.

    Parameters
    ----------
    mass : numpy.ndarray
        Mass matrix ``M`` in kg, ``(n_dof, n_dof)`` (diagonal).
    stiffness : numpy.ndarray
        Stiffness matrix ``K`` in N/m, ``(n_dof, n_dof)``.
    damping : numpy.ndarray
        Viscous damping matrix ``C`` in N·s/m, ``(n_dof, n_dof)`` (non-proportional).
    dof_names : tuple of str
        Name of each DOF in the matrices' order, a prefix of :data:`DOF_NAMES`
        (displacements in m, all positive in the same direction).
    """

    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    dof_names: tuple[str, ...]


@dataclass(frozen=True)
class TrueModes:
    """Exact modes of a structure.

    Parameters
    ----------
    frequencies_hz : numpy.ndarray
        ``|s| / 2π`` in Hz, ascending.
    damping_ratios : numpy.ndarray
        ``−Re s / |s|``.
    shapes : numpy.ndarray
        Complex shapes at the sensors ``(n_sensors, n_modes)``, unit norm.
    """

    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    shapes: np.ndarray


def build_structure(case: CorpusCase) -> Structure:
    """Build the matrices of the two coupled chains (and the local resonator) of a case.

    Parameters
    ----------
    case : CorpusCase
        The case (first frequency in Hz, mistuning, coupling, damping, local resonator).

    Returns
    -------
    Structure
        ``M`` (kg), ``K`` (N/m), ``C`` (N·s/m) in the DOF order
        ``[a1, a2, a3, b1, b2, b3, (local)]``.
    """
    masses = [1.0, 0.9, 0.8, 1.0, 0.9, 0.8]
    names = list(DOF_NAMES[:6])
    if case.local_frequency_hz is not None:
        masses.append(0.05)
        names.append("local")
    n = len(masses)
    # chain stiffness: first mode of a 3-mass fixed-free chain with equal k is ≈ 0.445 √(k/m)
    k = (2 * np.pi * case.first_frequency_hz / 0.445) ** 2 * 0.9
    stiffness = np.zeros((n, n))

    def spring(i: int, j: int | None, value: float) -> None:
        stiffness[i, i] += value
        if j is not None:
            stiffness[j, j] += value
            stiffness[i, j] -= value
            stiffness[j, i] -= value

    for offset, scale in ((0, 1.0), (3, 1.0 + case.mistuning)):
        spring(offset, None, 1.2 * k * scale)
        spring(offset, offset + 1, 1.0 * k * scale)
        spring(offset + 1, offset + 2, 0.8 * k * scale)
    spring(2, 5, case.coupling * k)
    if case.local_frequency_hz is not None:
        spring(1, 6, 0.05 * (2 * np.pi * case.local_frequency_hz) ** 2)
    mass = np.diag(masses)
    # Rayleigh part for ≈ 1 % at the first mode and ≈ 1.5 % higher up, plus two dashpots
    w1 = 2 * np.pi * case.first_frequency_hz
    damping = 0.008 * w1 * mass + 0.003 / w1 * stiffness
    c_ground = 0.03 * np.sqrt(k * 1.0)
    damping[0, 0] += c_ground
    c_pair = 0.015 * np.sqrt(k * 0.9)
    for i, j in ((4, 5),):
        damping[i, i] += c_pair
        damping[j, j] += c_pair
        damping[i, j] -= c_pair
        damping[j, i] -= c_pair
    if case.local_frequency_hz is not None:
        c_local = 2 * 0.02 * 0.05 * 2 * np.pi * case.local_frequency_hz
        damping[1, 1] += c_local
        damping[6, 6] += c_local
        damping[1, 6] -= c_local
        damping[6, 1] -= c_local
    return Structure(mass, stiffness, damping, tuple(names))


def _state_matrix(structure: Structure) -> tuple[np.ndarray, np.ndarray]:
    n = structure.mass.shape[0]
    m_inv = np.linalg.inv(structure.mass)
    a_c = np.zeros((2 * n, 2 * n))
    a_c[:n, n:] = np.eye(n)
    a_c[n:, :n] = -m_inv @ structure.stiffness
    a_c[n:, n:] = -m_inv @ structure.damping
    b_c = np.zeros((2 * n, n))
    b_c[n:] = m_inv
    return a_c, b_c


def true_modes(case: CorpusCase) -> TrueModes:
    """Return the exact poles and complex sensor shapes of a case's structure.

    Parameters
    ----------
    case : CorpusCase
        The case; its ``sensors`` select the shape rows.

    Returns
    -------
    TrueModes
        Frequencies ``|s| / 2π`` in Hz (ascending), damping ratios ``−Re s / |s|``
        (dimensionless) and unit-norm complex displacement shapes at the sensors.
    """
    structure = build_structure(case)
    a_c, _ = _state_matrix(structure)
    values, vectors = linalg.eig(a_c)
    keep = values.imag > 0
    values, vectors = values[keep], vectors[:, keep]
    order = np.argsort(np.abs(values))
    values, vectors = values[order], vectors[:, order]
    rows = [structure.dof_names.index(s) for s in case.sensors]
    shapes = vectors[rows]
    shapes = shapes / np.linalg.norm(shapes, axis=0, keepdims=True)
    return TrueModes(np.abs(values) / (2 * np.pi), -values.real / np.abs(values), shapes)


def simulate_accelerations(
    structure: Structure, force: np.ndarray, sample_rate_hz: float
) -> np.ndarray:
    """Exact sampled accelerations (m/s², all DOFs) for forces held over each sample.

    Parameters
    ----------
    structure : Structure
        Matrices (kg, N/m, N·s/m).
    force : numpy.ndarray
        Force on every DOF ``(n_dof, n_samples)`` in N, constant over each sample interval.
    sample_rate_hz : float
        Rate in Hz.

    Returns
    -------
    numpy.ndarray
        ``ÿ[k] = −M⁻¹(K u[k] + C u̇[k]) + M⁻¹ f[k]`` for a structure at rest at ``k = 0``.
    """
    dt = 1.0 / sample_rate_hz
    a_c, b_c = _state_matrix(structure)
    n = structure.mass.shape[0]
    aug = np.zeros((3 * n, 3 * n))  # exact zero-order hold from one matrix exponential
    aug[: 2 * n, : 2 * n] = a_c * dt
    aug[: 2 * n, 2 * n :] = b_c * dt
    exp_aug = linalg.expm(aug)
    a_d, b_d = exp_aug[: 2 * n, : 2 * n], exp_aug[: 2 * n, 2 * n :]
    # diagonal recursion z[k+1] = λ z[k] + g[k]  ⇔  x[k+1] = A_d x[k] + B_d f[k]
    lam, vec = np.linalg.eig(a_d)
    g = np.linalg.solve(vec, b_d @ force)
    z = np.empty_like(g)
    for i in range(lam.size):
        z[i] = signal.lfilter([0.0, 1.0], [1.0, -lam[i]], g[i])  # state before f[k]
    states = np.real(vec @ z)
    m_inv = np.linalg.inv(structure.mass)
    acc = -m_inv @ (structure.stiffness @ states[:n] + structure.damping @ states[n:])
    return acc + m_inv @ force


def generate(case: CorpusCase) -> Recording:
    """Generate the ambient record of a case, exact in discrete time.

    Parameters
    ----------
    case : CorpusCase
        The case: structure, sample rate (Hz), duration (s), seed and disturbances.

    Returns
    -------
    Recording
        Accelerations in m/s² at ``case.sensors`` (channels named after the DOFs), with
        sensor noise, drifting force line, hum, dead and clipped channel as the case asks;
        ``metadata["corpus_case"]`` is the case's name.

    Raises
    ------
    InputError
        If a sensor names no DOF of the structure.
    """
    structure = build_structure(case)
    for sensor in case.sensors:
        if sensor not in structure.dof_names:
            raise InputError(f"no DOF {sensor!r} in this structure", field="sensors")
    rng = np.random.default_rng(case.seed)
    fs = float(case.sample_rate_hz)
    dt = 1.0 / fs
    n = structure.mass.shape[0]
    a_c, _ = _state_matrix(structure)
    sigma_min = float(np.min(-np.real(np.linalg.eigvals(a_c))))
    n_burn = int(np.ceil(np.log(1e8) / sigma_min * fs))
    n_keep = round(case.duration_s * fs)
    n_total = n_burn + n_keep
    white = rng.standard_normal((n, n_total))
    force = signal.lfilter(_PINK_B, _PINK_A, white, axis=1)
    force /= np.std(force[:, n_burn:], axis=1, keepdims=True)
    if case.drift_hz is not None:
        t = np.arange(n_total) * dt - n_burn * dt
        f0, f1 = case.drift_hz
        phase = 2 * np.pi * (f0 * t + 0.5 * (f1 - f0) * t**2 / case.duration_s)
        line = case.drift_force * np.sqrt(2) * np.cos(phase)
        force[structure.dof_names.index("a2")] += line
        force[structure.dof_names.index("b2")] += 0.7 * line
    acc = simulate_accelerations(structure, force, fs)
    rows = [structure.dof_names.index(s) for s in case.sensors]
    clean = acc[rows, n_burn:]
    rms = np.sqrt(np.mean(clean**2, axis=1, keepdims=True))
    data = clean + case.noise_ratio * rms * rng.standard_normal(clean.shape)
    t = np.arange(n_keep) * dt
    if case.hum_hz is not None:
        for c in case.hum_channels:
            data[c] += (
                case.hum_ratio
                * rms[c, 0]
                * np.sqrt(2)
                * np.cos(2 * np.pi * case.hum_hz * t + rng.uniform(0, 2 * np.pi))
            )
    if case.clipped_channel is not None:
        c = case.clipped_channel
        level = case.clip_sigma * np.std(data[c])
        data[c] = np.clip(data[c], -level, level)
    if case.dead_channel is not None:
        data[case.dead_channel] = 0.0
    channels = tuple(Channel(s, unit="m/s^2") for s in case.sensors)
    return Recording(
        data=data, sample_rate_hz=fs, channels=channels, metadata={"corpus_case": case.name}
    )


def _case(
    name: str,
    rate_band_first_mistuning: tuple[float, tuple[float, float], float, float],
    seed: int,
    **options: Any,
) -> CorpusCase:
    """A 600 s case with the chain coupling 0.003.

    ``rate_band_first_mistuning`` is ``(sample_rate_hz, band_hz, first_frequency_hz,
    mistuning)`` (Hz, Hz, Hz, relative); ``options`` are further :class:`CorpusCase` fields.
    """
    rate, band, first, mistuning = rate_band_first_mistuning
    return CorpusCase(name, rate, 600.0, band, first, mistuning, 0.003, seed=seed, **options)


CORPUS: tuple[CorpusCase, ...] = (
    _case("pairs_pink_100hz", (100.0, (2.0, 25.0), 4.0, 0.016), 11),
    _case(
        "local_drift_hum_200hz",
        (200.0, (3.0, 45.0), 6.0, 0.020),
        12,
        sensors=("a1", "a3", "b3", "local"),
        local_frequency_hz=9.0,
        drift_hz=(30.0, 34.0),
        hum_hz=50.0,
        hum_channels=(1, 2),
    ),
    _case(
        "dead_clipped_128hz",
        (128.0, (2.0, 30.0), 5.0, 0.024),
        13,
        sensors=("a1", "a2", "a3", "b3"),
        dead_channel=1,
        clipped_channel=3,
    ),
    _case(
        "heldout_drift_dead_150hz",
        (150.0, (2.0, 35.0), 4.5, 0.018),
        21,
        drift_hz=(26.0, 29.0),
        dead_channel=0,
        held_out=True,
    ),
    _case(
        "heldout_local_clip_hum_120hz",
        (120.0, (2.0, 30.0), 5.5, 0.022),
        22,
        sensors=("a2", "a3", "b3", "local"),
        local_frequency_hz=12.0,
        hum_hz=50.0,
        hum_channels=(0,),
        clipped_channel=2,
        held_out=True,
    ),
)
"""The generated cases; the last two are held out."""
