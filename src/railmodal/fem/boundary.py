"""Boundary conditions: selections, fixed DOFs, distributed grounded springs, coupled masses.

Every condition acts on a *selection* of the mesh: a named surface patch, a named node set
or an axis-aligned box. The matrices produced here are added to the free structure's K
and M (DOF order ``3 * node + direction``):

* **Fixed DOFs** are eliminated (the solver keeps only the free DOFs).
* **Grounded springs** are distributed over the patch as a consistent elastic foundation,
  ``K_s = Σ_d (k_d / A) ∫ N Nᵀ dA`` on direction d, A the patch area: a rigid translation
  of the patch meets exactly the total stiffness ``k_d`` (N/m), whatever the mesh.
* **Lumped masses** with rotary inertia are coupled RBE3-style: the mass point follows the
  area-weighted least-squares rigid-body motion of its mount surface,
  ``q = T u`` with ``T = G⁻¹ ∫ Sᵀ N dA``, ``G = ∫ Sᵀ S dA``, ``S(x) = [I, -[x - p]×]``
  (p = mass position). The mass adds ``Tᵀ diag(m, m, m, I) T`` to M and no stiffness: it
  does not stiffen its mount, unlike a "stiff spring" link.

Rotations are small rotation vectors (rad) about the global axes; rotary inertia (kg·m²)
is about the mass's own centre in global axes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from railmodal.errors import InputError
from railmodal.fem.elements import gauss_quad, gauss_tri, reference_element
from railmodal.fem.mesh import SolidMesh, boundary_faces

__all__ = [
    "DIRECTIONS",
    "CoupledMass",
    "GroundedSpring",
    "Selection",
    "coupling_matrix",
    "fixed_dofs",
    "mass_matrix",
    "select_faces",
    "select_nodes",
    "spring_matrix",
    "surface_integrals",
]

DIRECTIONS = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class Selection:
    """A part of the mesh: exactly one of ``surface``, ``node_set`` or ``box``.

    Attributes
    ----------
    surface : str, optional
        Name of a surface patch (physical surface) of the mesh.
    node_set : str, optional
        Name of a node set of the mesh.
    box : tuple of two 3-tuples, optional
        Opposite corners (m) of an axis-aligned box; nodes on its faces are included.
    """

    surface: str | None = None
    node_set: str | None = None
    box: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None

    def describe(self) -> str:
        """Short text such as ``surface 'motor_mount'``."""
        if self.surface is not None:
            return f"surface '{self.surface}'"
        if self.node_set is not None:
            return f"node set '{self.node_set}'"
        return f"box {self.box}"


def _in_box(points: np.ndarray, box) -> np.ndarray:
    lo = np.minimum(box[0], box[1])
    hi = np.maximum(box[0], box[1])
    tol = 1e-9 * max(1.0, float(np.abs(points).max()))
    return ((points >= lo - tol) & (points <= hi + tol)).all(axis=1)


def select_nodes(mesh: SolidMesh, sel: Selection, field: str | None = None) -> np.ndarray:
    """Node indices of a selection (all nodes of the patch, set or box)."""
    if sel.surface is not None:
        if sel.surface not in mesh.surfaces:
            raise InputError(f"mesh has no surface '{sel.surface}' (has: "
                             f"{sorted(mesh.surfaces) or 'none'})", field=field)
        nodes = np.unique(mesh.surfaces[sel.surface])
    elif sel.node_set is not None:
        if sel.node_set not in mesh.node_sets:
            raise InputError(f"mesh has no node set '{sel.node_set}' (has: "
                             f"{sorted(mesh.node_sets) or 'none'})", field=field)
        nodes = np.unique(mesh.node_sets[sel.node_set])
    else:
        nodes = np.nonzero(_in_box(mesh.points, sel.box))[0]
    if nodes.size == 0:
        raise InputError(f"{sel.describe()} selects no nodes", field=field)
    return nodes


def select_faces(mesh: SolidMesh, sel: Selection, field: str | None = None) -> np.ndarray:
    """Boundary faces of a selection, (n_faces, n_face_nodes).

    A surface gives its own faces; a node set or box gives the boundary faces whose nodes
    all belong to it.
    """
    if sel.surface is not None:
        select_nodes(mesh, sel, field)
        return mesh.surfaces[sel.surface]
    nodes = select_nodes(mesh, sel, field)
    mask = np.zeros(mesh.n_nodes, dtype=bool)
    mask[nodes] = True
    faces = boundary_faces(mesh)
    faces = faces[mask[faces].all(axis=1)]
    if faces.shape[0] == 0:
        raise InputError(f"{sel.describe()} contains no boundary face (a spring or mass "
                         "needs a surface patch)", field=field)
    return faces


def surface_integrals(mesh: SolidMesh, faces: np.ndarray):
    """Quadrature data on a patch: points (n_q, 3) (m), weights (n_q,) (m²), shape values
    (n_q, n_face_nodes) and the face index of each point."""
    kind = mesh.face_type
    ref = reference_element(kind)
    order = 2 if kind in ("triangle", "quad") else 5
    xq, wq = gauss_tri(order) if kind.startswith("tri") else gauss_quad(3)
    nq = ref.values(xq)  # (q, nfn)
    dq = ref.gradients(xq)  # (q, nfn, 2)
    xe = mesh.points[faces]  # (f, nfn, 3)
    pts = np.einsum("qn,fnd->fqd", nq, xe)
    tang = np.einsum("qnk,fnd->fqkd", dq, xe)  # (f, q, 2, 3)
    normal = np.cross(tang[:, :, 0], tang[:, :, 1])
    jac = np.linalg.norm(normal, axis=2)  # (f, q)
    w = jac * wq[None, :]
    return pts, w, nq


def spring_matrix(mesh: SolidMesh, faces: np.ndarray,
                  stiffness_n_per_m: Sequence[float]) -> sp.csr_matrix:
    """Stiffness of grounded springs distributed over ``faces`` (N/m, full DOF size).

    ``stiffness_n_per_m`` is the total stiffness of the patch in x, y and z.
    """
    _, w, nq = surface_integrals(mesh, faces)
    area = float(w.sum())
    local = np.einsum("fq,qa,qb->fab", w, nq, nq)  # ∫ Na Nb dA per face
    rows, cols, vals = [], [], []
    nfn = faces.shape[1]
    for d, k in enumerate(stiffness_n_per_m):
        if k == 0:
            continue
        dofs = 3 * faces + d
        rows.append(np.repeat(dofs, nfn, axis=1).ravel())
        cols.append(np.tile(dofs, (1, nfn)).ravel())
        vals.append((k / area) * local.ravel())
    n = mesh.n_dof
    if not rows:
        return sp.csr_matrix((n, n))
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(n, n))


def coupling_matrix(mesh: SolidMesh, faces: np.ndarray, position_m: Sequence[float]):
    """RBE3-style kinematic coupling of a reference point to a patch.

    Returns
    -------
    dofs : ndarray, shape (n_patch_dof,)
        Global DOF indices of the patch nodes.
    t : ndarray, shape (6, n_patch_dof)
        ``[u_x, u_y, u_z, θ_x, θ_y, θ_z]`` of the reference point (m, rad) per unit patch
        DOF: the area-weighted least-squares rigid-body fit of the patch motion.
    """
    pts, w, nq = surface_integrals(mesh, faces)
    nodes, local = np.unique(faces, return_inverse=True)
    local = local.reshape(faces.shape)
    r = pts - np.asarray(position_m, dtype=float)  # (f, q, 3)
    # S(x) = [I, -[r]x]; rigid displacement = S q
    s = np.zeros((*r.shape[:2], 3, 6))
    s[..., 0, 0] = s[..., 1, 1] = s[..., 2, 2] = 1.0
    s[..., 0, 4], s[..., 0, 5] = r[..., 2], -r[..., 1]
    s[..., 1, 3], s[..., 1, 5] = -r[..., 2], r[..., 0]
    s[..., 2, 3], s[..., 2, 4] = r[..., 1], -r[..., 0]
    g = np.einsum("fq,fqij,fqik->jk", w, s, s)
    # B[:, node, d] = ∫ S[d, :] N_node dA
    b = np.zeros((6, nodes.size, 3))
    contrib = np.einsum("fq,fqdj,qa->fajd", w, s, nq)  # (f, a, 6, 3)
    for a in range(faces.shape[1]):
        np.add.at(b, (slice(None), local[:, a]), contrib[:, a].transpose(1, 0, 2))
    try:
        t = np.linalg.solve(g, b.reshape(6, -1))
    except np.linalg.LinAlgError:
        raise InputError("mount patch is degenerate (collinear nodes)") from None
    dofs = (3 * nodes[:, None] + np.arange(3)[None, :]).ravel()
    return dofs, t


def mass_matrix(mesh: SolidMesh, faces: np.ndarray, mass_kg: float,
                inertia_kg_m2: Sequence[float] | np.ndarray, position_m: Sequence[float]
                ) -> sp.csr_matrix:
    """Mass matrix (kg, full DOF size) of a rigid lumped mass coupled RBE3-style to a patch.

    ``inertia_kg_m2`` is [Ixx, Iyy, Izz] or a full 3×3 tensor about the mass centre
    (global axes).
    """
    inertia = np.asarray(inertia_kg_m2, dtype=float)
    if inertia.shape == (3,):
        inertia = np.diag(inertia)
    m_rb = np.zeros((6, 6))
    m_rb[:3, :3] = mass_kg * np.eye(3)
    m_rb[3:, 3:] = inertia
    dofs, t = coupling_matrix(mesh, faces, position_m)
    local = t.T @ m_rb @ t
    n = mesh.n_dof
    rows = np.repeat(dofs, dofs.size)
    cols = np.tile(dofs, dofs.size)
    return sp.csr_matrix((local.ravel(), (rows, cols)), shape=(n, n))


def fixed_dofs(mesh: SolidMesh, sel: Selection, directions: Sequence[str],
               field: str | None = None) -> np.ndarray:
    """Global indices of the DOFs fixed by one support."""
    nodes = select_nodes(mesh, sel, field)
    d = np.array([DIRECTIONS[c] for c in directions], dtype=np.int64)
    return (3 * nodes[:, None] + d[None, :]).ravel()


@dataclass(frozen=True)
class GroundedSpring:
    """A named grounded spring patch: ``stiffness_n_per_m`` per load condition.

    Attributes
    ----------
    name : str
        Label used in reports.
    selection : Selection
        The seat surface.
    stiffness_n_per_m : dict of str to 3-tuple
        Total stiffness in x, y, z (N/m) per load condition; key ``"*"`` applies to all.
    """

    name: str
    selection: Selection
    stiffness_n_per_m: dict[str, tuple[float, float, float]]

    def stiffness_for(self, load: str) -> tuple[float, float, float]:
        """Stiffness (N/m) in load condition ``load``."""
        if load in self.stiffness_n_per_m:
            return self.stiffness_n_per_m[load]
        if "*" in self.stiffness_n_per_m:
            return self.stiffness_n_per_m["*"]
        raise InputError(f"spring '{self.name}' has no stiffness for load condition "
                         f"'{load}' (has: {sorted(self.stiffness_n_per_m)})")


@dataclass(frozen=True)
class CoupledMass:
    """A named lumped mass with rotary inertia on a mount patch.

    Attributes
    ----------
    name : str
        Label used in reports.
    mass_kg : float
        Mass (kg).
    inertia_kg_m2 : 3-tuple
        Principal moments Ixx, Iyy, Izz about its centre, global axes (kg·m²).
    position_m : 3-tuple
        Centre of mass (m).
    selection : Selection
        Mount surface.
    """

    name: str
    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    position_m: tuple[float, float, float]
    selection: Selection
