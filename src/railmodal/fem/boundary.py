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
* **Attachments** of a lumped mass (:func:`attach_equipment`): ``rbe3`` (the kinematic
  coupling above), ``springs`` (the paper's way: the mass is a rigid body with six DOFs
  of its own on stiff springs spread over the seat, :func:`link_matrices`) and ``rbe2``
  (the seat nodes follow the body rigidly, eliminated exactly by a master–slave
  transformation, :func:`constraint_transformation`). The last two extend the DOF vector
  by six body DOFs ``[u, θ]`` at the mass centre, after the structure's.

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
    "ATTACHMENTS",
    "DEFAULT_LINK_STIFFNESS_N_PER_M",
    "DIRECTIONS",
    "CoupledMass",
    "Equipment",
    "GroundedSpring",
    "MeshRegion",
    "attach_equipment",
    "constraint_transformation",
    "coupling_matrix",
    "fixed_dofs",
    "link_matrices",
    "mass_matrix",
    "rigid_node_map",
    "select_faces",
    "select_nodes",
    "spring_matrix",
    "surface_integrals",
]

DIRECTIONS = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class MeshRegion:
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
        """Return a short text naming the selection.

        Returns
        -------
        str
            ``surface 'motor_mount'``, ``node set 'seat'`` or ``box ((x0, y0, z0), ...)``.
        """
        if self.surface is not None:
            return f"surface '{self.surface}'"
        if self.node_set is not None:
            return f"node set '{self.node_set}'"
        return f"box {self.box}"


def _vec3(values: Sequence[float]) -> tuple[float, float, float]:
    """Return three values (x, y, z) as a tuple of floats."""
    x, y, z = (float(v) for v in values)
    return (x, y, z)


def _in_box(points: np.ndarray, box: Sequence[Sequence[float]] | None) -> np.ndarray:
    if box is None:
        raise ValueError("a selection needs one of surface, node_set, box")
    lo = np.minimum(box[0], box[1])
    hi = np.maximum(box[0], box[1])
    tol = 1e-9 * max(1.0, float(np.abs(points).max()))
    return np.asarray(((points >= lo - tol) & (points <= hi + tol)).all(axis=1), dtype=bool)


def select_nodes(mesh: SolidMesh, sel: MeshRegion, field: str | None = None) -> np.ndarray:
    """Return the node indices of a selection (all nodes of the patch, set or box).

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    sel : MeshRegion
        The selection.
    field : str or None, optional
        Configuration field named in error messages (``supports[0].select``).

    Returns
    -------
    ndarray of int
        Sorted node indices.

    Raises
    ------
    InputError
        The mesh has no such surface or node set, or the selection is empty.
    """
    if sel.surface is not None:
        if sel.surface not in mesh.surfaces:
            raise InputError(
                f"mesh has no surface '{sel.surface}' (has: {sorted(mesh.surfaces) or 'none'})",
                field=field,
            )
        nodes = np.unique(mesh.surfaces[sel.surface])
    elif sel.node_set is not None:
        if sel.node_set not in mesh.node_sets:
            raise InputError(
                f"mesh has no node set '{sel.node_set}' (has: {sorted(mesh.node_sets) or 'none'})",
                field=field,
            )
        nodes = np.unique(mesh.node_sets[sel.node_set])
    else:
        nodes = np.nonzero(_in_box(mesh.points, sel.box))[0]
    if nodes.size == 0:
        raise InputError(f"{sel.describe()} selects no nodes", field=field)
    return nodes


def select_faces(mesh: SolidMesh, sel: MeshRegion, field: str | None = None) -> np.ndarray:
    """Return the boundary faces of a selection.

    A surface gives its own faces; a node set or box gives the boundary faces whose nodes
    all belong to it.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    sel : MeshRegion
        The selection.
    field : str or None, optional
        Configuration field named in error messages (``supports[0].select``).

    Returns
    -------
    ndarray of int, shape (n_faces, n_face_nodes)
        Node indices of each face.

    Raises
    ------
    InputError
        The selection is empty or contains no boundary face.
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
        raise InputError(
            f"{sel.describe()} contains no boundary face (a spring or mass needs a surface patch)",
            field=field,
        )
    return faces


def surface_integrals(
    mesh: SolidMesh, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the quadrature data of a surface patch.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    faces : ndarray of int, shape (n_faces, n_face_nodes)
        The patch's faces.

    Returns
    -------
    points : ndarray, shape (n_faces, n_q, 3)
        Quadrature points (m), per face.
    weights : ndarray, shape (n_faces, n_q)
        Weights times the surface Jacobian (m²); they sum to the patch area.
    shape_values : ndarray, shape (n_q, n_face_nodes)
        The face shape functions at the reference quadrature points (-).
    """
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


