"""Mode shapes by least-squares frequency-domain fitting (LSFD) and their quality indicators.

Fits Eq. (8) of the bogie-frame OMA paper to the positive power spectra with the poles and
participation factors held fixed:

    H_o(ω) = Σ_i [ φ_oi l_iᵀ / (1 − λ_i z) + φ_oi* l_iᴴ / (1 − λ_i* z) ] − LR_o / ω² + UR_o

with ``z = exp(−jωΔt)`` and ``λ_i = exp((s_i − α) Δt)`` — the discrete-time form of the
modal sum ``φ lᵀ / (jω − s)`` that is exact for the half spectrum of sampled, exponentially
windowed correlations (``α`` the window's decay rate, 1/s). ``LR`` (lower residual, for
modes below the band) and ``UR`` (upper residual) are complex ``1 × n_references`` per output.
The unknowns enter linearly; the design matrix is the same for every output, so one real
least-squares solve with ``n_outputs`` right-hand sides gives all global shapes.

Quality indicators: MPC and MPD (:func:`railmodal.modal.modal_phase_collinearity`,
:func:`railmodal.modal.mean_phase_deviation`) and the *complexity*: the fraction of the
shape's energy off its best-fit real line, ``λ_min / (λ_min + λ_max)`` of the 2 × 2 matrix of
real and imaginary parts (0 for a real shape, 0.5 for circular scatter).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from railmodal.errors import InputError
from railmodal.modal import mean_phase_deviation, modal_phase_collinearity
from railmodal.signal.spectra import CrossSpectra


@dataclass(frozen=True)
class ShapeFit:
    """Result of :func:`lsfd_shapes`.

    Parameters
    ----------
    shapes : numpy.ndarray
        Complex shapes ``(n_channels, n_modes)``, each scaled so its largest entry is 1.
    lower_residuals, upper_residuals : numpy.ndarray
        ``LR`` and ``UR`` of Eq. (8), ``(n_channels, n_references)`` complex (units²·s·rad²/s²
        and units²·s).
    relative_residual : float
        ``‖H − H_fit‖ / ‖H‖`` over the fitted lines.
    """

    shapes: np.ndarray
    lower_residuals: np.ndarray
    upper_residuals: np.ndarray
    relative_residual: float


def normalize_shape(shape: np.ndarray) -> np.ndarray:
    """Scale a complex shape so that its largest-magnitude entry is real and equal to 1.

    Parameters
    ----------
    shape : numpy.ndarray
        Complex mode shape, one entry per channel, ``(n_channels,)`` (any unit).

    Returns
    -------
    numpy.ndarray
        ``shape`` divided by its largest-magnitude entry (dimensionless); unchanged if all
        entries are zero.
    """
    peak = shape[np.argmax(np.abs(shape))]
    return shape / peak if peak != 0 else shape


def shape_complexity(shape: np.ndarray) -> float:
    """Return the fraction of the shape's energy off its best real line.

    The smaller eigenvalue over the sum of both eigenvalues of the 2 × 2 matrix of the real
    and imaginary parts' inner products.

    Parameters
    ----------
    shape : numpy.ndarray
        Complex mode shape, ``(n_channels,)`` (any unit).

    Returns
    -------
    float
        Complexity, dimensionless: 0 for a real (normal) mode … 0.5 for a circular one; 0
        for a zero shape.
    """
    phi = np.asarray(shape, dtype=complex).reshape(-1)
    re, im = phi.real, phi.imag
    lam = np.linalg.eigvalsh(np.array([[re @ re, re @ im], [re @ im, im @ im]]))
    total = lam.sum()
    return float(lam[0] / total) if total > 0 else 0.0


def shape_indicators(shape: np.ndarray) -> dict[str, float]:
    """Return the MPC, MPD and complexity of one shape.

    Parameters
    ----------
    shape : numpy.ndarray
        Complex mode shape, ``(n_channels,)`` (any unit).

    Returns
    -------
    dict of str to float
        ``mpc`` (modal phase collinearity, dimensionless 0–1, 1 for a real mode), ``mpd``
        (mean phase deviation in degrees, 0 for a real mode) and ``complexity`` (see
        :func:`shape_complexity`, 0–0.5).
    """
    return {
        "mpc": modal_phase_collinearity(shape),
        "mpd": mean_phase_deviation(shape),
        "complexity": shape_complexity(shape),
    }


def lsfd_shapes(
    spectra: CrossSpectra,
    poles: Sequence[complex],
    participation: np.ndarray,
    fmin_hz: float,
    fmax_hz: float,
    residuals: bool = True,
) -> ShapeFit:
    """Global mode shapes on all channels by LSFD (Eq. 8).

    Parameters
    ----------
    spectra : CrossSpectra
        Positive power spectra ``(n_lines, n_channels, n_references)``.
    poles : sequence of complex
        True (window-corrected) continuous poles ``σ + jω_d`` in rad/s, ``Im > 0``.
    participation : numpy.ndarray
        Participation vectors ``(n_modes, n_references)``.
    fmin_hz, fmax_hz : float
        Fitted band in Hz.
    residuals : bool
        Include the lower and upper residual terms.

    Returns
    -------
    ShapeFit
        The fitted shapes ``(n_channels, n_modes)`` (largest entry 1 each), the lower and
        upper residual terms and the relative residual of the fit.
    """
    s = np.asarray(poles, dtype=complex).reshape(-1)
    l_mat = np.asarray(participation, dtype=complex)
    if l_mat.shape != (s.size, spectra.n_references):
        raise InputError(
            f"participation must be (n_modes={s.size}, n_references={spectra.n_references})",
            field="participation",
        )
    band = spectra.band(fmin_hz, fmax_hz)
    omega = 2 * np.pi * band.frequencies_hz
    dt = 1.0 / spectra.sample_rate_hz
    z = np.exp(-1j * omega * dt)
    lam = np.exp((s - spectra.window_decay_per_s) * dt)
    a = 1.0 / (1.0 - lam[None, :] * z[:, None])  # lines × modes
    b = 1.0 / (1.0 - lam.conj()[None, :] * z[:, None])
    n_lines, n_modes, m = omega.size, s.size, spectra.n_references
    # complex design (lines, refs, columns) for real unknowns
    x_cols = a[:, None, :] * l_mat.T[None] + b[:, None, :] * l_mat.T.conj()[None]
    y_cols = 1j * (a[:, None, :] * l_mat.T[None] - b[:, None, :] * l_mat.T.conj()[None])
    columns = [x_cols, y_cols]
    if residuals:
        eye = np.broadcast_to(np.eye(m), (n_lines, m, m))
        inv_w2 = (-1.0 / np.maximum(omega, 1e-9) ** 2)[:, None, None] * eye
        columns += [eye.astype(complex), 1j * eye, inv_w2.astype(complex), 1j * inv_w2]
    design = np.concatenate(columns, axis=2).reshape(n_lines * m, -1)
    target = band.values.transpose(0, 2, 1).reshape(n_lines * m, -1)  # (lines·refs) × outputs
    design_real = np.vstack([design.real, design.imag])
    target_real = np.vstack([target.real, target.imag])
    scale = np.linalg.norm(design_real, axis=0)
    scale[scale == 0] = 1.0
    solution, *_ = np.linalg.lstsq(design_real / scale, target_real, rcond=None)
    solution /= scale[:, None]
    shapes = (solution[:n_modes] + 1j * solution[n_modes : 2 * n_modes]).T  # ch × modes
    fit = design_real @ solution
    rel = float(np.linalg.norm(fit - target_real) / np.linalg.norm(target_real))
    n_ch = spectra.n_channels
    if residuals:
        k = 2 * n_modes
        upper = (solution[k : k + m] + 1j * solution[k + m : k + 2 * m]).T
        lower = (solution[k + 2 * m : k + 3 * m] + 1j * solution[k + 3 * m : k + 4 * m]).T
    else:
        upper = lower = np.zeros((n_ch, m), dtype=complex)
    shapes = (
        np.column_stack([normalize_shape(shapes[:, i]) for i in range(n_modes)])
        if n_modes
        else np.zeros((n_ch, 0), dtype=complex)
    )
    return ShapeFit(shapes, lower, upper, rel)
