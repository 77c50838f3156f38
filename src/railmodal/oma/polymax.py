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
  eigenvalues ``z_i`` of the companion matrix of ``P(z) = Σ_r z^r α_rᵀ`` (Eq. 5) —
  computed as the roots of ``det P`` by Aberth–Ehrlich iteration warm-started from the
  previous order (:func:`matrix_polynomial_roots`, same values, several times cheaper) — and
  ``s_i = −ln(z_i) / Δt′`` (Eq. 6). Stable poles lie outside the unit circle. The
  participation vector ``l_i`` spans the null space of ``P(z_i)`` (left null space of
  ``A(z_i)``), the quick shape is ``B(z_i) v_i`` with ``A(z_i) v_i = 0``.
* The exponential lag window of the half spectra shifts each pole: ``s_true = s_est + α``.

Per order only the small reduced system and its companion eigenvalue problem remain.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from railmodal.errors import InputError, NumericalError
from railmodal.oma.poles import PoleSet, unit_rows
from railmodal.progress import ProgressCallback, report
from railmodal.signal.spectra import CrossSpectra

MAX_SUPPORTED_ORDER = 150
"""Highest model order accepted by :func:`polymax_poles`."""

UNDAMPED_MARGIN = 0.01
"""Poles with damping ratio down to −1 % are kept (after the window correction an undamped
harmonic scatters around ζ = 0); the hard damping range removes them from the modes."""


def _band_sums(
    coefficients: np.ndarray, line_index: np.ndarray, n_grid: int, max_lag: int
) -> np.ndarray:
    """``F[..., k] = Σ_f c[..., f] exp(−j2π k q_f / N)`` for ``k = −max_lag … max_lag``.

    Returns an array whose last axis is indexed by ``k + max_lag``.
    """
    grid = np.zeros((*coefficients.shape[:-1], n_grid), dtype=complex)
    grid[..., line_index % n_grid] = coefficients
    spectrum = np.fft.fft(grid, axis=-1)
    lags = np.arange(-max_lag, max_lag + 1) % n_grid
    return spectrum[..., lags]


@dataclass(frozen=True)
class NormalEquations:
    """The normal-equation blocks of the highest order, built once.

    Parameters
    ----------
    r_matrix : numpy.ndarray
        ``R`` ``(n+1) × (n+1)`` (Toeplitz, common to all outputs after weighting).
    s_matrices : numpy.ndarray
        ``S_o`` for every output, ``(n_out, n+1, (n+1)·m)``; column index ``s·m + b``.
    t_matrix : numpy.ndarray
        ``T = Σ_o T_o`` ``((n+1)·m) × ((n+1)·m)``; row index ``r·m + a``.
    cholesky : numpy.ndarray
        Lower Cholesky factor ``L`` of ``R``.
    cholesky_inverse : numpy.ndarray
        ``L⁻¹`` (lower triangular); its leading blocks invert the leading blocks of ``L``.
    g_rows : numpy.ndarray
        ``G_o = L⁻¹ S_o`` stacked as ``(n+1, n_out, (n+1)·m)`` (row ``i`` of every output).
    weights : numpy.ndarray
        Output weights ``W_o`` (1 / units²·s).
    dt_basis_s : float
        Basis time step ``Δt′`` in s.
    max_order : int
        Highest order ``n``.
    """

    r_matrix: np.ndarray
    s_matrices: np.ndarray
    t_matrix: np.ndarray
    cholesky: np.ndarray
    cholesky_inverse: np.ndarray
    g_rows: np.ndarray
    weights: np.ndarray
    dt_basis_s: float
    max_order: int

    @property
    def n_references(self) -> int:
        """Number of references ``m``."""
        return self.t_matrix.shape[0] // (self.max_order + 1)


