"""Motion-mode energy method (MEM): which damped modes carry a free vibration's energy.

With the state ``x = [q; q̇]`` (2n), ``A = Φ Λ Φ⁻¹`` (:func:`railmodal.vehicle.modes.
state_matrix`) and the state measured from the static equilibrium, ``x̃ = x - x_st``, the
modal coordinates are ``η = Φ⁻¹ x̃``. The contribution of an oscillating mode (eigenvalue
``λ_i`` with ``Im λ_i > 0`` and its conjugate) is ``x_i(t) = 2 Re{φ_i η_i(t)}``; that of an
overdamped mode is the sum over its two real eigenvalues. The contributions add up to
``x̃`` exactly. Each contribution's mechanical energy is::

    E_i(t) = ½ q̇_iᵀ M q̇_i + ½ q_iᵀ K q_i          (J)

and its contribution ratio ``r_i(t) = E_i / Σ_j E_j``; over a time window,
``r̄_i = ∫E_i dt / Σ_j ∫E_j dt``. With non-proportional damping the modes are not
orthogonal in energy, so ``Σ E_i`` differs from the total energy ``½q̇ᵀMq̇ + ½qᵀKq``
(both are returned); ratios are normalized by ``Σ E_i`` (Zhang, Wang & Du, Vehicle
System Dynamics 52(1), 2014, describe the method).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railmodal.errors import InputError
from railmodal.vehicle.model import VehicleModel
from railmodal.vehicle.modes import VehicleModes


@dataclass(frozen=True, eq=False)
class ModalEnergy:
    """Energy of each damped mode over time.

    Attributes
    ----------
    time_s : numpy.ndarray
        Sample times (T,), s.
    labels : tuple of str
        Mode labels, in the order of the damped :class:`~railmodal.modal.ModeSet`.
    energy_j : numpy.ndarray
        ``E_i(t)``, ``(n_modes, T)``, J.
    total_energy_j : numpy.ndarray
        Mechanical energy of the whole state ``½q̇ᵀMq̇ + ½qᵀKq`` (T,), J.
    """

    time_s: np.ndarray
    labels: tuple[str, ...]
    energy_j: np.ndarray
    total_energy_j: np.ndarray

    @property
    def modal_energy_sum_j(self) -> np.ndarray:
        """``Σ_i E_i(t)`` (T,), J."""
        return self.energy_j.sum(axis=0)

    @property
    def ratio(self) -> np.ndarray:
        """Contribution ratios ``r_i(t) = E_i / Σ_j E_j``, ``(n_modes, T)``.

        Dimensionless; 0 where no energy is left.
        """
        total = self.modal_energy_sum_j
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(total > 0, self.energy_j / np.where(total > 0, total, 1.0), 0.0)

    def window_shares(
        self, start_s: float | None = None, stop_s: float | None = None
    ) -> np.ndarray:
        """Return the energy shares ``∫E_i dt / Σ_j ∫E_j dt`` over a time window.

        Parameters
        ----------
        start_s, stop_s : float, optional
            Window limits in s (``start_s ≤ t ≤ stop_s``); default the whole record.

        Returns
        -------
        numpy.ndarray
            ``(n_modes,)`` shares (dimensionless, summing to 1; zeros without energy).

        Raises
        ------
        InputError
            The window holds fewer than two samples.
        """
        t = self.time_s
        mask = np.ones(t.size, dtype=bool)
        if start_s is not None:
            mask &= t >= start_s
        if stop_s is not None:
            mask &= t <= stop_s
        if mask.sum() < 2:
            raise InputError(
                f"energy window {start_s}:{stop_s} s holds fewer than two samples",
                field="window",
            )
        integral = np.trapezoid(self.energy_j[:, mask], t[mask], axis=1)
        total = integral.sum()
        return integral / total if total > 0 else np.zeros_like(integral)


def modal_contributions(modes: VehicleModes, state: np.ndarray) -> np.ndarray:
    """Contribution of each damped mode to a state history.

    Parameters
    ----------
    modes : VehicleModes
        Eigen analysis of the model (:func:`railmodal.vehicle.modes.vehicle_modes`).
    state : numpy.ndarray
        ``x̃ = [q - q_st; q̇]`` about the static equilibrium, ``(2n, T)`` (m, rad, m/s,
        rad/s).

    Returns
    -------
    numpy.ndarray
        ``(n_modes, 2n, T)`` real contributions; their sum over modes equals ``state``.
    """
    phi = modes.eigenvectors
    psi = np.linalg.inv(phi)
    out = np.empty((len(modes.state_indices), *state.shape))
    for i, columns in enumerate(modes.state_indices):
        if len(columns) == 1 and modes.eigenvalues[columns[0]].imag > 0:
            k = columns[0]
            eta = psi[k] @ state
            out[i] = 2.0 * np.real(np.outer(phi[:, k], eta))
        else:
            total = np.zeros(state.shape, dtype=complex)
            for k in columns:
                total += np.outer(phi[:, k], psi[k] @ state)
            out[i] = total.real
    return out


def modal_energies(model: VehicleModel, modes: VehicleModes, state: np.ndarray) -> np.ndarray:
    """``E_i(t)`` of each mode's contribution, without forming the contributions.

    With ``W = blkdiag(K, M)`` and ``x_i = φη + conj(φη)`` for an oscillating mode,
    ``E_i = ½ x_iᵀ W x_i = Re(η² φᵀWφ) + |η|² φᴴWφ``; for an overdamped mode
    ``x_i = Σ_k φ_k η_k`` over its two real eigenvalues and ``E_i = ½ ηᵀ (Φᵀ W Φ) η``.

    Parameters
    ----------
    model : VehicleModel
        The model (for ``M`` and ``K``).
    modes : VehicleModes
        Its eigen analysis.
    state : numpy.ndarray
        ``x̃`` about the static equilibrium, ``(2n, T)``.

    Returns
    -------
    numpy.ndarray
        ``(n_modes, T)`` energies in J.
    """
    n = model.n_dof
    weight = np.zeros((2 * n, 2 * n))
    weight[:n, :n] = model.stiffness
    weight[n:, n:] = model.mass
    phi = modes.eigenvectors
    psi = np.linalg.inv(phi)
    out = np.empty((len(modes.state_indices), state.shape[1]))
    flat = [k for columns in modes.state_indices for k in columns]
    eta_all = (psi[flat].real @ state) + 1j * (psi[flat].imag @ state)  # (Σ|S|, T)
    start = 0
    for i, columns in enumerate(modes.state_indices):
        cols = list(columns)
        eta = eta_all[start : start + len(cols)]
        start += len(cols)
        if len(cols) == 1 and modes.eigenvalues[cols[0]].imag > 0:
            vec = phi[:, cols[0]]
            a = vec @ weight @ vec
            b = np.real(np.conj(vec) @ weight @ vec)
            out[i] = np.real(eta[0] ** 2 * a) + np.abs(eta[0]) ** 2 * b
        else:
            gram = phi[:, cols].T @ weight @ phi[:, cols]
            out[i] = 0.5 * np.real(np.einsum("at,ab,bt->t", eta, gram, eta))
    return out


def motion_mode_energy(
    model: VehicleModel,
    modes: VehicleModes,
    time_s: np.ndarray,
    displacement: np.ndarray,
    velocity: np.ndarray,
) -> ModalEnergy:
    """Motion-mode energy of a response measured from the static equilibrium.

    Parameters
    ----------
    model : VehicleModel
        The model (for ``M`` and ``K``).
    modes : VehicleModes
        Its eigen analysis.
    time_s : numpy.ndarray
        Sample times (T,), s.
    displacement : numpy.ndarray
        ``q - q_st`` (T, n): m and rad, **about the static equilibrium** (otherwise the
        static offset leaks into the modes).
    velocity : numpy.ndarray
        ``q̇`` (T, n): m/s and rad/s.

    Returns
    -------
    ModalEnergy
        Per motion mode, the energy history (J) and its contribution ratios.
    """
    q = np.asarray(displacement, dtype=float)
    v = np.asarray(velocity, dtype=float)
    n = model.n_dof
    if q.shape != v.shape or q.ndim != 2 or q.shape[1] != n:
        raise InputError(
            f"displacement and velocity must both be (T, {n}); got {q.shape} and {v.shape}",
            field="displacement",
        )
    state = np.concatenate([q.T, v.T], axis=0)
    energy = modal_energies(model, modes, state)
    total = 0.5 * (np.sum(v * (v @ model.mass), axis=1) + np.sum(q * (q @ model.stiffness), axis=1))
    return ModalEnergy(
        time_s=np.asarray(time_s, dtype=float),
        labels=tuple(modes.damped.labels),
        energy_j=energy,
        total_energy_j=total,
    )
