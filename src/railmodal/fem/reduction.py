"""A reduced basis for many solves with changing boundary conditions.

The boundary conditions of a state comparison act on a few patches (spring seats, mount
surfaces), so every state's low modes lie, to high accuracy, in the span of

* the lowest modes of the bare structure (rigid-body modes included), and
* the static responses to the forces the boundary conditions can apply: ``(K - σM)⁻¹
  F`` with ``F = K_s R`` for each spring patch and ``F = M_m R`` for each coupled mass,
  R the six rigid-body motions (the "attachment modes" of component mode synthesis), and
  one more Krylov block, ``(K - σM)⁻¹ M x`` for each of those x (their inertia).

The basis is mass-orthonormalised (``Vᵀ M V = I``); projected matrices ``Vᵀ A V`` are
small and dense, so a path of many states costs one factorisation. Its accuracy is
checked by the caller against full solves of the end states.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from railmodal.fem.describe import rigid_body_vectors
from railmodal.fem.solve import _factorize, available_factorizations, solve_modes

__all__ = ["project", "reduced_basis"]


def reduced_basis(stiffness: sp.spmatrix, mass: sp.spmatrix, points: np.ndarray,
                  patch_matrices: Sequence[sp.spmatrix], n_modes: int, *,
                  fixed: np.ndarray | None = None, grounded: bool = False,
                  shift_hz: float = 1.0, factorization: str = "auto",
                  rtol: float = 1e-10) -> np.ndarray:
    """Mass-orthonormal basis (n_dof, r) of modes and attachment vectors.

    Parameters
    ----------
    stiffness, mass : sparse matrices
        K (N/m) and M (kg) of the bare structure.
    points : ndarray, shape (n_nodes, 3)
        Node coordinates (m), for the rigid-body motions.
    patch_matrices : sequence of sparse matrices
        Each boundary condition's matrix (a spring's K_s in N/m, a coupled mass's M_m in
        kg); its attachment vectors are ``(K - σM)⁻¹ A R``.
    n_modes : int
        Elastic modes of the bare structure in the basis.
    fixed : ndarray of int, optional
        Fixed DOFs (zero in every vector).
    grounded : bool
        True when ``fixed`` already removes the rigid-body modes.
    shift_hz : float
        σ = -(2π shift_hz)² of the static solves (the bare structure may be free).
    factorization : str
        Direct solver.
    rtol : float
        A vector whose M-norm falls below sqrt(rtol) of its own on orthogonalisation
        against the basis so far is dropped (linearly dependent).
    """
    n = stiffness.shape[0]
    sol = solve_modes(stiffness, mass, n_modes, fixed=fixed,
                      n_rigid_expected=0 if grounded else 6, factorization=factorization)
    free = np.ones(n, dtype=bool)
    if fixed is not None and len(fixed):
        free[np.asarray(fixed, dtype=np.int64)] = False
    idx = np.nonzero(free)[0]
    k = sp.csr_matrix(stiffness)[idx][:, idx].tocsc()
    m = sp.csr_matrix(mass)[idx][:, idx].tocsc()
    sigma = -((2 * np.pi * shift_hz) ** 2)
    a = (k - sigma * m).tocsc()
    a.sort_indices()
    method = available_factorizations()[0] if factorization == "auto" else factorization
    solve = _factorize(a, method)
    rb = rigid_body_vectors(points, points.mean(axis=0))
    rigid = sol.rigid_body_vectors  # M-orthonormal (empty when grounded)
    basis = np.column_stack([rigid, sol.vectors]) if rigid.size else sol.vectors.copy()

    def relieved(x: np.ndarray) -> np.ndarray:
        # remove the rigid-body part (inertia relief of a free structure)
        if rigid.size:
            x = x - rigid @ (rigid.T @ (mass @ x))
        return x

    def solve_block(forces: np.ndarray) -> np.ndarray:
        if rigid.size:
            forces = forces - mass @ (rigid @ (rigid.T @ forces))
        x = np.zeros((n, forces.shape[1]))
        x[idx] = np.column_stack([solve(forces[idx, j]) for j in range(forces.shape[1])])
        return relieved(x)

    blocks = []
    for mat in patch_matrices:
        force = sp.csr_matrix(mat) @ rb
        keep = np.linalg.norm(force, axis=0) > 0
        if keep.any():
            blocks.append(solve_block(force[:, keep]))
    # second Krylov block: the static response to the inertia of the first one
    blocks += [solve_block(mass @ x) for x in list(blocks)]
    for x in blocks:
        basis = _extend(basis, x, mass, rtol)
    return basis


def _extend(basis: np.ndarray, block: np.ndarray, mass: sp.spmatrix, rtol: float
            ) -> np.ndarray:
    """Append the parts of ``block`` M-orthogonal to ``basis`` (two Gram–Schmidt passes),
    M-normalised; columns reduced below ``rtol`` of their norm are dropped."""
    out = [basis]
    for j in range(block.shape[1]):
        x = block[:, j].copy()
        norm0 = np.sqrt(max(float(x @ (mass @ x)), 0.0))
        if norm0 == 0:
            continue
        current = np.column_stack(out)
        for _ in range(2):
            x -= current @ (current.T @ (mass @ x))
        norm = np.sqrt(max(float(x @ (mass @ x)), 0.0))
        if norm > np.sqrt(rtol) * norm0:
            out.append((x / norm)[:, None])
    return np.column_stack(out)


def project(basis: np.ndarray, matrix: sp.spmatrix | None) -> np.ndarray | None:
    """``Vᵀ A V`` (dense, symmetric) or None."""
    if matrix is None:
        return None
    out = basis.T @ (matrix @ basis)
    return 0.5 * (out + out.T)