def normal_equations(
    spectra: CrossSpectra,
    max_order: int,
    fmin_hz: float,
    fmax_hz: float,
    basis_margin: float = 1.1,
) -> NormalEquations:
    """Build ``R``, ``S_o``, ``T`` of the highest order from one set of FFT band sums.

    Parameters
    ----------
    spectra : CrossSpectra
        Spectra ``(n_lines, n_out, m)`` on equally spaced lines ``k · δf``.
    max_order : int
        Highest order ``n``.
    fmin_hz, fmax_hz : float
        Fitting band in Hz.
    basis_margin : float
        Dimensionless factor ≥ 1 of the basis time step ``Δt′ ≈ 1 / (2 · basis_margin · f_high)``
        (s, with ``f_high`` in Hz).

    Returns
    -------
    NormalEquations
        The blocks ``R``, ``S_o``, ``T`` of order ``max_order`` with their Cholesky factors,
        output weights and basis time step ``Δt′`` (s); every lower order's blocks are their
        leading sub-blocks.
    """
    freqs = spectra.frequencies_hz
    band = spectra.band(fmin_hz, fmax_hz)
    line_spacing = float(freqs[1] - freqs[0])
    line_index = np.rint(band.frequencies_hz / line_spacing).astype(int)
    n_grid = max(
        round(2 * basis_margin * band.frequencies_hz[-1] / line_spacing),
        2 * max_order + 2,
        int(line_index[-1]) + 1,
    )
    dt_basis = 1.0 / (n_grid * line_spacing)

    h = band.values  # lines × outputs × refs
    n_out, m = h.shape[1], h.shape[2]
    with np.errstate(divide="ignore"):
        weights = 1.0 / np.sqrt(np.mean(np.sum(np.abs(h) ** 2, axis=2), axis=0))
    if not np.all(np.isfinite(weights)):
        raise InputError("a channel's spectrum is zero in the fitting band", field="spectra")
    hw = h * weights[None, :, None]
    n = int(max_order)

    # One set of weighted frequency sums for every block of every order (FFT over lines).
    f_r = _band_sums(np.ones(line_index.size), line_index, n_grid, n).real  # (2n+1,)
    f_s = _band_sums(np.moveaxis(hw, 0, -1), line_index, n_grid, n)  # out × ref × (2n+1)
    t_coeff = np.moveaxis(hw.conj().transpose(0, 2, 1) @ hw, 0, -1)  # ref × ref × lines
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
        chol = np.linalg.cholesky(r_mat)  # lower triangular
    except np.linalg.LinAlgError:
        raise NumericalError(
            "the basis Toeplitz matrix is not positive definite; reduce max_order or widen the band"
        ) from None
    chol_inv = _lower_triangular_inverse(chol)
    g = (chol_inv @ s_mat.transpose(1, 0, 2).reshape(n + 1, -1)).reshape(n + 1, n_out, -1)
    return NormalEquations(r_mat, s_mat, t_mat, chol, chol_inv, g, weights, dt_basis, n)


def _lower_triangular_inverse(lower: np.ndarray) -> np.ndarray:
    """Inverse of a lower-triangular matrix by forward substitution, row by row.

    Row ``i`` of ``X = L⁻¹`` is ``(e_i − L[i, :i] X[:i]) / L[i, i]``; ``X`` is lower
    triangular and its leading ``k × k`` block is the inverse of that of ``L``. (numpy has
    no triangular solver; ``scipy.linalg`` costs about 0.2 s of command-line start-up.)

    Parameters
    ----------
    lower : numpy.ndarray
        ``(k, k)`` lower-triangular matrix with a nonzero diagonal (a Cholesky factor).

    Returns
    -------
    numpy.ndarray
        ``(k, k)`` lower-triangular inverse.

    Raises
    ------
    NumericalError
        If a diagonal entry is zero or the inverse overflows.
    """
    size = lower.shape[0]
    diagonal = np.diagonal(lower)
    if not np.all(diagonal != 0):
        raise NumericalError("singular Cholesky factor of the basis Toeplitz matrix")
    inverse = np.zeros_like(lower)
    for i in range(size):
        inverse[i, : i + 1] = -(lower[i, :i] @ inverse[:i, : i + 1])
        inverse[i, i] += 1.0
        inverse[i, : i + 1] /= diagonal[i]
    if not np.all(np.isfinite(inverse)):
        raise NumericalError("singular Cholesky factor of the basis Toeplitz matrix")
    return inverse


