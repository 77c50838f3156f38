"""PolyMAX (poly-reference least-squares complex frequency domain, pLSCF), output-only.

Implements Eq. (2)–(7) of the bogie-frame OMA paper (Peeters et al. 2004) on positive power
spectra ``H_o(ω)`` (one row of ``n_references`` entries per output ``o``):

* Right matrix-fraction model ``H_o(ω) = B_o(ω) A(ω)⁻¹`` (Eq. 2) with
  ``B_o = Σ_r Ω_r β_{o,r}`` (1 × m) and ``A = Σ_r Ω_r α_r`` (m × m) (Eq. 3–4) in the
  z-domain basis ``Ω_r = z^r``, ``z = exp(−jωΔt′)``.
* The band is mapped onto the basis: ``Δt′ = 1 / (N δf)`` with ``N = round(2.2 f_high / δf)``
  (≈ ``1 / (2·1.1·f_high)``), so the fitted band occupies ``[0, π/1.1]`` of the unit circle and
  the lines fall on an ``N``-point DFT grid.
* Linearised least squares ``W_o (B_o − H_o A) ≈ 0``, with a constant weight per output
  ``W_o = 1 / rms(H_o)`` (the result does not depend on channel units). The normal-equation
  blocks are ``R = Re Σ_f ΩᴴΩ``, ``S_o = −Re Σ_f Ωᴴ (Ω ⊗ H̃_o)``,
  ``T = Re Σ_o Σ_f (Ω ⊗ H̃_o)ᴴ (Ω ⊗ H̃_o)``. They are (block) Toeplitz in the order index,
  so every entry of every order is one of the sums ``Σ_f c(f) z_f^k``, ``|k| ≤ n``: these are
  computed **once** by FFTs over the lines (``1 + n_out·m + m²`` FFTs of length ``N``).
* Reduced normal equations ``M = T − Σ_o S_oᵀ R⁻¹ S_o``. With the Cholesky factor
  ``R = L Lᵀ`` of the highest order and ``G_o = L⁻¹ S_o``, the reduced matrix of any order
  ``n′`` is the leading block of ``T − Σ_{i ≤ n′} D_iᵀ D_i`` where ``D_i`` stacks row ``i``
  of all ``G_o`` — a running sum over the orders.
* With ``α_n = I``, ``[α_0 … α_{n−1}]`` solves the reduced system; the poles are the
  eigenvalues ``z_i`` of the companion matrix of ``P(z) = Σ_r z^r α_rᵀ`` (Eq. 5) and
  ``s_i = −ln(z_i) / Δt′`` (Eq. 6). Stable poles lie outside the unit circle. The
  participation vector ``l_i`` spans the null space of ``P(z_i)`` (left null space of
  ``A(z_i)``), the quick shape is ``B(z_i) v_i`` with ``A(z_i) v_i = 0``.
* The exponential lag window of the half spectra shifts each pole: ``s_true = s_est + α``.

Per order only the small reduced system and its companion eigenvalue problem remain.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import linalg

from railmodal.errors import InputError, NumericalError
from railmodal.oma.poles import PoleSet, unit_rows
from railmodal.progress import ProgressCallback, report
from railmodal.signal.spectra import CrossSpectra

MAX_SUPPORTED_ORDER = 150
"""Highest model order accepted by :func:`polymax_poles`."""


def _band_sums(coefficients: np.ndarray, line_index: np.ndarray, n_grid: int,
               max_lag: int) -> np.ndarray:
    """``F[..., k] = Σ_f c[..., f] exp(−j2π k q_f / N)`` for ``k = −max_lag … max_lag``.

    Returns an array whose last axis is indexed by ``k + max_lag``.
    """
    grid = np.zeros((*coefficients.shape[:-1], n_grid), dtype=complex)
    grid[..., line_index % n_grid] = coefficients
    spectrum = np.fft.fft(grid, axis=-1)
    lags = np.arange(-max_lag, max_lag + 1) % n_grid
    return spectrum[..., lags]


def polymax_poles(
    spectra: CrossSpectra,
    max_order: int = 64,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
    min_order: int = 1,
    basis_margin: float = 1.1,
    progress: ProgressCallback | None = None,
) -> PoleSet:
    """Poles, participation vectors and quick shapes of PolyMAX for all orders.

    Parameters
    ----------
    spectra : CrossSpectra
        Positive power spectra (``kind="positive"``) or any FRF-like spectra with the
        layout ``(n_lines, n_outputs, n_references)``.
    max_order : int
        Highest model order ``n`` (number of matrix-polynomial coefficients minus one),
        1 … 150. The state dimension at order ``n`` is ``n · n_references``.
    fmin_hz, fmax_hz : float, optional
        Fitting band in Hz (default: all lines). Only poles inside the band are returned.
    min_order : int
        Lowest order solved.
    basis_margin : float
        The basis time step is ``Δt′ ≈ 1 / (2 · basis_margin · f_high)``: the top of the band
        maps to the angle ``π / basis_margin`` of the unit circle (1.1 by default).
    progress : ProgressCallback, optional
        Called as ``progress("polymax orders", done, total)``.

    Returns
    -------
    PoleSet
        Stable poles (``Re s < 0`` after the window correction) with ``Im s > 0`` and
        frequency inside the band, for every order ``min_order … max_order``.
    """
    max_order = int(max_order)
    if not 1 <= max_order <= MAX_SUPPORTED_ORDER:
        raise InputError(
            f"max_order must be within 1..{MAX_SUPPORTED_ORDER}, got {max_order}",
            field="max_order",
        )
    freqs = spectra.frequencies_hz
    fmin_hz = float(freqs[0]) if fmin_hz is None else float(fmin_hz)
    fmax_hz = float(freqs[-1]) if fmax_hz is None else float(fmax_hz)
    band = spectra.band(fmin_hz, fmax_hz)
    line_spacing = float(freqs[1] - freqs[0])
    line_index = np.rint(band.frequencies_hz / line_spacing).astype(int)
    n_grid = max(round(2 * basis_margin * band.frequencies_hz[-1] / line_spacing), 2 * max_order + 2,
                 int(line_index[-1]) + 1)
    dt_basis = 1.0 / (n_grid * line_spacing)

    h = band.values  # lines × outputs × refs
    n_out, n_ref = h.shape[1], h.shape[2]
    weights = 1.0 / np.sqrt(np.mean(np.sum(np.abs(h) ** 2, axis=2), axis=0))  # per output
    if not np.all(np.isfinite(weights)):
        raise InputError("a channel's spectrum is zero in the fitting band", field="spectra")
    hw = h * weights[None, :, None]
    n = max_order
    m = n_ref

    # One set of weighted frequency sums for every block of every order (FFT over lines).
    f_r = _band_sums(np.ones(line_index.size), line_index, n_grid, n).real  # (2n+1,)
    f_s = _band_sums(np.moveaxis(hw, 0, -1), line_index, n_grid, n)  # out × ref × (2n+1)
    t_coeff = np.einsum("foa,fob->abf", hw.conj(), hw, optimize=True)
    f_t = _band_sums(t_coeff, line_index, n_grid, n)  # ref × ref × (2n+1)

    r_idx = np.arange(n + 1)
    diff = r_idx[None, :] - r_idx[:, None] + n  # (s − r) + n, rows r, cols s
    r_mat = f_r[diff]
    # S_o[r, s·m + b] = −Re F_s[o, b, s − r]
    s_mat = -f_s.real[:, :, diff]  # out × ref(b) × r × s
    s_mat = s_mat.transpose(0, 2, 3, 1).reshape(n_out, n + 1, (n + 1) * m)
    # T[r·m + a, s·m + b] = Re F_t[a, b, s − r]
    t_mat = f_t.real[:, :, diff].transpose(2, 0, 3, 1).reshape((n + 1) * m, (n + 1) * m)

    try:
        chol = linalg.cholesky(r_mat, lower=True)
    except linalg.LinAlgError:
        raise NumericalError(
            "the basis Toeplitz matrix is not positive definite; reduce max_order or widen "
            "the band"
        ) from None
    g = linalg.solve_triangular(chol, s_mat.transpose(1, 0, 2).reshape(n + 1, -1), lower=True)
    g = g.reshape(n + 1, n_out, (n + 1) * m)  # row i of every G_o

    alpha_shift = spectra.window_decay_per_s
    orders_out, poles_out, part_out, shape_out = [], [], [], []
    running = np.zeros(((n + 1) * m, (n + 1) * m))
    total = max_order - min_order + 1
    for order in range(0, max_order + 1):
        d_i = g[order]
        running += d_i.T @ d_i
        if order < min_order:
            continue
        size = m * (order + 1)
        reduced = t_mat[:size, :size] - running[:size, :size]
        k = m * order
        try:
            head = linalg.solve(reduced[:k, :k], -reduced[:k, k:], assume_a="sym")
        except (linalg.LinAlgError, ValueError):
            continue
        alpha = np.vstack([head, np.eye(m)])  # (order+1)·m × m, α_r = alpha[r·m:(r+1)·m]
        companion = np.zeros((k, k))
        if order > 1:
            companion[: k - m, m:] = np.eye(k - m)
        companion[k - m :, :] = -head.T  # last block row: [−α_0ᵀ, …, −α_{n−1}ᵀ]
        z = linalg.eigvals(companion, check_finite=False, overwrite_a=True)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = -np.log(z) / dt_basis
        s = s + alpha_shift
        keep = (
            (np.abs(z) > 1.0)
            & (s.imag > 0)
            & (s.real < 0)
            & (np.abs(s) >= 2 * math.pi * fmin_hz)
            & (np.abs(s) <= 2 * math.pi * fmax_hz)
        )
        if not np.any(keep):
            report(progress, "polymax orders", order - min_order + 1, total)
            continue
        zk = z[keep]
        powers = zk[:, None] ** np.arange(order + 1)[None, :]  # poles × (order+1)
        alpha_blocks = alpha.reshape(order + 1, m, m)
        a_of_z = np.einsum("pr,rab->pab", powers, alpha_blocks)  # A(z_i), m × m
        u, _, vh = np.linalg.svd(a_of_z)
        right_null = vh[:, -1, :].conj()  # A(z) v = 0
        left_null = u[:, :, -1].conj()  # wᵀ A(z) = 0  → participation
        # β_o = −R⁻¹ S_o α  (order-n′ leading blocks; R⁻¹ = L⁻ᵀ L⁻¹)
        gamma = np.einsum("iok,kb->iob", g[: order + 1, :, :size], alpha)
        beta = -linalg.solve_triangular(
            chol[: order + 1, : order + 1].T, gamma.reshape(order + 1, -1), lower=False
        ).reshape(order + 1, n_out, m)
        b_of_z = np.einsum("pr,rob->pob", powers, beta)
        shapes = np.einsum("pob,pb->po", b_of_z, right_null) / weights[None, :]
        orders_out.append(np.full(zk.size, order))
        poles_out.append(s[keep])
        part_out.append(unit_rows(left_null))
        shape_out.append(unit_rows(shapes))
        report(progress, "polymax orders", order - min_order + 1, total)

    if not poles_out:
        empty = np.zeros(0)
        return PoleSet(empty.astype(int), empty.astype(complex), np.zeros((0, m), complex),
                       np.zeros((0, n_out), complex), "polymax", {})
    return PoleSet(
        np.concatenate(orders_out),
        np.concatenate(poles_out),
        np.concatenate(part_out),
        np.concatenate(shape_out),
        "polymax",
        {
            "max_order": max_order,
            "fit_fmin_hz": fmin_hz,
            "fit_fmax_hz": fmax_hz,
            "basis_time_step_s": dt_basis,
            "window_decay_per_s": alpha_shift,
            "reference_indices": list(spectra.reference_indices),
        },
    )
