"""Output-error refinement of selected poles against the half spectra, with pole uncertainty.

PolyMAX (and SSI-cov) fit a *linearised* model: PolyMAX minimises the equation error
``W (B − H A)``, whose minimum is biased (the damping of a 30 s record comes out about 7 %
low on the bogie benchmark, see ``/work/shared/REFERENCES.md`` §5); the remedy of the
PolyMAX literature is a maximum-likelihood refinement of the modal model ("PolyMAX Plus",
MLMM) started from the selected poles. This module does that refinement on the same
positive power spectra the method fitted.

**Model.** The half spectrum is built from the windowed correlations,
``S⁺_oj(ω) = Δt [R_oj(0)/2 + Σ_{k=1}^{K−1} w(k) R_oj(k) z^k]``, ``z = e^{−jωΔt}``,
``w(k) = e^{−αkΔt}`` (see :func:`railmodal.signal.spectra.positive_power_spectra`). For a
linear structure under broadband input the correlation at lags ``k ≥ 1`` is a sum of modal
terms, ``R_oj(k) = Σ_r (c_roj λ_r^k + c̄_roj λ̄_r^k)``, ``λ_r = e^{s_r Δt}``. With
``q = λ e^{−αΔt} z`` every term sums in closed form over the *finite* lag range,

    S⁺_oj(ω) = Δt Σ_r [c_roj g(q_r) + c̄_roj g(q̄_r)] + background_oj(ω),
    g(q) = (q − q^K) / (1 − q),

so the truncation of the correlation at ``K`` lags is modelled exactly. The background holds
constant, ``1/ω``, ``1/ω²`` and ``ω`` terms per spectrum (complex coefficients): the lag-0
term (a constant), modes outside the band and the broadband feedthrough of a coloured
input. The residues ``c_roj = φ_ro l_rj`` (shape times participation) and the background
enter linearly for given participation; the poles ``s_r = −σ_r + jω_r`` and the
participation vectors are the nonlinear parameters.

**Cost.** ``Σ_{o,j} Σ_ω |e_oj(ω)|² / v_oj(ω)`` with ``e`` the misfit of the model above.
``v_oj(ω) ∝ S_oo(ω) S_jj(ω)`` is the variance of a cross-spectral estimate (from the
auto spectra of output and reference; the noise-weighted, i.e. maximum-likelihood, cost of
the frequency-domain ML estimator under a Gaussian spectral error) when the auto spectra
are given, else 1 per spectrum scaled by its RMS (the output-error least-squares cost).

**Solution.** Variable projection: for given poles and participation the shapes and the
background are the linear least-squares solution, so the cost is a function of the pole
and participation parameters only; it is minimised by Levenberg–Marquardt with the
Kaufman Jacobian of the projected residual (analytic derivatives of ``g``). The refined
poles' covariance is ``σ̂² (JᵀJ)⁻¹`` with ``σ̂²`` the residual variance per real degree of
freedom, inflated for the correlation of the errors over neighbouring lines and across spectra
(:func:`_correlated_error_inflation`).

Harmonics and other unreported poles inside the band can be passed as *nuisance* poles:
they are refined along (so that a hum line near a mode does not bias it) but not returned
as modes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, overload

import numpy as np

from railmodal.errors import InputError
from railmodal.oma.poles import ContinuousPoles
from railmodal.signal.spectra import CrossSpectra


@dataclass(frozen=True)
class RefinedPoles(ContinuousPoles):
    """Result of :func:`refine_poles`.

    Parameters
    ----------
    poles : numpy.ndarray
        Refined continuous poles ``σ + jω_d`` in rad/s, ``(n_modes,)`` (``Im > 0``),
        window-corrected (true poles).
    frequency_std_hz : numpy.ndarray
        Standard deviation of each undamped natural frequency from the Jacobian, Hz.
    damping_std : numpy.ndarray
        Standard deviation of each damping ratio from the Jacobian (dimensionless).
    residues : numpy.ndarray
        Complex residues ``c_roj`` ``(n_modes, n_channels, n_references)`` (units² of the
        correlations).
    shapes : numpy.ndarray
        Dominant left singular vector of each residue matrix, ``(n_channels, n_modes)``
        (unit norm): the mode shape over all channels.
    participation : numpy.ndarray
        Dominant right singular vector of each residue matrix, ``(n_modes, n_references)``.
    accepted : numpy.ndarray
        ``(n_modes,)`` bool: the refinement of this pole was kept (else the start pole is
        returned, with NaN standard deviations).
    cost_start, cost_end : float
        Cost before and after the refinement (dimensionless, weighted).
    iterations : int
        Levenberg–Marquardt iterations made.
    band_hz : tuple of float
        Frequency band fitted, Hz.
    """

    poles: np.ndarray
    frequency_std_hz: np.ndarray
    damping_std: np.ndarray
    residues: np.ndarray
    shapes: np.ndarray
    participation: np.ndarray
    accepted: np.ndarray
    cost_start: float
    cost_end: float
    iterations: int
    band_hz: tuple[float, float]


def _pole_terms(
    theta: np.ndarray,
    z: np.ndarray,
    decay: float,
    dt: float,
    n_lags: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Modal terms ``Δt g(q)``, ``Δt g(q̄)`` ``(lines, n)`` and their derivatives in ``s``.

    ``theta = [σ_1, ω_1, σ_2, ω_2, …]`` (rad/s, true pole ``s = −σ + jω``),
    ``q = e^{(s − α)Δt} z``. Returns ``(G, Ḡ, dG/ds, dḠ/ds̄)``.
    """
    s = -theta[0::2] + 1j * theta[1::2]
    mu = np.exp((s - decay) * dt)  # per-lag factor of the windowed correlation
    out = []
    for x in (mu[None, :] * z[:, None], mu.conj()[None, :] * z[:, None]):
        xk1 = x ** (n_lags - 1)
        g = x * (1 - xk1) / (1 - x)
        dg = ((1 - n_lags * xk1) * (1 - x) + x * (1 - xk1)) / (1 - x) ** 2
        out += [dt * g, dt * dg * x * dt]  # dq/ds = Δt q
    return out[0], out[2], out[1], out[3]