def reduced_matrices(
    equations: NormalEquations, min_order: int = 1
) -> Iterator[tuple[int, np.ndarray]]:
    """Yield the reduced normal matrices ``M_n′ = T_n′ − Σ_o S_o,n′ᵀ R_n′⁻¹ S_o,n′``.

    Uses ``S_oᵀ R⁻¹ S_o = G_oᵀ G_o`` restricted to the leading blocks, accumulated as a
    running sum of the rows ``D_i`` of all ``G_o``: one ``n_out × (n+1)m`` product per order.

    Parameters
    ----------
    equations : NormalEquations
        Blocks of the highest order (from :func:`normal_equations`).
    min_order : int
        Lowest order ``n′`` yielded (≥ 1).

    Yields
    ------
    order : int
        ``n′ = min_order … max_order``.
    reduced : numpy.ndarray
        ``M_n′`` of size ``m(n′+1)`` (a view into a work array: copy to keep it).
    """
    m = equations.n_references
    n = equations.max_order
    running = np.zeros(((n + 1) * m, (n + 1) * m))
    reduced = np.empty_like(running)
    for order in range(0, n + 1):
        d_i = equations.g_rows[order]
        running += d_i.T @ d_i
        if order < min_order:
            continue
        size = m * (order + 1)
        np.subtract(
            equations.t_matrix[:size, :size], running[:size, :size], out=reduced[:size, :size]
        )
        yield order, reduced[:size, :size]


def companion_matrix(coefficients: np.ndarray) -> np.ndarray:
    """Block companion matrix of the monic ``P(z) = Σ_r z^r C_r`` (``C_n = I``), Eq. (5).

    Parameters
    ----------
    coefficients : numpy.ndarray
        ``(n + 1, m, m)`` blocks ``C_0 … C_n``.

    Returns
    -------
    numpy.ndarray
        ``(n·m, n·m)``: shift blocks above, last block row ``[−C_0, …, −C_{n−1}]``; its
        eigenvalues are the roots of ``det P(z)``.
    """
    n = coefficients.shape[0] - 1
    m = coefficients.shape[1]
    k = n * m
    companion = np.zeros((k, k), dtype=coefficients.dtype)
    if n > 1:
        companion[: k - m, m:] = np.eye(k - m)
    companion[k - m :, :] = -np.concatenate(list(coefficients[:n]), axis=1)
    return companion


_ABERTH_MIN_STATES = 24
"""Below this state dimension the companion eigenvalue problem is solved directly."""


def _aberth_ehrlich(
    coefficients: np.ndarray, initial: np.ndarray, tol: float = 1e-12, max_sweeps: int = 60
) -> np.ndarray | None:
    """Simultaneous Aberth–Ehrlich iteration on ``det P(z)``; None if it does not converge.

    The Newton correction of ``det P`` is ``1 / tr(P(z)⁻¹ P′(z))`` (Jacobi's formula), so the
    determinant is never formed; each sweep costs two ``N × (n+1)`` by ``(n+1) × m²``
    products, ``N`` batched ``m × m`` solves and the ``N²`` repulsion sum.
    """
    n = coefficients.shape[0] - 1
    m = coefficients.shape[1]
    flat = coefficients.reshape(n + 1, m * m).astype(complex)
    dflat = np.arange(1, n + 1)[:, None] * flat[1:]
    z = np.array(initial, dtype=complex)
    active = np.ones(z.size, dtype=bool)
    exponents = np.arange(n + 1)
    for _ in range(max_sweeps):
        index = np.flatnonzero(active)
        za = z[index]
        with np.errstate(all="ignore"):
            powers = np.exp(np.log(za)[:, None] * exponents[None, :])
            p_val = (powers @ flat).reshape(-1, m, m)
            dp_val = (powers[:, :n] @ dflat).reshape(-1, m, m)
            try:
                newton = np.trace(np.linalg.solve(p_val, dp_val), axis1=1, axis2=2)
            except np.linalg.LinAlgError:
                return None
            diff = za[:, None] - z[None, :]
            diff[np.arange(index.size), index] = np.inf
            step = 1.0 / (newton - np.sum(1.0 / diff, axis=1))
        if not np.all(np.isfinite(step)):
            return None
        z[index] = za - step
        active[index[np.abs(step) <= tol * np.abs(za)]] = False
        if not active.any():
            return z
    return None


