"""Fast evaluation of the linear recurrence ``z[k+1] = A z[k] + g[k]``.

Every integrator of this package reduces, for a linear time-invariant system, to such a
recurrence on its state vector (``[u, u̇, ü]`` or ``[u, u̇]``). A plain Python loop over
10 000 steps costs about 10 µs per step in interpreter overhead. Here the steps are cut
into ``n_blocks`` blocks of ``L`` steps and evaluated in three vectorized passes:

1. the zero-initial-state response ``p[b, j]`` of every block to its own increments,
   all blocks at once (``L`` matrix products of shape ``(n_blocks, n) × (n, n)``);
2. the states at the block starts, ``z[(b+1)L] = A^L z[bL] + p[b, L]`` (``n_blocks``
   small products);
3. all states, ``z[bL + j] = A^j z[bL] + p[b, j]`` (one batched product).

With ``L ≈ √n_steps`` the interpreter runs about ``2√n_steps`` iterations instead of
``n_steps``; the arithmetic is the same order as the plain loop and the results agree with
it to round-off (for a stable or marginally stable ``A``; the powers ``A^j``, ``j ≤ L``,
stay bounded).
"""

from __future__ import annotations

import math

import numpy as np

from railmodal.dynamics.threads import blas_threads


def propagate(
    transition: np.ndarray,
    initial_state: np.ndarray,
    increments: np.ndarray,
    block_length: int | None = None,
) -> np.ndarray:
    """Return the states of ``z[k+1] = A z[k] + g[k]`` for ``k = 0 … n_steps − 1``.

    Runs with single-threaded BLAS (see :mod:`railmodal.dynamics.threads`); the blocked
    algorithm is described in the module docstring.

    Parameters
    ----------
    transition : numpy.ndarray
        ``A``, shape ``(n, n)`` (units of the state per unit of the state).
    initial_state : numpy.ndarray
        ``z[0]``, shape ``(n,)`` (units of the state, e.g. m, m/s, m/s²).
    increments : numpy.ndarray
        ``g[k]``, shape ``(n_steps, n)`` (units of the state).
    block_length : int, optional
        Steps per block ``L``; default ``ceil(√n_steps)``. ``1`` gives the plain loop.

    Returns
    -------
    numpy.ndarray
        ``z[0 … n_steps]``, shape ``(n_steps + 1, n)``.
    """
    with blas_threads(1):
        return _propagate(transition, initial_state, increments, block_length)


def _propagate(
    transition: np.ndarray,
    initial_state: np.ndarray,
    increments: np.ndarray,
    block_length: int | None = None,
) -> np.ndarray:
    """:func:`propagate` (same arguments and result) without the BLAS thread limit."""
    a = np.asarray(transition, dtype=float)
    z0 = np.asarray(initial_state, dtype=float)
    g = np.asarray(increments, dtype=float)
    n_steps, n = g.shape
    out = np.empty((n_steps + 1, n))
    out[0] = z0
    if n_steps == 0:
        return out
    length = block_length or max(1, math.isqrt(n_steps - 1) + 1)
    length = min(length, n_steps)
    if length == 1:
        at = a.T
        for k in range(n_steps):
            np.matmul(out[k], at, out=out[k + 1])
            out[k + 1] += g[k]
        return out
    n_blocks = -(-n_steps // length)
    padded = np.zeros((n_blocks * length, n))
    padded[:n_steps] = g
    blocks = padded.reshape(n_blocks, length, n)
    at = a.T
    # 1. zero-state responses inside every block: particular[j, b] = p[b, j]
    particular = np.empty((length + 1, n_blocks, n))
    particular[0] = 0.0
    for j in range(length):
        np.matmul(particular[j], at, out=particular[j + 1])
        particular[j + 1] += blocks[:, j]
    # powers (Aᵀ)^j, j = 0 … L
    powers = np.empty((length + 1, n, n))
    powers[0] = np.eye(n)
    for j in range(length):
        np.matmul(powers[j], at, out=powers[j + 1])
    # 2. block-start states
    starts = np.empty((n_blocks + 1, n))
    starts[0] = z0
    step_block = powers[length]
    for b in range(n_blocks):
        np.matmul(starts[b], step_block, out=starts[b + 1])
        starts[b + 1] += particular[length, b]
    # 3. every state: z[bL + j] = z[bL] (Aᵀ)^j + p[b, j]   (row-vector form)
    states = np.matmul(starts[None, :n_blocks], powers[:length]) + particular[:length]
    flat = states.transpose(1, 0, 2).reshape(n_blocks * length, n)
    out[1:n_steps] = flat[1:n_steps]
    out[n_steps] = starts[n_blocks] if n_blocks * length == n_steps else flat[n_steps]
    return out