def _design(
    terms: tuple[np.ndarray, ...],
    participation: np.ndarray,
    n_res: int,
    residual_cols: np.ndarray,
    free_refs: np.ndarray,
) -> tuple[np.ndarray, list[tuple[int, np.ndarray]]]:
    """Complex design ``(lines, m, 2n + 4m)`` and its derivatives per nonlinear parameter.

    Column ``2r`` multiplies ``Re φ_r``, ``2r + 1`` multiplies ``Im φ_r`` (``φ_r`` the
    residue of mode ``r`` on one output, times the participation ``l_r`` over the ``m``
    references): ``φ l G + φ̄ l̄ Ḡ = Re φ (l G + l̄ Ḡ) + Im φ · j (l G − l̄ Ḡ)``.
    The parameters are, per mode, ``σ``, ``ω`` and then ``Re l_j``, ``Im l_j`` for the
    references ``j`` where ``free_refs[r, j]``; each derivative is ``(r, (lines, m, 2))``:
    the derivative of mode ``r``'s two columns.
    """
    g, gc, dg, dgc = terms
    lines, n = g.shape
    m = participation.shape[1]
    lg = g[:, None, :] * participation.T[None]  # lines × m × n
    lgc = gc[:, None, :] * participation.T.conj()[None]
    n_terms = residual_cols.shape[1]
    cols = np.empty((lines, m, 2 * n + n_terms * n_res), dtype=complex)
    cols[:, :, 0 : 2 * n : 2] = lg + lgc
    cols[:, :, 1 : 2 * n : 2] = 1j * (lg - lgc)
    eye = np.eye(m)
    for k in range(n_terms):
        cols[:, :, 2 * n + k * m : 2 * n + (k + 1) * m] = residual_cols[:, k, None, None] * eye
    ld = dg[:, None, :] * participation.T[None]
    ldc = dgc[:, None, :] * participation.T.conj()[None]
    derivs: list[tuple[int, np.ndarray]] = []
    for r in range(n):
        # ds/dσ = −1, ds/dω = j (and ds̄/dω = −j)
        a, b = ld[:, :, r], ldc[:, :, r]
        derivs.append((r, np.stack([-a - b, 1j * (-a + b)], axis=-1)))
        derivs.append((r, np.stack([1j * (a - b), -(a + b)], axis=-1)))
    for r in range(n):
        for j in np.flatnonzero(free_refs[r]):
            unit = np.zeros((lines, m, 2), dtype=complex)
            unit[:, j, 0] = g[:, r] + gc[:, r]
            unit[:, j, 1] = 1j * (g[:, r] - gc[:, r])
            derivs.append((r, unit))
            turned = np.zeros((lines, m, 2), dtype=complex)
            turned[:, j, 0] = 1j * (g[:, r] - gc[:, r])
            turned[:, j, 1] = -(g[:, r] + gc[:, r])
            derivs.append((r, turned))
    return cols, derivs


