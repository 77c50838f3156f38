"""A reduced basis for many solves with changing boundary conditions.

The boundary conditions of a state comparison act on a few patches (spring seats, mount
surfaces), so every state's low modes lie, to high accuracy, in the span of

* the lowest modes of the bare structure (rigid-body modes included), and
* the static responses to the forces the boundary conditions can apply: ``(K - σM)⁻¹
  F`` with ``F = K_s R`` for each spring patch and ``F = M_m R`` for each coupled mass,
  R the six rigid-body motions (the "attachment modes" of component mode synthesis), and
  one more Krylov block, ``(K - σM)⁻¹ M x`` for each of those x (their inertia), and
* with stiffness that deforms a patch (stiff equipment links), the static solves are
  made with it included, and two inverse-iteration blocks of the bare modes join.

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


def reduced_basis(
    stiffness: sp.spmatrix,
    mass: sp.spmatrix,
    points: np.ndarray,
    patch_matrices: Sequence[sp.spmatrix],
    n_modes: int,
    *,
    fixed: np.ndarray | None = None,
    grounded: bool = False,
    shift_hz: float = 1.0,
    factorization: str = "auto",
    rtol: float = 1e-8,
    stiffening: Sequence[sp.spmatrix] = (),
) -> np.ndarray:
    """Build a mass-orthonormal basis of modes and attachment vectors.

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
        The shift (Hz) of the static solves, σ = -(2π shift_hz)² (the bare structure may
        be free).
    factorization : str
        Direct solver.
    rtol : float
        After orthogonalisation against the basis so far, directions of a block whose
        M-Gram eigenvalue is below ``rtol`` (the columns being M-normalised first) are
        dropped as linearly dependent.
    stiffening : sequence of sparse matrices
        Stiffness that deforms a patch rather than moving it (stiff equipment links
        making a seat rigid, N/m; no rigid-body part): the static solves use
        ``K + ΣΔK − σM``, and two inverse-iteration blocks ``(K + ΣΔK − σM)⁻¹ M φ`` of the
        bare modes φ join the basis (they span the stiffened structure's modes).

    Returns
    -------
    ndarray, shape (n_dof, r)
        The basis V, ``Vᵀ M V = I`` (columns in kg^-1/2): the rigid-body modes (free
        structure), the bare elastic modes, then the attachment vectors.
    """
    n = stiffness.shape[0]
    sol = solve_modes(
        stiffness,
        mass,
        n_modes,
        fixed=fixed,
        n_rigid_expected=0 if grounded else 6,
        factorization=factorization,
    )
    free = np.ones(n, dtype=bool)
    if fixed is not None and len(fixed):
        free[np.asarray(fixed, dtype=np.int64)] = False
    idx = np.nonzero(free)[0]
    k = sp.csr_matrix(stiffness)[idx][:, idx].tocsc()
    m = sp.csr_matrix(mass)[idx][:, idx].tocsc()
    sigma = -((2 * np.pi * shift_hz) ** 2)
    for extra in stiffening:
        k = k + sp.csr_matrix(extra)[idx][:, idx]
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
        rhs = np.asfortranarray(forces[idx])
        try:
            x[idx] = np.asarray(solve(rhs)).reshape(rhs.shape)
        except (ValueError, TypeError):  # a solver taking one right-hand side at a time
            x[idx] = np.column_stack([solve(rhs[:, j]) for j in range(rhs.shape[1])])
        return relieved(x)

    blocks = []
    for mat in patch_matrices:
        force = sp.csr_matrix(mat) @ rb
        keep = np.linalg.norm(force, axis=0) > 0
        if keep.any():
            blocks.append(solve_block(force[:, keep]))
    # second Krylov block: the static response to the inertia of the first one
    blocks += [solve_block(mass @ x) for x in list(blocks)]
    if len(stiffening):
        first = solve_block(mass @ sol.vectors)
        blocks += [first, solve_block(mass @ first)]
    mb = mass @ basis
    for x in blocks:
        basis, mb = _extend(basis, mb, x, mass, rtol)
    return basis


def _extend(
    basis: np.ndarray, mb: np.ndarray, block: np.ndarray, mass: sp.spmatrix, rtol: float
) -> tuple[np.ndarray, np.ndarray]:
    """Append the part of ``block`` M-orthogonal to ``basis`` (two block Gram–Schmidt
    passes; ``mb`` = M · basis), M-orthonormalised through its Gram matrix; directions
    whose Gram eigenvalue falls below ``rtol`` (columns M-normalised first) are dropped
    as dependent. Returns the basis and M · basis."""
    mx = mass @ block
    x = block / np.sqrt(np.maximum(np.einsum("ij,ij->j", block, mx), 1e-300))
    for _ in range(2):
        x = x - basis @ (mb.T @ x)
    mx = mass @ x
    gram = x.T @ mx
    lam, q = np.linalg.eigh(0.5 * (gram + gram.T))
    keep = lam > rtol
    if not keep.any():
        return basis, mb
    t = q[:, keep] / np.sqrt(lam[keep])
    return np.column_stack([basis, x @ t]), np.column_stack([mb, mx @ t])


def project(basis: np.ndarray, matrix: sp.spmatrix | None) -> np.ndarray | None:
    """Project a matrix on a basis, ``Vᵀ A V``.

    Parameters
    ----------
    basis : ndarray, shape (n_dof, r)
        The basis V.
    matrix : sparse matrix, shape (n_dof, n_dof), or None
        The matrix A (stiffness in N/m or mass in kg).

    Returns
    -------
    ndarray, shape (r, r), or None
        ``Vᵀ A V``, symmetrised (dense); None when ``matrix`` is None.
    """
    if matrix is None:
        return None
    out = basis.T @ (matrix @ basis)
    return 0.5 * (out + out.T)
