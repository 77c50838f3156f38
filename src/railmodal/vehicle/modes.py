"""Eigen analysis of the vehicle system model: undamped and damped modes, labelled.

Undamped modes solve the symmetric generalized problem ``K φ = ω² M φ``. Damped modes
come from the first-order (state-space) form with state ``x = [q; q̇]``::

    ẋ = A x,   A = [[0, I], [-M⁻¹K, -M⁻¹C]]

whose 2n eigenvalues are complex-conjugate pairs ``λ = -ζω_n ± jω_n√(1-ζ²)`` for
oscillating modes, and pairs of real negative values for overdamped ones. Each
oscillating mode is reported once (the eigenvalue with ``Im λ > 0``); each overdamped
pair is reported once with ``ω_n = √(λ₁λ₂)`` and ``ζ = -(λ₁+λ₂)/(2ω_n) ≥ 1`` (see
:mod:`railmodal.modal`), flagged ``overdamped``.

Shapes are the displacement part of the eigenvectors, normalized to unit modal mass
(``φᴴ M φ = 1``) with the entry that holds the most kinetic energy made real and positive.

Labels come from the kinetic-energy distribution ``e_i = Re(φ_i* (Mφ)_i)`` over the DOFs:
the dominant body and motion (``"carbody bounce"``, ``"equipment roll"``...). When the
dominant DOF belongs to a bogie and the other bogie's same motion holds at least
:data:`PAIR_THRESHOLD` of the pair's energy, the mode is a bogie pair mode, labelled
``"bogies <motion>, in-phase"`` or ``"..., anti-phase"`` from the sign of the two
amplitudes; otherwise ``"front bogie <motion>"`` / ``"rear bogie <motion>"``. Exactly
repeated eigenvalues (e.g. the uncoupled pitch of two identical bogies) are rotated within
their eigenspace so that each mode is localized on one body, which makes the result
deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from railmodal.errors import NumericalError
from railmodal.modal import Mode, ModeSet, mac_matrix
from railmodal.vehicle.model import VehicleModel

PAIR_THRESHOLD = 0.2
"""Minimum share of a bogie pair's energy in the weaker bogie for a pair label."""

_BODY_DISPLAY = {
    "carbody": "carbody",
    "front_bogie": "front bogie",
    "rear_bogie": "rear bogie",
    "equipment": "equipment",
}
_REPEAT_TOL = 1e-7


@dataclass(frozen=True, eq=False)
class VehicleModes:
    """Result of :func:`vehicle_modes`.

    Attributes
    ----------
    undamped : ModeSet
        Modes of ``(K, M)``: ``frequency_hz`` is ω/2π, ``damping_ratio`` the modal
        damping ``φᵀCφ / (2ω)`` of the mass-normalized shape (exact only for proportional
        damping), shapes real.
    damped : ModeSet
        Modes of the state-space form (complex shapes). ``extra`` holds
        ``undamped_frequency_hz`` (the undamped mode with the best MAC) and, for
        overdamped modes, ``decay_rates_1_per_s``.
    eigenvalues : numpy.ndarray
        All 2n state-space eigenvalues (1/s), in the order of ``eigenvectors``.
    eigenvectors : numpy.ndarray
        ``(2n, 2n)`` state-space eigenvectors as columns.
    state_indices : tuple of tuple of int
        For each mode of ``damped`` (same order), the columns of ``eigenvectors`` it is
        made of: one index (the eigenvalue with ``Im λ > 0``; its conjugate is implied) for
        an oscillating mode, two indices (the two real eigenvalues) for an overdamped one.
    """

    undamped: ModeSet
    damped: ModeSet
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    state_indices: tuple[tuple[int, ...], ...]


def state_matrix(model: VehicleModel) -> np.ndarray:
    """Return the first-order system matrix ``A = [[0, I], [-M⁻¹K, -M⁻¹C]]``.

    Parameters
    ----------
    model : VehicleModel
        The assembled model.

    Returns
    -------
    numpy.ndarray
        ``A`` (2n × 2n) for the state ``[q, q̇]``, in 1/s (and 1/s² in the lower left).
    """
    n = model.n_dof
    minv_k = np.linalg.solve(model.mass, model.stiffness)
    minv_c = np.linalg.solve(model.mass, model.damping)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-minv_k, -minv_c]])


def energy_shares(model: VehicleModel, shape: np.ndarray) -> np.ndarray:
    """Return the kinetic-energy share of each DOF in a (complex) mode shape.

    Parameters
    ----------
    model : VehicleModel
        The model (for ``M``).
    shape : numpy.ndarray
        Mode shape ``(n_dof,)`` in m and rad (any scale).

    Returns
    -------
    numpy.ndarray
        ``(n_dof,)`` shares, dimensionless, summing to 1 (zeros for a zero shape).
    """
    phi = np.asarray(shape, dtype=complex)
    energy = np.real(np.conj(phi) * (model.mass @ phi))
    energy = np.clip(energy, 0.0, None)
    total = energy.sum()
    return energy / total if total > 0 else energy