def _residual_columns(omega: np.ndarray) -> np.ndarray:
    """Background columns: constant, ``1/ω``, ``−1/ω²`` and ``ω`` (normalised to the band's
    centre), each with real and imaginary coefficient."""
    centre = float(np.sqrt(omega.min() * omega.max())) if omega.size else 1.0
    x = np.maximum(omega, 1e-9) / centre
    terms = [np.ones_like(x), 1 / x, -1 / x**2, x]
    return np.column_stack([t * u for t in terms for u in (1.0, 1j)]).astype(complex)


def _unpack_parameters(
    theta: np.ndarray,
    n: int,
    base: np.ndarray,
    free_refs: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Pole parameters ``[σ, ω]·n`` and the participation matrix from ``theta``."""
    participation = base.copy()
    rows, cols = np.nonzero(free_refs)
    values = theta[2 * n :]
    participation[rows, cols] = values[0::2] + 1j * values[1::2]
    return theta[: 2 * n], participation


Layout = tuple[int, np.ndarray, np.ndarray]
"""``(n_modes, base participation (n, m), free participation entries (n, m) bool)``."""
# The fixed arguments of :func:`_solve` after ``layout``: ``z`` (lines,), decay α (1/s),
# Δt (s), the number of lags, the residual columns, the target and the weights.
SolveArgs = tuple[np.ndarray, float, float, int, np.ndarray, np.ndarray, np.ndarray]


@overload
def _solve(
    theta: np.ndarray,
    layout: Layout,
    z: np.ndarray,
    decay: float,
    dt: float,
    n_lags: int,
    residual_cols: np.ndarray,
    target: np.ndarray,
    weights: np.ndarray,
    want_jacobian: Literal[True],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


@overload
def _solve(
    theta: np.ndarray,
    layout: Layout,
    z: np.ndarray,
    decay: float,
    dt: float,
    n_lags: int,
    residual_cols: np.ndarray,
    target: np.ndarray,
    weights: np.ndarray,
    want_jacobian: Literal[False],
) -> tuple[np.ndarray, np.ndarray, None]: ...


def _solve(
    theta: np.ndarray,
    layout: Layout,
    z: np.ndarray,
    decay: float,
    dt: float,
    n_lags: int,
    residual_cols: np.ndarray,
    target: np.ndarray,
    weights: np.ndarray,
    want_jacobian: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Projected residual (and Kaufman Jacobian) for every output.

    ``layout = (n_modes, base participation, free_refs)``; ``target`` and ``weights`` are
    ``(n_out, lines, m)`` (complex, real). Returns the real residual ``(n_out, 2·lines·m)``,
    the linear coefficients ``(n_out, n_columns)`` and, if asked, the Jacobian
    ``(n_out, 2·lines·m, n_par)``.
    """
    n_modes, base, free_refs = layout
    n_out, lines, m = target.shape
    poles, participation = _unpack_parameters(theta, n_modes, base, free_refs)
    terms = _pole_terms(poles, z, decay, dt, n_lags)
    cols, derivs = _design(terms, participation, m, residual_cols, free_refs)
    wd = weights[..., None] * cols[None]  # n_out × lines × m × p
    wd = wd.reshape(n_out, lines * m, -1)
    real_design = np.concatenate([wd.real, wd.imag], axis=1)
    wt = (weights * target).reshape(n_out, lines * m)
    real_target = np.concatenate([wt.real, wt.imag], axis=1)
    scale = np.linalg.norm(real_design, axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    q_mat, r_mat = np.linalg.qr(real_design / scale)
    proj = np.einsum("kli,kl->ki", q_mat, real_target)
    coeffs = np.linalg.solve(r_mat, proj[..., None])[..., 0] / scale[:, 0, :]
    residual = real_target - np.einsum("kli,ki->kl", q_mat, proj)
    if not want_jacobian:
        return residual, coeffs, None
    jac = np.empty((*residual.shape, theta.size))
    for p, (r, dcols) in enumerate(derivs):
        c_r = coeffs[:, 2 * r : 2 * r + 2]  # n_out × 2 (Re φ, Im φ)
        dmodel = np.einsum("lmc,kc->klm", dcols, c_r) * weights
        dmodel = dmodel.reshape(n_out, lines * m)
        real_d = np.concatenate([dmodel.real, dmodel.imag], axis=1)
        # Kaufman: J = −(I − P) dΦ c
        real_d -= np.einsum("kli,ki->kl", q_mat, np.einsum("kli,kl->ki", q_mat, real_d))
        jac[:, :, p] = -real_d
    return residual, coeffs, jac


def _correlated_error_inflation(residual: np.ndarray, shape: tuple[int, ...]) -> float:
    """Variance inflation for errors correlated over neighbouring lines and across spectra.

    ``residual`` is the real residual ``(n_out, 2·lines·m)`` of a fit to spectra of
    ``shape = (n_out, lines, m)``. The factor is the integrated autocorrelation time of the
    complex residual along the lines (``1 + 2 Σ ρ_k`` over the initial positive sequence)
    times ``n / n_eff`` with ``n_eff = (tr C)² / ‖C‖²_F`` the effective number of
    independent spectra of the residual correlation matrix ``C``.
    """
    n_out, lines, m = shape
    half = residual.shape[1] // 2
    e = (residual[:, :half] + 1j * residual[:, half:]).reshape(n_out, lines, m)
    e = e.transpose(0, 2, 1).reshape(n_out * m, lines)
    power = float(np.sum(np.abs(e) ** 2))
    if power == 0 or lines < 4:
        return 1.0
    tau = 1.0
    for k in range(1, max(2, lines // 4)):
        rho = float(np.real(np.sum(e[:, k:] * e[:, :-k].conj()))) / power
        if rho <= 0:
            break
        tau += 2 * rho
    cov = e @ e.conj().T
    scale = np.sqrt(np.maximum(np.real(np.diag(cov)), 1e-300))
    corr = cov / scale[:, None] / scale[None, :]
    n_eff = float(np.real(np.trace(corr)) ** 2 / np.sum(np.abs(corr) ** 2))
    return tau * corr.shape[0] / max(n_eff, 1.0)


def _levenberg_marquardt(
    theta: np.ndarray, layout: Layout, args: SolveArgs, max_iterations: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, int]:
    """Minimise the projected cost over the nonlinear parameters; returns the final state."""
    n_modes = layout[0]
    residual, coeffs, jac = _solve(theta, layout, *args, True)
    cost = float(np.sum(residual**2))
    lam = 1e-3
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        jj = jac.reshape(-1, theta.size)
        normal = jj.T @ jj
        grad = jj.T @ residual.reshape(-1)
        diag = np.diag(normal).copy()
        diag[diag == 0] = 1.0
        improved = False
        for _ in range(10):
            step = np.linalg.solve(normal + lam * np.diag(diag), -grad)
            trial = theta + step
            if np.any(trial[1 : 2 * n_modes : 2] <= 0):
                lam *= 10
                continue
            r_trial, _, _ = _solve(trial, layout, *args, False)
            c_new = float(np.sum(r_trial**2))
            if c_new < cost:
                improved = True
                break
            lam *= 10
        if not improved:
            break
        relative = (cost - c_new) / cost
        theta = trial
        lam = max(lam / 10, 1e-9)
        residual, coeffs, jac = _solve(theta, layout, *args, True)
        cost = float(np.sum(residual**2))
        if relative < 1e-7:
            break
    return theta, residual, coeffs, jac, cost, iterations


def refine_poles(
    spectra: CrossSpectra,
    poles: Sequence[complex],
    fmin_hz: float,
    fmax_hz: float,
    n_lags: int,
    auto_spectra: np.ndarray | None = None,
    auto_frequencies_hz: np.ndarray | None = None,
    nuisance_poles: Sequence[complex] = (),
    max_iterations: int = 30,
    max_shift: float = 0.5,
    structure: str = "rank1",
) -> RefinedPoles:
    """Refine poles by minimising the output-error (ML-weighted) cost on the half spectra.

    Parameters
    ----------
    spectra : CrossSpectra
        Positive power spectra (``kind="positive"``) ``(lines, channels, references)``
        in units²·s, computed from ``n_lags`` correlation lags.
    poles : sequence of complex
        Start poles ``σ + jω_d`` (rad/s, ``Im > 0``, window-corrected), e.g. the selected
        PolyMAX or SSI modes.
    fmin_hz, fmax_hz : float
        Band fitted, Hz.
    n_lags : int
        Number of correlation lags ``K`` behind the half spectra.
    auto_spectra : numpy.ndarray, optional
        Auto power spectra of every channel ``(n_auto_lines, n_channels)`` (units²/Hz, any
        resolution); when given, each spectrum is weighted by ``1 / sqrt(S_oo S_jj)``
        interpolated to its lines (the ML weighting); otherwise by ``1 / rms`` of the
        spectrum in the band.
    auto_frequencies_hz : numpy.ndarray, optional
        Lines of ``auto_spectra`` in Hz.
    nuisance_poles : sequence of complex
        Further poles in the band (harmonics, unreported clusters) refined along but not
        returned.
    max_iterations : int
        Levenberg–Marquardt iterations at most.
    max_shift : float
        A refined pole is rejected (start pole kept) when it moved by more than
        ``max_shift`` of its half-power bandwidth ``2σ`` or more than 10 % in frequency,
        or its damping is not positive.

    structure : {"rank1", "free"}
        ``"rank1"``: residue ``c_roj = φ_ro l_rj`` (shape times participation, the modal
        model; ``l`` from the dominant singular vector of a free fit, updated once);
        ``"free"``: every spectrum its own residue.

    Returns
    -------
    RefinedPoles
        The refined poles ``s`` (rad/s, ``Re s < 0``, ``Im s > 0``) of the start poles in
        their order, with Jacobian standard deviations (Hz, dimensionless), residues,
        shapes, participation, the acceptance flag of each pole and the cost before and
        after.
    """
    start = np.asarray(poles, dtype=complex).reshape(-1)
    extra = np.asarray(nuisance_poles, dtype=complex).reshape(-1)
    if spectra.kind != "positive":
        raise InputError(
            "the refinement fits positive power spectra (half spectra)", field="spectra"
        )
    if structure not in ("rank1", "free"):
        raise InputError(
            f"structure must be 'rank1' or 'free', got {structure!r}", field="structure"
        )
    if start.size == 0:
        empty = np.zeros(0)
        return RefinedPoles(
            start,
            empty,
            empty,
            np.zeros((0, spectra.n_channels, spectra.n_references), complex),
            np.zeros((spectra.n_channels, 0), complex),
            np.zeros((0, spectra.n_references), complex),
            np.zeros(0, bool),
            0.0,
            0.0,
            0,
            (fmin_hz, fmax_hz),
        )
    all_start = np.concatenate([start, extra])
    band = spectra.band(fmin_hz, fmax_hz)
    omega = 2 * np.pi * band.frequencies_hz
    dt = 1.0 / spectra.sample_rate_hz
    z = np.exp(-1j * omega * dt)
    decay = spectra.window_decay_per_s
    n_lines, n_ch, m = band.values.shape
    target = np.ascontiguousarray(band.values.transpose(1, 0, 2))  # outputs × lines × refs
    if auto_spectra is not None:
        freqs = np.asarray(auto_frequencies_hz, dtype=float)
        auto = np.column_stack(
            [
                np.interp(band.frequencies_hz, freqs, np.maximum(auto_spectra[:, c], 0.0))
                for c in range(n_ch)
            ]
        )
        auto = np.maximum(auto, 1e-12 * auto.max(axis=0, keepdims=True) + 1e-300)
        refs = list(spectra.reference_indices)
        weights = 1.0 / np.sqrt(auto.T[:, :, None] * auto[:, refs][None, :, :])
    else:
        rms = np.sqrt(np.mean(np.abs(target) ** 2, axis=1))  # outputs × refs
        weights = np.broadcast_to(
            (1.0 / np.where(rms > 0, rms, 1.0))[:, None, :], target.shape
        ).copy()
    weights /= np.sqrt(np.mean(weights**2))
    args = (z, decay, dt, n_lags, _residual_columns(omega))
    theta = np.empty(2 * all_start.size)
    theta[0::2] = -all_start.real
    theta[1::2] = all_start.imag
    n_all = all_start.size
    # free residues per spectrum (each (o, j) its own output with one reference, l = 1)
    free_target = target.transpose(0, 2, 1).reshape(n_ch * m, n_lines, 1)
    free_weights = weights.transpose(0, 2, 1).reshape(n_ch * m, n_lines, 1)
    free_layout = (n_all, np.ones((n_all, 1), dtype=complex), np.zeros((n_all, 1), bool))
    if structure == "free":
        layout, fit_target, fit_weights = free_layout, free_target, free_weights
    else:
        # start participation: dominant right singular vector of each free residue matrix,
        # its largest entry fixed (the scale of φ l is φ's)
        _, c_free, _ = _solve(theta, free_layout, *args, free_target, free_weights, False)
        res = (c_free[:, 0 : 2 * n_all : 2] + 1j * c_free[:, 1 : 2 * n_all : 2]).T
        base = np.empty((n_all, m), dtype=complex)
        for r, matrix in enumerate(res.reshape(n_all, n_ch, m)):
            vh = np.linalg.svd(matrix, full_matrices=False)[2][0]
            base[r] = vh / vh[np.argmax(np.abs(vh))]
        free_refs = np.ones((n_all, m), dtype=bool)
        free_refs[np.arange(n_all), np.argmax(np.abs(base), axis=1)] = False
        layout, fit_target, fit_weights = (n_all, base, free_refs), target, weights
        rows, cols = np.nonzero(free_refs)
        extra_theta = np.empty(2 * rows.size)
        extra_theta[0::2] = base[rows, cols].real
        extra_theta[1::2] = base[rows, cols].imag
        theta = np.concatenate([theta, extra_theta])
    residual, _, _ = _solve(theta, layout, *args, fit_target, fit_weights, False)
    cost_start = float(np.sum(residual**2))
    theta, residual, coeffs, jac, cost, iterations = _levenberg_marquardt(
        theta, layout, (*args, fit_target, fit_weights), max_iterations
    )
    _, participation = _unpack_parameters(theta, n_all, *layout[1:])
    jj = jac.reshape(-1, theta.size)
    n_params = theta.size + coeffs.size
    inflation = _correlated_error_inflation(residual, fit_target.shape)
    variance = cost / max(1, jj.shape[0] - n_params) * inflation
    try:
        cov = variance * np.linalg.inv(jj.T @ jj)
    except np.linalg.LinAlgError:
        cov = np.full((theta.size, theta.size), np.nan)
    n_modes = start.size
    refined = (-theta[0 : 2 * n_all : 2] + 1j * theta[1 : 2 * n_all : 2])[:n_modes]
    accepted = np.ones(n_modes, dtype=bool)
    f_std = np.full(n_modes, np.nan)
    z_std = np.full(n_modes, np.nan)
    for r in range(n_modes):
        s0, s1 = start[r], refined[r]
        if (
            not np.isfinite(s1)
            or s1.real >= 0
            or abs(s1 - s0) > max_shift * 2 * max(abs(s0.real), 1e-9)
            or abs(abs(s1) - abs(s0)) > 0.1 * abs(s0)
        ):
            accepted[r] = False
            refined[r] = s0
            continue
        sigma, w = theta[2 * r], theta[2 * r + 1]
        wn = np.hypot(sigma, w)
        grad_f = np.array([sigma, w]) / wn / (2 * np.pi)
        grad_z = np.array([1 / wn - sigma**2 / wn**3, -sigma * w / wn**3])
        block = cov[2 * r : 2 * r + 2, 2 * r : 2 * r + 2]
        f_std[r] = float(np.sqrt(max(0.0, grad_f @ block @ grad_f)))
        z_std[r] = float(np.sqrt(max(0.0, grad_z @ block @ grad_z)))
    # the weights multiply model and data alike: the coefficients are in the data's units
    phi = coeffs[:, 0 : 2 * n_modes : 2] + 1j * coeffs[:, 1 : 2 * n_modes : 2]
    if structure == "free":
        residues = phi.T.reshape(n_modes, n_ch, m)
    else:
        residues = phi.T[:, :, None] * participation[:n_modes, None, :]
    shapes = np.zeros((n_ch, n_modes), dtype=complex)
    parts = np.zeros((n_modes, m), dtype=complex)
    for r in range(n_modes):
        u, _, vh = np.linalg.svd(residues[r], full_matrices=False)
        shapes[:, r] = u[:, 0]
        parts[r] = vh[0]
    return RefinedPoles(
        refined,
        f_std,
        z_std,
        residues,
        shapes,
        parts,
        accepted,
        cost_start,
        cost,
        iterations,
        (float(fmin_hz), float(fmax_hz)),
    )


def refine_selected(
    spectra: CrossSpectra,
    poles: Sequence[complex],
    nuisance_poles: Sequence[complex],
    fit_band_hz: tuple[float, float],
    n_lags: int,
    welch: CrossSpectra,
) -> tuple[RefinedPoles, list[dict[str, object]]]:
    """Refine the selected modes of an analysis over the band they span (ML weights).

    The band is ``[0.8 f_lowest, 1.2 f_highest]`` of the selected modes inside the fitting
    band (as for the LSFD shapes); the nuisance poles (flagged harmonics) inside it are
    refined along. The weights come from the auto spectra on the diagonal of ``welch``.

    Parameters
    ----------
    spectra : CrossSpectra
        Half spectra of the analysis.
    poles : sequence of complex
        Selected poles ``σ + jω_d`` in rad/s.
    nuisance_poles : sequence of complex
        Poles of flagged harmonics in rad/s.
    fit_band_hz : tuple of float
        Fitting band of the analysis in Hz.
    n_lags : int
        Correlation lags behind ``spectra``.
    welch : CrossSpectra
        Full Welch spectral matrix of the analysed record (units²/Hz).

    Returns
    -------
    tuple
        The :class:`RefinedPoles` and one dict per mode with ``refined`` (bool),
        ``frequency_unrefined_hz``, ``damping_unrefined``, ``frequency_std_jacobian_hz`` and
        ``damping_std_jacobian`` (None when the refinement was rejected).
    """
    pole_array = np.asarray(poles, dtype=complex)
    freqs = np.abs(pole_array) / (2 * np.pi)
    low = max(fit_band_hz[0], 0.8 * float(freqs.min()))
    high = min(fit_band_hz[1], 1.2 * float(freqs.max()))
    nuisance = [p for p in nuisance_poles if low <= abs(p) / (2 * np.pi) <= high]
    auto = np.real(np.einsum("fii->fi", welch.values))
    result = refine_poles(
        spectra,
        poles,
        low,
        high,
        n_lags,
        auto_spectra=auto,
        auto_frequencies_hz=welch.frequencies_hz,
        nuisance_poles=nuisance,
    )
    extras: list[dict[str, object]] = []
    for i, pole in enumerate(pole_array):
        ok = bool(result.accepted[i])
        extras.append(
            {
                "refined": ok,
                "frequency_unrefined_hz": float(freqs[i]),
                "damping_unrefined": float(-pole.real / abs(pole)),
                "frequency_std_jacobian_hz": float(result.frequency_std_hz[i]) if ok else None,
                "damping_std_jacobian": float(result.damping_std[i]) if ok else None,
            }
        )
    return result, extras
