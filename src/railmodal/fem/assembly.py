"""Stiffness and consistent mass matrices of a linear-elastic solid.

One entry point, :func:`assemble`, with two interchangeable back ends:

``"native"`` (default)
    Vectorised isoparametric kernels in numpy (shape functions and quadrature from
    :mod:`railmodal.fem.elements`), element matrices scattered as 3×3 node blocks into a
    block-sparse (BSR) matrix: one index sort per mesh instead of one per matrix entry.
``"skfem"``
    scikit-fem's ``asm`` with ``ElementVector`` of the matching Lagrange element (tetra,
    tetra10, hexahedron), renumbered to the native DOF order. Kept for cross-checking and
    for the speed/memory comparison in ``benchmarks/bench_fem.py``, which is why the
    native kernels are the default: on the frame meshes it assembles several times faster
    with a lower memory peak (figures in ``docs/fem.md``).

DOF order: ``3 * node + direction`` (direction 0 = x, 1 = y, 2 = z); units N/m (stiffness)
and kg (mass). Quadrature: tetra10 stiffness with the 4-point rule (as CalculiX ``C3D10``),
mass exactly (degree 4); hexahedra 2×2×2 (hex8) and 3×3×3 (hex20) Gauss for both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from railmodal.errors import InputError
from railmodal.fem.elements import gauss_hex, gauss_tet, reference_element
from railmodal.fem.mesh import SolidMesh
from railmodal.progress import ProgressCallback, report

__all__ = ["Material", "SystemMatrices", "assemble", "lame_parameters"]

#: Quadrature per element type: (stiffness rule, mass rule).
_RULES = {
    "tetra": (lambda: gauss_tet(1), lambda: gauss_tet(2)),
    "tetra10": (lambda: gauss_tet(2), lambda: gauss_tet(4)),
    "hexahedron": (lambda: gauss_hex(2), lambda: gauss_hex(2)),
    "hexahedron20": (lambda: gauss_hex(3), lambda: gauss_hex(3)),
}


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material.

    Attributes
    ----------
    youngs_modulus_pa : float
        Young's modulus E (Pa).
    poisson_ratio : float
        Poisson's ratio ν (-), in (-1, 0.5).
    density_kg_m3 : float
        Density ρ (kg/m³).
    """

    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float


def lame_parameters(material: Material) -> tuple[float, float]:
    """Return Lamé's parameters of a material.

    Parameters
    ----------
    material : Material
        The material (Pa, -, kg/m³).

    Returns
    -------
    lam : float
        The first Lamé parameter λ = E ν / ((1 + ν)(1 - 2ν)) (Pa).
    mu : float
        The shear modulus μ = E / (2(1 + ν)) (Pa).
    """
    e, nu = material.youngs_modulus_pa, material.poisson_ratio
    lam = e * nu / ((1 + nu) * (1 - 2 * nu))
    mu = e / (2 * (1 + nu))
    return lam, mu


@dataclass(frozen=True)
class SystemMatrices:
    """Assembled matrices of the free structure.

    Attributes
    ----------
    stiffness : scipy.sparse.csr_matrix, shape (n_dof, n_dof)
        Stiffness K (N/m), symmetric positive semi-definite.
    mass : scipy.sparse.csr_matrix, shape (n_dof, n_dof)
        Consistent mass M (kg), symmetric positive definite.
    backend : str
        Back end that assembled them.
    """

    stiffness: sp.csr_matrix
    mass: sp.csr_matrix
    backend: str

    @property
    def n_dof(self) -> int:
        """Number of DOFs."""
        return int(self.stiffness.shape[0])


def _node_pattern(cells: np.ndarray, n_nodes: int):
    """Node-pair sparsity pattern and the position of each element block in it."""
    nn = cells.shape[1]
    rows = np.repeat(cells, nn, axis=1).ravel()
    cols = np.tile(cells, (1, nn)).ravel()
    key = rows.astype(np.int64) * n_nodes + cols
    uniq, inverse = np.unique(key, return_inverse=True)
    r = uniq // n_nodes
    indices = (uniq % n_nodes).astype(np.int32)
    indptr = np.zeros(n_nodes + 1, dtype=np.int64)
    indptr[1:] = np.cumsum(np.bincount(r, minlength=n_nodes))
    return indptr, indices, inverse.reshape(cells.shape[0], nn * nn)