def matrix_polynomial_roots(
    coefficients: np.ndarray, previous: np.ndarray | None = None
) -> np.ndarray:
    """Return the roots of ``det P(z)`` for the monic ``P(z) = Σ_r z^r C_r`` (Eq. 5).

    Equal to the eigenvalues of :func:`companion_matrix` (to ~1e-12 relative). For state
    dimensions ≥ 24 the roots are found by Aberth–Ehrlich iteration warm-started from the
    roots of the previous model order (``previous``, plus ``m`` new starting points), which
    is several times cheaper than the dense eigenvalue problem; if the iteration does not
    converge, or two roots coincide, the companion eigenvalue problem is solved instead.

    Parameters
    ----------
    coefficients : numpy.ndarray
        ``(n + 1, m, m)`` blocks ``C_0 … C_n`` with ``C_n = I``.
    previous : numpy.ndarray, optional
        Roots of the order ``n − 1`` polynomial (``(n − 1)·m`` values).

    Returns
    -------
    numpy.ndarray
        The ``n·m`` complex roots.
    """
    n = coefficients.shape[0] - 1
    m = coefficients.shape[1]
    k = n * m
    if k >= _ABERTH_MIN_STATES and previous is not None and previous.size == k - m:
        fresh = 1.05 * np.exp(1j * (2 * np.pi * (np.arange(m) + 0.5) / m + 0.1 * n))
        roots = _aberth_ehrlich(coefficients, np.concatenate([previous, fresh]))
        if roots is not None:
            gaps = np.abs(roots[:, None] - roots[None, :]) + np.diag(np.full(k, np.inf))
            if np.all(gaps.min(axis=1) > 1e-9 * np.abs(roots)):
                return roots
    return np.linalg.eigvals(companion_matrix(coefficients))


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
        Poles with ``Im s > 0``, damping ratio above ``−UNDAMPED_MARGIN`` (after the window
        correction) and frequency inside the band, for every order ``min_order … max_order``.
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
    equations = normal_equations(spectra, max_order, fmin_hz, fmax_hz, basis_margin)
    g, weights = equations.g_rows, equations.weights
    chol_inv = equations.cholesky_inverse
    dt_basis = equations.dt_basis_s
    n_out, m = g.shape[1], equations.n_references

    alpha_shift = spectra.window_decay_per_s
    previous_roots: np.ndarray | None = None
    orders_out, poles_out, part_out, shape_out = [], [], [], []
    total = max_order - min_order + 1
    for order, reduced in reduced_matrices(equations, min_order):
        size = m * (order + 1)
        k = m * order
        try:
            head = np.linalg.solve(reduced[:k, :k], -reduced[:k, k:])
        except np.linalg.LinAlgError:
            continue
        alpha = np.vstack([head, np.eye(m)])  # (order+1)·m × m, α_r = alpha[r·m:(r+1)·m]
        alpha_t = alpha.reshape(order + 1, m, m).transpose(0, 2, 1)  # α_rᵀ
        z = matrix_polynomial_roots(alpha_t, previous_roots)
        previous_roots = z
        with np.errstate(divide="ignore", invalid="ignore"):
            s = -np.log(z) / dt_basis
        s = s + alpha_shift
        keep = (
            (np.abs(z) > 1.0)
            & (s.imag > 0)
            & (s.real < UNDAMPED_MARGIN * np.abs(s))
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
        gamma = g[: order + 1, :, :size] @ alpha  # (order+1) × outputs × m
        beta = -(chol_inv[: order + 1, : order + 1].T @ gamma.reshape(order + 1, -1)).reshape(
            order + 1, n_out, m
        )
        b_of_z = np.einsum("pr,rob->pob", powers, beta)
        shapes = np.einsum("pob,pb->po", b_of_z, right_null) / weights[None, :]
        orders_out.append(np.full(zk.size, order))
        poles_out.append(s[keep])
        part_out.append(unit_rows(left_null))
        shape_out.append(unit_rows(shapes))
        report(progress, "polymax orders", order - min_order + 1, total)

    if not poles_out:
        empty = np.zeros(0)
        return PoleSet(
            empty.astype(int),
            empty.astype(complex),
            np.zeros((0, m), complex),
            np.zeros((0, n_out), complex),
            "polymax",
            {},
        )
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