def label_mode(model: VehicleModel, shape: np.ndarray) -> tuple[str, float]:
    """Label a mode by its dominant body and motion.

    Parameters
    ----------
    model : VehicleModel
        The model (for ``M`` and the DOF names).
    shape : numpy.ndarray
        Mode shape ``(n_dof,)`` in m and rad (any scale).

    Returns
    -------
    label : str
        E.g. ``"carbody bounce"``, ``"bogies pitch, anti-phase"``.
    share : float
        Kinetic-energy share (0–1) of the dominant DOF (of both bogies for pair modes).
    """
    shares = energy_shares(model, shape)
    dominant = int(np.argmax(shares))
    body, motion = model.dof_names[dominant].split(".")
    if body in ("front_bogie", "rear_bogie"):
        other = "rear_bogie" if body == "front_bogie" else "front_bogie"
        j = model.dof_index(f"{other}.{motion}")
        pair = shares[dominant] + shares[j]
        if pair > 0 and shares[j] / pair >= PAIR_THRESHOLD:
            product = np.real(shape[dominant] * np.conj(shape[j]))
            phase = "in-phase" if product > 0 else "anti-phase"
            return f"bogies {motion}, {phase}", float(pair)
    return f"{_BODY_DISPLAY[body]} {motion}", float(shares[dominant])


def _localize_repeated(
    model: VehicleModel, values: np.ndarray, vectors: np.ndarray, n: int
) -> np.ndarray:
    """Rotate eigenvectors of (numerically) repeated eigenvalues to localize them.

    ``vectors`` has the displacement part in its first ``n`` rows. Within a cluster of
    equal eigenvalues, the basis is replaced by the eigenvectors of the generalized
    problem ``(Xᴴ M_b X) y = μ (Xᴴ M X) y`` for the first body ``b`` that takes part,
    so that each resulting vector lies on as few bodies as possible.
    """
    vectors = vectors.copy()
    scale = np.maximum(np.abs(values), 1e-12)
    used = np.zeros(values.size, dtype=bool)
    for i in range(values.size):
        if used[i]:
            continue
        cluster = np.flatnonzero(np.abs(values - values[i]) <= _REPEAT_TOL * scale[i])
        used[cluster] = True
        if cluster.size < 2:
            continue
        x = vectors[:n, cluster]
        total = x.conj().T @ model.mass @ x
        for body in model.bodies:
            mask = np.array([name.startswith(body + ".") for name in model.dof_names])
            mass_body = model.mass * np.outer(mask, mask)
            part = x.conj().T @ mass_body @ x
            if np.trace(part).real > 1e-9 * np.trace(total).real:
                _, rotation = scipy.linalg.eigh(part, total)
                vectors[:, cluster] = vectors[:, cluster] @ rotation
                break
    return vectors


def _normalize(model: VehicleModel, shape: np.ndarray) -> np.ndarray:
    """Unit modal mass, dominant-energy entry real and positive."""
    modal_mass = np.real(np.conj(shape) @ model.mass @ shape)
    shape = shape / np.sqrt(modal_mass)
    dominant = int(np.argmax(energy_shares(model, shape)))
    phase = shape[dominant] / abs(shape[dominant])
    return shape / phase


def _unique_labels(modes: list[Mode]) -> list[Mode]:
    counts: dict[str, int] = {}
    out = []
    for mode in modes:
        counts[mode.label] = counts.get(mode.label, 0) + 1
        if counts[mode.label] > 1:
            mode = mode.with_label(f"{mode.label} ({counts[mode.label]})")
        out.append(mode)
    return out


def _labelled_mode(
    model: VehicleModel,
    phi: np.ndarray,
    omega_rad_s: float,
    zeta: float,
    damped_frequency_hz: float,
    overdamped: bool = False,
    extra: dict[str, Any] | None = None,
) -> Mode:
    """A mode of natural frequency ω (rad/s), labelled by :func:`label_mode`."""
    label, share = label_mode(model, phi)
    return Mode(
        frequency_hz=omega_rad_s / (2 * np.pi),
        damping_ratio=zeta,
        shape=phi,
        label=label,
        damped_frequency_hz=damped_frequency_hz,
        overdamped=overdamped,
        dominant_share=share,
        extra={} if extra is None else extra,
    )