def _native(
    mesh: SolidMesh, material: Material, chunk: int, progress: ProgressCallback | None
) -> SystemMatrices:
    ref = reference_element(mesh.cell_type)
    (xk, wk), (xm, wm) = _RULES[mesh.cell_type][0](), _RULES[mesh.cell_type][1]()
    dn_k = ref.gradients(xk)  # (qk, nn, 3)
    dn_m = ref.gradients(xm)
    n_m = ref.values(xm)  # (qm, nn)
    lam, mu = lame_parameters(material)
    rho = material.density_kg_m3
    nn = ref.n_nodes
    n_nodes = mesh.n_nodes
    indptr, indices, where = _node_pattern(mesh.cells, n_nodes)
    nnz = indices.size
    kdata = np.zeros((nnz, 3, 3))
    mdata = np.zeros(nnz)
    n_cells = mesh.n_cells
    for start in range(0, n_cells, chunk):
        stop = min(start + chunk, n_cells)
        xe = mesh.points[mesh.cells[start:stop]]  # (e, nn, 3)
        # stiffness
        jac = np.einsum("end,qnk->eqdk", xe, dn_k)  # J[d,k] = dx_d/dxi_k
        det = np.linalg.det(jac)
        if (det <= 0).any():
            bad = int(np.nonzero((det <= 0).any(axis=1))[0][0]) + start
            raise InputError(
                f"element {bad + 1} (1-based, in file order) has a "
                "non-positive Jacobian at a quadrature point (inverted or "
                "badly distorted)",
                source=mesh.source or None,
            )
        inv = np.linalg.inv(jac)  # dxi_k/dx_d
        grad = np.einsum("qnk,eqkd->eqnd", dn_k, inv)  # (e, q, nn, 3)
        gw = grad * np.sqrt(det * wk[None, :])[:, :, None, None]
        g2 = gw.transpose(0, 2, 3, 1).reshape(stop - start, nn * 3, -1)  # (e, nn*3, q)
        h = np.matmul(g2, g2.transpose(0, 2, 1)).reshape(stop - start, nn, 3, nn, 3)
        # K[a,i,b,j] = λ H[a,i,b,j] + μ H[a,j,b,i] + μ δij Σk H[a,k,b,k]
        trace = np.einsum("eakbk->eab", h)
        blk = lam * h + mu * h.transpose(0, 1, 4, 3, 2)
        blk = blk.transpose(0, 1, 3, 2, 4)  # (e, a, b, i, j)
        for i in range(3):
            blk[:, :, :, i, i] += mu * trace
        idx = where[start:stop].ravel()
        flat = blk.reshape(-1, 9)
        kd = kdata.reshape(nnz, 9)
        for c in range(9):
            kd[:, c] += np.bincount(idx, weights=flat[:, c], minlength=nnz)
        # mass
        if xm is xk:
            detm = det
        else:
            jm = np.einsum("end,qnk->eqdk", xe, dn_m)
            detm = np.linalg.det(jm)
        me = rho * np.einsum("eq,qa,qb->eab", detm * wm[None, :], n_m, n_m)
        mdata += np.bincount(idx, weights=me.ravel(), minlength=nnz)
        report(progress, "assembly", stop, n_cells)
    shape = (3 * n_nodes, 3 * n_nodes)
    k = sp.bsr_matrix((kdata, indices, indptr), shape=shape).tocsr()
    mnode = sp.csr_matrix((mdata, indices, indptr), shape=(n_nodes, n_nodes))
    m = sp.kron(mnode, sp.identity(3, format="csr"), format="csr")
    return SystemMatrices(stiffness=k, mass=m, backend="native")


def _skfem(mesh: SolidMesh, material: Material) -> SystemMatrices:
    import meshio
    from scipy.spatial import cKDTree
    from skfem import (
        Basis,
        BilinearForm,
        ElementHex1,
        ElementTetP1,
        ElementTetP2,
        ElementVector,
        asm,
    )
    from skfem.helpers import dot
    from skfem.io.meshio import from_meshio
    from skfem.models.elasticity import linear_elasticity

    elements = {
        "tetra": (ElementTetP1, 1, 2),
        "tetra10": (ElementTetP2, 2, 4),
        "hexahedron": (ElementHex1, 3, 3),
    }
    if mesh.cell_type not in elements:
        raise ValueError(f"the skfem back end does not support {mesh.cell_type}")
    elem_cls, order_k, order_m = elements[mesh.cell_type]
    skmesh = from_meshio(meshio.Mesh(mesh.points, [(mesh.cell_type, mesh.cells)]))
    lam, mu = lame_parameters(material)
    rho = material.density_kg_m3
    vec = ElementVector(elem_cls())
    basis_k = Basis(skmesh, vec, intorder=order_k)
    basis_m = (
        basis_k.with_element(vec) if order_m == order_k else Basis(skmesh, vec, intorder=order_m)
    )

    @BilinearForm
    def mass_form(u, v, w):
        return rho * dot(u, v)

    k = asm(linear_elasticity(lam, mu), basis_k).tocsr()
    m = asm(mass_form, basis_m).tocsr()
    # renumber skfem DOFs to 3 * node + direction
    tree = cKDTree(mesh.points)
    perm = np.empty(k.shape[0], dtype=np.int64)
    for dofs in (basis_k.nodal_dofs, basis_k.edge_dofs):
        if dofs.size == 0:
            continue
        for d in range(3):
            _, node = tree.query(basis_k.doflocs[:, dofs[d]].T)
            perm[dofs[d]] = 3 * node + d
    p = sp.csr_matrix((np.ones(perm.size), (perm, np.arange(perm.size))), shape=k.shape)
    return SystemMatrices(
        stiffness=(p @ k @ p.T).tocsr(), mass=(p @ m @ p.T).tocsr(), backend="skfem"
    )


def assemble(
    mesh: SolidMesh,
    material: Material,
    backend: str = "native",
    chunk: int = 20000,
    progress: ProgressCallback | None = None,
) -> SystemMatrices:
    """Assemble the stiffness and consistent mass matrices of ``mesh``.

    Parameters
    ----------
    mesh : SolidMesh
        The solid mesh (coordinates in m).
    material : Material
        Isotropic material (Pa, -, kg/m³).
    backend : {"native", "skfem"}
        Assembly back end (see the module docstring).
    chunk : int
        Elements processed at once by the native back end (bounds the memory peak).
    progress : ProgressCallback, optional
        Called as ``progress("assembly", done, total)``.

    Returns
    -------
    SystemMatrices
        K (N/m) and M (kg), DOF order ``3 * node + direction``.
    """
    if backend == "native":
        return _native(mesh, material, chunk, progress)
    if backend == "skfem":
        return _skfem(mesh, material)
    raise ValueError(f"unknown assembly backend {backend!r} (expected 'native' or 'skfem')")