def spring_matrix(
    mesh: SolidMesh, faces: np.ndarray, stiffness_n_per_m: Sequence[float]
) -> sp.csr_matrix:
    """Return the stiffness matrix of grounded springs distributed over a patch.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    faces : ndarray of int, shape (n_faces, n_face_nodes)
        The seat patch.
    stiffness_n_per_m : sequence of 3 float
        Total stiffness of the patch in x, y and z (N/m).

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n_dof, n_dof)
        ``Σ_d (k_d / A) ∫ N Nᵀ dA`` on direction d (N/m).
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
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )


def _rigid_patch(mesh: SolidMesh, faces: np.ndarray, position_m: Sequence[float]):
    """Quadrature of a patch with the rigid-motion operator about ``position_m``.

    Returns the patch's nodes, the face-local node index into them, ``S(x) = [I,
    -[x - p]×]`` at the quadrature points (f, q, 3, 6), the weights (f, q) (m²) and the
    shape values (q, n_face_nodes).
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
    return nodes, local, s, w, nq


def _moments(
    local: np.ndarray,
    n_nodes: int,
    s: np.ndarray,
    w: np.ndarray,
    nq: np.ndarray,
    weight: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``G = Σ_d c_d ∫ S_dᵀ S_d dA`` (6, 6) and ``B[:, a, d] = c_d ∫ S_d N_a dA`` (6, n, 3)
    for per-direction weights ``c = weight`` (3,)."""
    g = np.einsum("fq,fqdi,d,fqdj->ij", w, s, weight, s)
    b_nodes = np.zeros((n_nodes, 6, 3))  # B with the node index first
    contrib = np.einsum("fq,fqdj,d,qa->fajd", w, s, weight, nq)  # (f, a, 6, 3)
    for a in range(local.shape[1]):
        np.add.at(b_nodes, local[:, a], contrib[:, a])
    return g, b_nodes.transpose(1, 0, 2)


def coupling_matrix(
    mesh: SolidMesh, faces: np.ndarray, position_m: Sequence[float]
) -> tuple[np.ndarray, np.ndarray]:
    """Return the RBE3-style kinematic coupling of a reference point to a patch.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    faces : ndarray of int, shape (n_faces, n_face_nodes)
        The mount patch.
    position_m : sequence of 3 float
        The reference point (m).

    Returns
    -------
    dofs : ndarray, shape (n_patch_dof,)
        Global DOF indices of the patch nodes.
    t : ndarray, shape (6, n_patch_dof)
        ``[u_x, u_y, u_z, θ_x, θ_y, θ_z]`` of the reference point (m, rad) per unit patch
        DOF: the area-weighted least-squares rigid-body fit of the patch motion.

    Raises
    ------
    InputError
        The patch is degenerate (collinear nodes).
    """
    nodes, local, s, w, nq = _rigid_patch(mesh, faces, position_m)
    g, b = _moments(local, nodes.size, s, w, nq, np.ones(3))
    try:
        t = np.linalg.solve(g, b.reshape(6, -1))
    except np.linalg.LinAlgError:
        raise InputError("mount patch is degenerate (collinear nodes)") from None
    dofs = (3 * nodes[:, None] + np.arange(3)[None, :]).ravel()
    return dofs, t


def _body_mass(mass_kg: float, inertia_kg_m2: Sequence[float] | np.ndarray) -> np.ndarray:
    """6 × 6 rigid-body mass (kg, kg·m²) about the mass centre; inertia [Ixx, Iyy, Izz]
    or a 3 × 3 tensor."""
    inertia = np.asarray(inertia_kg_m2, dtype=float)
    if inertia.shape == (3,):
        inertia = np.diag(inertia)
    m_rb = np.zeros((6, 6))
    m_rb[:3, :3] = mass_kg * np.eye(3)
    m_rb[3:, 3:] = inertia
    return m_rb


def mass_matrix(
    mesh: SolidMesh,
    faces: np.ndarray,
    mass_kg: float,
    inertia_kg_m2: Sequence[float] | np.ndarray,
    position_m: Sequence[float],
) -> sp.csr_matrix:
    """Return the mass matrix of a rigid lumped mass coupled RBE3-style to a patch.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    faces : ndarray of int, shape (n_faces, n_face_nodes)
        The mount patch.
    mass_kg : float
        Mass (kg).
    inertia_kg_m2 : sequence of 3 float or ndarray, shape (3, 3)
        [Ixx, Iyy, Izz] or the full tensor about the mass centre, global axes (kg·m²).
    position_m : sequence of 3 float
        Centre of mass (m).

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n_dof, n_dof)
        ``Tᵀ diag(m, m, m, I) T`` (kg).
    """
    m_rb = _body_mass(mass_kg, inertia_kg_m2)
    dofs, t = coupling_matrix(mesh, faces, position_m)
    local = t.T @ m_rb @ t
    n = mesh.n_dof
    rows = np.repeat(dofs, dofs.size)
    cols = np.tile(dofs, dofs.size)
    return sp.csr_matrix((local.ravel(), (rows, cols)), shape=(n, n))


def fixed_dofs(
    mesh: SolidMesh, sel: MeshRegion, directions: Sequence[str], field: str | None = None
) -> np.ndarray:
    """Return the global indices of the DOFs fixed by one support.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    sel : MeshRegion
        The supported nodes.
    directions : sequence of {"x", "y", "z"}
        The fixed directions.
    field : str or None, optional
        Configuration field named in error messages (``supports[0].select``).

    Returns
    -------
    ndarray of int
        DOF indices ``3 * node + direction``.
    """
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
    selection : MeshRegion
        The seat surface.
    stiffness_n_per_m : dict of str to 3-tuple
        Total stiffness in x, y, z (N/m) per load condition; key ``"*"`` applies to all.
    """

    name: str
    selection: MeshRegion
    stiffness_n_per_m: dict[str, tuple[float, float, float]]

    def stiffness_for(self, load: str) -> tuple[float, float, float]:
        """Return the stiffness in one load condition.

        Parameters
        ----------
        load : str
            The load condition (``AW0``...).

        Returns
        -------
        tuple of 3 float
            Total stiffness in x, y, z (N/m): that of ``load``, else that of ``"*"``.

        Raises
        ------
        InputError
            Neither ``load`` nor ``"*"`` has a stiffness.
        """
        if load in self.stiffness_n_per_m:
            return self.stiffness_n_per_m[load]
        if "*" in self.stiffness_n_per_m:
            return self.stiffness_n_per_m["*"]
        raise InputError(
            f"spring '{self.name}' has no stiffness for load condition "
            f"'{load}' (has: {sorted(self.stiffness_n_per_m)})"
        )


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
    selection : MeshRegion
        Mount surface.
    """

    name: str
    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    position_m: tuple[float, float, float]
    selection: MeshRegion


#: How a lumped mass is attached to its mount surface (see :func:`attach_equipment`).
ATTACHMENTS = ("springs", "rbe2", "rbe3")

#: Default total stiffness (N/m) per direction of the ``springs`` attachment. The paper sets
#: "a relatively large stiffness value" without a number; 1e10 N/m puts a 600 kg motor's
#: bounce on its links at sqrt(k/m)/2π = 650 Hz (180 kg gearbox: 1.2 kHz), far above the
#: frame modes of interest, while 1e9 N/m (205 Hz) lowered modes above 65 Hz by 3–8 %
#: (REFERENCES §8). Assumed, like every link stiffness; not from the paper.
DEFAULT_LINK_STIFFNESS_N_PER_M = 1.0e10


def rigid_node_map(
    points: np.ndarray, nodes: np.ndarray, position_m: Sequence[float]
) -> np.ndarray:
    """Return the map from a rigid body's motion to the displacements of nodes.

    Parameters
    ----------
    points : ndarray, shape (n_nodes_total, 3)
        Node coordinates (m).
    nodes : ndarray of int, shape (n,)
        The nodes that follow the body.
    position_m : sequence of 3 float
        The body's reference point (m).

    Returns
    -------
    ndarray, shape (3 n, 6)
        Displacement (m) of ``nodes`` (DOF order ``3 * node + direction``) per unit body
        motion ``[u, θ]`` (m, rad): ``u + θ × (x - p)``.
    """
    r = points[nodes] - np.asarray(position_m, dtype=float)
    out = np.zeros((nodes.size, 3, 6))
    out[:, 0, 0] = out[:, 1, 1] = out[:, 2, 2] = 1.0
    out[:, 0, 4], out[:, 0, 5] = r[:, 2], -r[:, 1]
    out[:, 1, 3], out[:, 1, 5] = -r[:, 2], r[:, 0]
    out[:, 2, 3], out[:, 2, 4] = r[:, 1], -r[:, 0]
    return out.reshape(3 * nodes.size, 6)


def link_matrices(
    mesh: SolidMesh,
    faces: np.ndarray,
    position_m: Sequence[float],
    stiffness_n_per_m: Sequence[float],
) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray, np.ndarray]:
    """Return the stiff-spring link between a rigid body and a patch.

    The springs are spread over the patch like the grounded springs
    (:func:`spring_matrix`): energy ``½ Σ_d (k_d/A) ∫ (N u - S q)_d² dA``, ``k_d`` the
    total stiffness (N/m) in direction d, ``q = [u, θ]`` the body's motion. A rigid
    translation of the patch against the body meets exactly ``k_d``; the rotational
    stiffness follows from the patch's extent (``k_rot,x = k_y ∫z² + k_z ∫y²`` over A, r
    from the body point).

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    faces : ndarray of int, shape (n_faces, n_face_nodes)
        The seat patch.
    position_m : sequence of 3 float
        The body's point (m), where its six DOFs ``[u, θ]`` sit.
    stiffness_n_per_m : sequence of 3 float
        Total link stiffness in x, y, z (N/m).

    Returns
    -------
    k_uu : csr_matrix, shape (n_dof, n_dof)
        Patch block (N/m): the same as :func:`spring_matrix`.
    dofs : ndarray of int
        Patch DOFs (rows of ``k_uq``).
    k_uq : ndarray, shape (n_patch_dof, 6)
        Coupling block (N/m, N/rad).
    k_qq : ndarray, shape (6, 6)
        Body block: the 6-component stiffness of the link against a rigid patch.
    """
    nodes, local, s, w, nq = _rigid_patch(mesh, faces, position_m)
    area = float(w.sum())
    weight = np.asarray(stiffness_n_per_m, dtype=float) / area
    g, b = _moments(local, nodes.size, s, w, nq, weight)
    dofs = (3 * nodes[:, None] + np.arange(3)[None, :]).ravel()
    return spring_matrix(mesh, faces, stiffness_n_per_m), dofs, -b.reshape(6, -1).T, g


@dataclass(frozen=True)
class Equipment:
    """A lumped mass and its attachment, as matrices on the extended DOF vector.

    The extended vector is the structure's DOFs (``3 * node + direction``) followed by
    six DOFs ``[u_x, u_y, u_z, θ_x, θ_y, θ_z]`` (m, rad) for each body attached by
    ``springs`` or ``rbe2``, at its centre of mass.

    Attributes
    ----------
    name : str
        Label.
    kind : {"springs", "rbe2", "rbe3"}
        ``springs``: the body on stiff springs to the seat (:func:`link_matrices`);
        ``rbe2``: the seat nodes follow the body rigidly (master–slave elimination,
        :func:`constraint_transformation`); ``rbe3``: no body DOFs, the mass follows the
        seat's least-squares rigid motion and adds no stiffness (:func:`mass_matrix`).
    mass : csr_matrix, shape (n_total, n_total)
        Its mass matrix (kg, kg·m²).
    links : csr_matrix or None
        Link stiffness (N/m) on the extended vector (``springs``).
    seat_stiffness : csr_matrix or None
        The links' patch block (N/m, structure DOFs): the forces the links can apply to
        the seat (for the reduced basis).
    seat_condensed : csr_matrix or None
        The links with a massless body condensed out (N/m, structure DOFs):
        ``K_uu − K_uq K_qq⁻¹ K_qu``, the stiffness they add to the seat's deformation.
    body : slice or None
        The body's six DOFs in the extended vector.
    slaves : ndarray of int or None
        Seat DOFs tied to the body (``rbe2``).
    slave_map : ndarray or None
        ``(n_slaves, 6)``: their displacement per unit body motion (``rbe2``).
    link_stiffness_n_per_m : tuple or None
        The links' total stiffness per direction (N/m).
    position_m : tuple
        The mass centre (m).
    """

    name: str
    kind: str
    mass: sp.csr_matrix
    links: sp.csr_matrix | None = None
    seat_stiffness: sp.csr_matrix | None = None
    seat_condensed: sp.csr_matrix | None = None
    body: slice | None = None
    slaves: np.ndarray | None = None
    slave_map: np.ndarray | None = None
    link_stiffness_n_per_m: tuple[float, float, float] | None = None
    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)


def _embed(n: int, rows: np.ndarray, cols: np.ndarray, block: np.ndarray) -> sp.csr_matrix:
    return sp.csr_matrix(
        (block.ravel(), (np.repeat(rows, cols.size), np.tile(cols, rows.size))), shape=(n, n)
    )


def attach_equipment(
    mesh: SolidMesh,
    faces: np.ndarray,
    name: str,
    mass_kg: float,
    inertia_kg_m2: Sequence[float] | np.ndarray,
    position_m: Sequence[float],
    kind: str = "springs",
    *,
    n_total: int | None = None,
    body_offset: int | None = None,
    link_stiffness_n_per_m: Sequence[float] | None = None,
) -> Equipment:
    """Build the matrices of one lumped mass attached to a patch.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    faces : ndarray of int, shape (n_faces, n_face_nodes)
        The mount patch.
    name : str
        Label of the mass.
    mass_kg : float
        Mass (kg).
    inertia_kg_m2 : sequence of 3 float or ndarray, shape (3, 3)
        [Ixx, Iyy, Izz] or the full tensor about the mass centre, global axes (kg·m²).
    position_m : sequence of 3 float
        Centre of mass (m).
    kind : {"springs", "rbe2", "rbe3"}, optional
        The attachment (see :class:`Equipment`).
    n_total : int or None, optional
        The extended DOF count (default: the structure's, ``mesh.n_dof``).
    body_offset : int or None, optional
        Index of the first of this body's six DOFs (``springs``, ``rbe2``).
    link_stiffness_n_per_m : sequence of 3 float or None, optional
        The links' total stiffness per direction (N/m; default
        :data:`DEFAULT_LINK_STIFFNESS_N_PER_M`).

    Returns
    -------
    Equipment
        The mass matrix (kg, kg·m²) and, by kind, the links or the rbe2 tie.

    Raises
    ------
    InputError
        Unknown ``kind``, or a degenerate mount patch.
    ValueError
        A ``springs`` or ``rbe2`` attachment without room for its body DOFs in ``n_total``.
    """
    if kind not in ATTACHMENTS:
        raise InputError(f"unknown attachment '{kind}' (expected one of {list(ATTACHMENTS)})")
    n = mesh.n_dof
    n_total = n if n_total is None else n_total
    pos = _vec3(position_m)
    if kind == "rbe3":
        mm = mass_matrix(mesh, faces, mass_kg, inertia_kg_m2, position_m)
        if n_total > n:
            mm = sp.csr_matrix(sp.block_diag([mm, sp.csr_matrix((n_total - n,) * 2)]))
        return Equipment(name, kind, mm, position_m=pos)
    if body_offset is None or body_offset + 6 > n_total:
        raise ValueError("a springs/rbe2 attachment needs its six body DOFs in n_total")
    body = np.arange(body_offset, body_offset + 6)
    mm = _embed(n_total, body, body, _body_mass(mass_kg, inertia_kg_m2))
    if kind == "rbe2":
        nodes = np.unique(faces)
        slaves = (3 * nodes[:, None] + np.arange(3)[None, :]).ravel()
        return Equipment(
            name,
            kind,
            mm,
            body=slice(body_offset, body_offset + 6),
            slaves=slaves,
            slave_map=rigid_node_map(mesh.points, nodes, position_m),
            position_m=pos,
        )
    k = _vec3(
        link_stiffness_n_per_m
        if link_stiffness_n_per_m is not None
        else (DEFAULT_LINK_STIFFNESS_N_PER_M,) * 3
    )
    k_uu, dofs, k_uq, k_qq = link_matrices(mesh, faces, position_m, k)
    pad = sp.block_diag([k_uu, sp.csr_matrix((n_total - n,) * 2)], format="csr")
    links = (
        pad
        + _embed(n_total, dofs, body, k_uq)
        + _embed(n_total, body, dofs, k_uq.T)
        + _embed(n_total, body, body, k_qq)
    )
    condensed = k_uu - _embed(n, dofs, dofs, k_uq @ np.linalg.solve(k_qq, k_uq.T))
    return Equipment(
        name,
        kind,
        mm,
        links=sp.csr_matrix(links),
        seat_stiffness=k_uu,
        seat_condensed=sp.csr_matrix(condensed),
        body=slice(body_offset, body_offset + 6),
        link_stiffness_n_per_m=k,
        position_m=pos,
    )


def constraint_transformation(
    n_total: int, equipment: Sequence[Equipment], fixed: np.ndarray | None = None
) -> sp.csr_matrix | None:
    """Master–slave elimination of the ``rbe2`` ties and of the fixed DOFs.

    The reduced problem ``Tᵀ K T``, ``Tᵀ M T`` is exact: the constraint is eliminated,
    not approximated by a stiffness.

    Parameters
    ----------
    n_total : int
        The extended DOF count (structure plus six per body).
    equipment : sequence of Equipment
        The attached masses; only the ``rbe2`` ones matter.
    fixed : ndarray of int or None, optional
        DOFs fixed by the supports.

    Returns
    -------
    scipy.sparse.csr_matrix or None
        ``T`` (n_total, n_kept) with ``u = T w``: each kept DOF is one column; a slave
        DOF (an ``rbe2`` seat DOF) is ``slave_map @ q`` of its body's columns; fixed DOFs
        are zero rows. None when there is no ``rbe2`` tie.

    Raises
    ------
    InputError
        A seat DOF tied to two bodies, or tied and fixed.
    ValueError
        An ``rbe2`` equipment without its slave DOFs, slave map or body (not made by
        :func:`attach_equipment`).
    """
    tied = []
    for e in equipment:
        if e.kind != "rbe2":
            continue
        if e.slaves is None or e.slave_map is None or e.body is None:
            raise ValueError(f"rbe2 '{e.name}' has no slaves, slave_map or body")
        tied.append((e.name, e.slaves, e.slave_map, e.body))
    if not tied:
        return None
    owner = np.full(n_total, -1)
    fixed_mask = np.zeros(n_total, dtype=bool)
    if fixed is not None and len(fixed):
        fixed_mask[np.asarray(fixed, dtype=np.int64)] = True
    for i, (name, slaves, _, _) in enumerate(tied):
        if (owner[slaves] >= 0).any():
            raise InputError(
                f"rbe2 '{name}' ties seat nodes already tied to "
                f"'{tied[int(owner[slaves].max())][0]}'"
            )
        if fixed_mask[slaves].any():
            raise InputError(f"rbe2 '{name}' ties seat nodes that a support fixes")
        owner[slaves] = i
    kept = np.nonzero((owner < 0) & ~fixed_mask)[0]
    col = np.full(n_total, -1)
    col[kept] = np.arange(kept.size)
    rows, cols, vals = [kept], [col[kept]], [np.ones(kept.size)]
    for _, slaves, slave_map, body in tied:
        body_cols = col[np.arange(n_total)[body]]
        rows.append(np.repeat(slaves, 6))
        cols.append(np.tile(body_cols, slaves.size))
        vals.append(slave_map.ravel())
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(n_total, kept.size),
    )