def undamped_modes(model: VehicleModel) -> ModeSet:
    """Compute the undamped modes of ``K φ = ω² M φ``, ordered by frequency, labelled.

    Parameters
    ----------
    model : VehicleModel
        The assembled model.

    Returns
    -------
    ModeSet
        Frequencies in Hz, mass-normalised shapes over the DOFs (m, rad), labels.

    Raises
    ------
    NumericalError
        The stiffness matrix is not positive definite (a mechanism).
    """
    omega2, vectors = scipy.linalg.eigh(model.stiffness, model.mass)
    if np.any(omega2 <= 0):
        raise NumericalError(
            "the stiffness matrix is not positive definite: the model has a mechanism"
        )
    vectors = _localize_repeated(
        model, omega2.astype(complex), vectors.astype(complex), model.n_dof
    ).real
    modes = []
    for k in range(model.n_dof):
        omega = float(np.sqrt(omega2[k]))
        phi = _normalize(model, vectors[:, k].astype(complex)).real
        zeta = float(phi @ model.damping @ phi) / (2 * omega)
        # undamped: the "damped" frequency is the natural one (no damping in K φ = ω² M φ)
        modes.append(_labelled_mode(model, phi, omega, zeta, omega / (2 * np.pi)))
    return ModeSet(
        modes=tuple(_unique_labels(modes)),
        coordinates=model.dof_names,
        source="vehicle undamped eigen analysis",
        metadata={"vehicle": model.parameters.name},
    )


def vehicle_modes(model: VehicleModel) -> VehicleModes:
    """Undamped and damped modes of the vehicle system model.

    Parameters
    ----------
    model : VehicleModel
        Assembled model (:func:`railmodal.vehicle.model.build_vehicle_model`).

    Returns
    -------
    VehicleModes
        Undamped and damped modes (Hz, damping ratios, shapes) and the state-space
        eigenvectors.
    """
    n = model.n_dof
    undamped = undamped_modes(model)
    values, vectors = scipy.linalg.eig(state_matrix(model))
    if not np.all(np.isfinite(values)):
        raise NumericalError("the state-space eigenvalue problem did not converge")
    if np.any(values.real > 1e-9 * np.abs(values)):
        raise NumericalError("the model has a non-decaying mode (eigenvalue with Re λ ≥ 0)")
    vectors = _localize_repeated(model, values, vectors, n)
    magnitude = np.abs(values)
    is_real = np.abs(values.imag) <= 1e-9 * magnitude
    oscillating = np.flatnonzero(~is_real & (values.imag > 0))
    real_idx = np.flatnonzero(is_real)

    entries: list[tuple[complex, np.ndarray, dict, bool, tuple[int, ...]]] = []
    for k in oscillating:
        entries.append((values[k], vectors[:n, k], {}, False, (int(k),)))

    # Overdamped: pair the real eigenvalues whose displacement shapes agree best.
    remaining = list(real_idx[np.argsort(-values[real_idx].real)])  # slowest first
    while len(remaining) >= 2:
        first = remaining.pop(0)
        shapes = vectors[:n, remaining]
        scores = mac_matrix(vectors[:n, first], shapes)[0]
        partner = remaining.pop(int(np.argmax(scores)))
        s1, s2 = values[first].real, values[partner].real
        entries.append(
            (
                complex(s1, 0.0),
                vectors[:n, first],
                {"decay_rates_1_per_s": [float(-s1), float(-s2)], "_pair": (s1, s2)},
                True,
                (int(first), int(partner)),
            )
        )
    if remaining:  # cannot happen for real matrices, but never drop a root silently
        k = remaining[0]
        entries.append(
            (
                complex(values[k].real, 0.0),
                vectors[:n, k],
                {"decay_rates_1_per_s": [float(-values[k].real)]},
                True,
                (int(k),),
            )
        )

    undamped_shapes = undamped.shapes
    indices: list[tuple[int, ...]] = []
    modes = []
    for pole, shape, extra, overdamped, columns in entries:
        phi = _normalize(model, shape.astype(complex))
        if overdamped and "_pair" in extra:
            s1, s2 = extra.pop("_pair")
            omega_n = float(np.sqrt(s1 * s2))
            zeta = float(-(s1 + s2) / (2 * omega_n))
            fd_hz = 0.0
        elif overdamped:
            omega_n, zeta, fd_hz = float(-pole.real), 1.0, 0.0
        else:
            omega_n = float(abs(pole))
            zeta = float(-pole.real / abs(pole))
            fd_hz = float(pole.imag / (2 * np.pi))
        match = int(np.argmax(mac_matrix(phi, undamped_shapes)[0]))
        extra = {
            **extra,
            "undamped_frequency_hz": float(undamped.frequencies_hz[match]),
            "pole_real_1_per_s": float(pole.real),
            "pole_imag_rad_per_s": float(pole.imag),
        }
        modes.append(
            _labelled_mode(model, phi, omega_n, zeta, fd_hz, overdamped=overdamped, extra=extra)
        )
        indices.append(columns)
    order = sorted(
        range(len(modes)), key=lambda i: (round(modes[i].frequency_hz, 6), modes[i].label)
    )
    modes = [modes[i] for i in order]
    indices = [indices[i] for i in order]
    damped = ModeSet(
        modes=tuple(_unique_labels(modes)),
        coordinates=model.dof_names,
        source="vehicle damped eigen analysis (state space)",
        metadata={"vehicle": model.parameters.name},
    )
    return VehicleModes(
        undamped=undamped,
        damped=damped,
        eigenvalues=values,
        eigenvectors=vectors,
        state_indices=tuple(indices),
    )
