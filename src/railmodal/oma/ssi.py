"""Covariance-driven stochastic subspace identification (SSI-cov) for all model orders.

With the correlations ``R_k = E[y(t + k) y_ref(t)ᵀ]`` (outputs × references; the *output*
delayed — see :mod:`railmodal.signal.spectra`) of a stochastic state-space model
``x_{t+1} = A x_t + w_t``, ``y_t = C x_t + v_t``, one has ``R_k = C A^{k−1} G`` with
``G = E[x_{t+1} y_ref,tᵀ]``. The block Hankel matrix of ``i`` block rows

    H[p, q] = R_{p+q+1},  p, q = 0 … i − 1        ((n_out·i) × (n_ref·i))

factorises as ``H = O Γ`` (observability × reversed controllability), so the row space of
its left singular vectors is ``O = [C; CA; …; CA^{i−1}]``. Building it from transposed
blocks ``R_kᵀ`` (``E[y(t) y_ref(t+k)ᵀ]``) breaks this factorisation and mixes the shapes
of close modes; here the blocks are never transposed.

For order ``n``: ``O_n = U_n S_n^{1/2}``, ``A = O_n,↑⁺ O_n,↓`` (shift invariance),
``C = O_n[:n_out]``, eigenvalues ``μ`` of ``A`` give ``s = ln(μ) · fs`` and shapes ``C ψ``.
All orders reuse one SVD and one QR factorisation of the shifted ``U``: the QR factor of the
leading ``n`` columns is the leading block of the full one, so each order costs one
``n × n`` triangular solve and eigenvalue problem.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import linalg

from railmodal.errors import InputError
from railmodal.oma.poles import PoleSet, unit_rows
from railmodal.oma.polymax import UNDAMPED_MARGIN
from railmodal.progress import ProgressCallback, report
from railmodal.signal.spectra import Correlations


def block_hankel(correlations: Correlations, block_rows: int) -> np.ndarray:
    """Block Hankel matrix ``H[p, q] = R_{p+q+1}`` of ``block_rows`` block rows and columns.

    Parameters
    ----------
    correlations : Correlations
        Needs at least ``2 · block_rows`` lags.
    block_rows : int
        Number of block rows ``i``.

    Returns
    -------
    numpy.ndarray
        ``(n_out · i, n_ref · i)`` real matrix.
    """
    i = int(block_rows)
    if correlations.n_lags < 2 * i:
        raise InputError(
            f"{2 * i} correlation lags needed for {i} block rows, have {correlations.n_lags}",
            field="block_rows",
        )
    r = correlations.values  # lags × out × ref
    n_out, n_ref = r.shape[1], r.shape[2]
    index = np.arange(i)[:, None] + np.arange(i)[None, :] + 1  # p + q + 1
    blocks = r[index]  # p × q × out × ref
    return blocks.transpose(0, 2, 1, 3).reshape(i * n_out, i * n_ref)


def ssi_cov_poles(
    correlations: Correlations,
    block_rows: int = 30,
    max_states: int = 80,
    fmin_hz: float = 0.0,
    fmax_hz: float | None = None,
    min_states: int = 2,
    progress: ProgressCallback | None = None,
) -> PoleSet:
    """Identify SSI-cov poles and shapes at state dimensions ``min_states, min_states + 2, …``.

    Parameters
    ----------
    correlations : Correlations
        Output-to-reference correlations (at least ``2 · block_rows`` lags).
    block_rows : int
        Block rows ``i`` of the Hankel matrix.
    max_states : int
        Highest state dimension (≤ ``n_ref · block_rows``).
    fmin_hz, fmax_hz : float
        Band in Hz of the poles returned (default: up to 0.95 · Nyquist).
    min_states : int
        Lowest state dimension.
    progress : ProgressCallback, optional
        Called as ``progress("ssi orders", done, total)``.

    Returns
    -------
    PoleSet
        Poles with ``Im s > 0`` and damping ratio above ``−UNDAMPED_MARGIN`` within the band;
        ``orders`` is the state dimension; ``participation`` is empty.
    """
    fs = correlations.sample_rate_hz
    fmax_hz = 0.95 * fs / 2 if fmax_hz is None else float(fmax_hz)
    hankel = block_hankel(correlations, block_rows)
    n_out = correlations.values.shape[1]
    max_states = int(max_states)
    if not 2 <= max_states <= min(hankel.shape):
        raise InputError(
            f"max_states must be within 2..{min(hankel.shape)} for these block rows",
            field="max_states",
        )
    u, sv, _ = linalg.svd(hankel, full_matrices=False, check_finite=False)
    u = u[:, :max_states]
    sv = sv[:max_states]
    q, r = linalg.qr(u[:-n_out], mode="economic", check_finite=False)
    w = q.T @ u[n_out:]
    orders_out, poles_out, shapes_out = [], [], []
    states = list(range(max(2, min_states), max_states + 1, 2))
    for step, n in enumerate(states):
        root = np.sqrt(sv[:n])
        # A = S^-1/2 · (R_n⁻¹ W_n) · S^1/2 with O = U S^1/2
        core = linalg.solve_triangular(r[:n, :n], w[:n, :n], check_finite=False)
        a_mat = core * root[None, :] / root[:, None]
        mu, psi = linalg.eig(a_mat, check_finite=False)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.log(mu) * fs
        keep = (
            (s.imag > 0)
            & (s.real < UNDAMPED_MARGIN * np.abs(s))
            & (np.abs(s) >= 2 * math.pi * fmin_hz)
            & (np.abs(s) <= 2 * math.pi * fmax_hz)
        )
        if np.any(keep):
            c_mat = u[:n_out, :n] * root[None, :]
            shapes = (c_mat @ psi[:, keep]).T
            orders_out.append(np.full(int(np.sum(keep)), n))
            poles_out.append(s[keep])
            shapes_out.append(unit_rows(shapes))
        report(progress, "ssi orders", step + 1, len(states))
    if not poles_out:
        return PoleSet(
            np.zeros(0, int),
            np.zeros(0, complex),
            np.zeros((0, 0), complex),
            np.zeros((0, n_out), complex),
            "ssi-cov",
            {},
        )
    poles = np.concatenate(poles_out)
    return PoleSet(
        np.concatenate(orders_out),
        poles,
        np.zeros((poles.size, 0), complex),
        np.concatenate(shapes_out),
        "ssi-cov",
        {
            "block_rows": int(block_rows),
            "max_states": max_states,
            "reference_indices": list(correlations.reference_indices),
        },
    )
