"""Solid meshes: the :class:`SolidMesh` container, meshing with gmsh, import with meshio.

Node order inside every element is the VTK/meshio order documented in
:mod:`railmodal.fem.elements` (identical to Abaqus/CalculiX). Readers convert:

* gmsh ``.msh`` and the gmsh API: ``tetra10`` nodes 8 and 9 are swapped, ``hexahedron20``
  mid-edge nodes are permuted (meshio's reader and :func:`mesh_from_gmsh` both convert);
* Nastran ``CTETRA``/``CHEXA``: ``CHEXA`` (20 nodes) lists the four vertical mid-edge
  nodes before the top ones (meshio converts);
* Abaqus/CalculiX ``.inp`` and VTK: already in this order.

After reading, :func:`check_node_order` verifies each quadratic element geometrically
(each mid-edge node must lie near the middle of its edge) and repairs elements whose mid
nodes are permuted; inverted tetrahedra are re-oriented. Coordinates are in metres.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from railmodal.errors import InputError
from railmodal.fem.elements import FACE_TYPE, HEX_EDGES, face_local_nodes, reference_element

if TYPE_CHECKING:
    from railmodal.fem.geometry import FrameParameters

__all__ = [
    "SUPPORTED_CELLS",
    "SolidMesh",
    "boundary_faces",
    "box_mesh",
    "check_node_order",
    "frame_mesh",
    "generate_mesh",
    "mesh_from_gmsh",
    "read_mesh",
    "write_mesh",
]

#: Volume cell types the assembly supports (meshio names).
SUPPORTED_CELLS = ("tetra", "tetra10", "hexahedron", "hexahedron20")

# gmsh element type numbers and the permutation gmsh → VTK order.
_GMSH_TYPES = {
    4: "tetra",
    11: "tetra10",
    5: "hexahedron",
    17: "hexahedron20",
    2: "triangle",
    9: "triangle6",
    3: "quad",
    16: "quad8",
}
_GMSH_TO_VTK = {
    "tetra10": [0, 1, 2, 3, 4, 5, 6, 7, 9, 8],
    "hexahedron20": [0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15],
    "quad8": [0, 1, 2, 3, 4, 5, 6, 7],
}
_EDGES = {
    "tetra10": [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)],
    "hexahedron20": HEX_EDGES,
}
_N_VERTS = {"tetra": 4, "tetra10": 4, "hexahedron": 8, "hexahedron20": 8}


@dataclass(frozen=True)
class SolidMesh:
    """A solid mesh of one element type.

    Attributes
    ----------
    points : ndarray, shape (n_nodes, 3)
        Node coordinates (m).
    cell_type : str
        meshio cell type, one of :data:`SUPPORTED_CELLS`.
    cells : ndarray, shape (n_cells, n_cell_nodes)
        Node indices of each element, VTK node order.
    surfaces : mapping of str to ndarray
        Named surface patches: boundary faces (n_faces, n_face_nodes) as node indices, face
        type ``FACE_TYPE[cell_type]``.
    node_sets : mapping of str to ndarray
        Named node sets (node indices).
    source : str
        Where the mesh came from (file name or ``"gmsh"``).
    """

    points: np.ndarray
    cell_type: str
    cells: np.ndarray
    surfaces: Mapping[str, np.ndarray] = field(default_factory=dict)
    node_sets: Mapping[str, np.ndarray] = field(default_factory=dict)
    source: str = ""

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.points.shape[0])

    @property
    def n_cells(self) -> int:
        """Number of volume elements."""
        return int(self.cells.shape[0])

    @property
    def n_dof(self) -> int:
        """Number of displacement degrees of freedom (3 per node)."""
        return 3 * self.n_nodes

    @property
    def face_type(self) -> str:
        """Name the meshio type of the boundary faces (``triangle6`` for ``tetra10``...)."""
        return FACE_TYPE[self.cell_type]


def boundary_faces(mesh: SolidMesh) -> np.ndarray:
    """Return the faces that belong to exactly one element.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh.

    Returns
    -------
    ndarray of int, shape (n_faces, n_face_nodes)
        Node indices of each boundary face, in the element's local face order
        (:func:`railmodal.fem.elements.face_local_nodes`).
    """
    local = face_local_nodes(mesh.cell_type)
    faces = mesh.cells[:, local].reshape(-1, local.shape[1])
    nv = 3 if mesh.face_type.startswith("tri") else 4
    key = np.sort(faces[:, :nv], axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return faces[counts[inverse.ravel()] == 1]


def _element_jacobian_det(mesh: SolidMesh, cells: np.ndarray) -> np.ndarray:
    ref = reference_element(mesh.cell_type)
    centre = ref.nodes[: _N_VERTS[mesh.cell_type]].mean(axis=0, keepdims=True)
    grad = ref.gradients(centre)[0]  # (n_nodes, 3)
    jac = np.einsum("end,nk->edk", mesh.points[cells], grad)
    return np.linalg.det(jac)


def check_node_order(mesh: SolidMesh) -> SolidMesh:
    """Verify (and where possible repair) the element node order of ``mesh``.

    Quadratic elements: every mid-edge node must lie within 30 % of the edge length of the
    edge's midpoint; elements whose mid nodes are merely permuted are repaired by matching
    each edge with the nearest mid node. Tetrahedra with negative Jacobian are re-oriented;
    inverted hexahedra are an input error.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh to check.

    Returns
    -------
    SolidMesh
        ``mesh`` with its elements' node order repaired (a new object; the input is not
        changed).

    Raises
    ------
    InputError
        Mid nodes far from every edge midpoint, or inverted hexahedra.
    """
    cells = mesh.cells.copy()
    ct = mesh.cell_type
    if ct in _EDGES:
        nv = _N_VERTS[ct]
        edges = np.array(_EDGES[ct])
        pts = mesh.points
        mids_expected = 0.5 * (pts[cells[:, edges[:, 0]]] + pts[cells[:, edges[:, 1]]])
        length = np.linalg.norm(pts[cells[:, edges[:, 0]]] - pts[cells[:, edges[:, 1]]], axis=2)
        actual = pts[cells[:, nv:]]
        err = np.linalg.norm(actual - mids_expected, axis=2) / np.maximum(length, 1e-300)
        # candidates: elements whose nearest-midpoint matching differs from the given order
        dist_all = np.linalg.norm(mids_expected[:, :, None, :] - actual[:, None, :, :], axis=3)
        bad = np.nonzero(
            (dist_all.argmin(axis=2) != np.arange(edges.shape[0])).any(axis=1)
            | (err.max(axis=1) > 0.3)
        )[0]
        if bad.size:
            # elements whose mid nodes look permuted: match each edge with the nearest mid node
            d = np.linalg.norm(
                mids_expected[bad][:, :, None, :] - actual[bad][:, None, :, :], axis=3
            ) / np.maximum(length[bad][:, :, None], 1e-300)
            choice = d.argmin(axis=2)
            is_perm = (np.sort(choice, axis=1) == np.arange(edges.shape[0])).all(axis=1)
            best_err = np.take_along_axis(d, choice[:, :, None], axis=2)[:, :, 0].max(axis=1)
            better = is_perm & (best_err < 0.5 * err[bad].max(axis=1)) & (best_err <= 0.3)
            fix = bad[better]
            cells[fix, nv:] = np.take_along_axis(cells[fix, nv:], choice[better], axis=1)
            still = int((err[bad[~better]].max(axis=1) > 0.3).sum())
            # curved elements on thin walls may legitimately exceed the tolerance; a
            # wrong node order shows up in (nearly) every element
            if still > 0.05 * cells.shape[0]:
                raise InputError(
                    f"{still} of {cells.shape[0]} {ct} elements have mid-edge nodes far from "
                    f"their edges (first: element {int(bad[~better][0]) + 1}, 1-based); "
                    "unsupported node "
                    "order or badly distorted elements",
                    source=mesh.source or None,
                )
    det = _element_jacobian_det(mesh, cells)
    if (det <= 0).any():
        neg = det <= 0
        if ct.startswith("tetra"):
            perm = [0, 2, 1, 3, 6, 5, 4, 7, 9, 8][: cells.shape[1]]
            cells[neg] = cells[neg][:, perm]
        else:
            raise InputError(
                f"{int(neg.sum())} inverted {ct} elements (first: element "
                f"{int(np.nonzero(neg)[0][0]) + 1}, 1-based)",
                source=mesh.source or None,
            )
    return SolidMesh(
        points=mesh.points,
        cell_type=ct,
        cells=cells,
        surfaces=mesh.surfaces,
        node_sets=mesh.node_sets,
        source=mesh.source,
    )


def _compact(points: np.ndarray, cells: np.ndarray, surfaces: dict, node_sets: dict):
    used = np.unique(cells)
    if used.size == points.shape[0]:
        return points, cells, surfaces, node_sets
    new = -np.ones(points.shape[0], dtype=np.int64)
    new[used] = np.arange(used.size)
    surfaces = {k: new[v] for k, v in surfaces.items()}
    surfaces = {k: v[(v >= 0).all(axis=1)] for k, v in surfaces.items()}
    node_sets = {k: new[v][new[v] >= 0] for k, v in node_sets.items()}
    return points[used], new[cells], surfaces, node_sets


def read_mesh(path: str | os.PathLike[str]) -> SolidMesh:
    """Read a solid mesh with meshio (``.inp``, ``.bdf``/``.nas``, ``.msh``, ``.vtk``/``.vtu``).

    The volume elements must be of one type among :data:`SUPPORTED_CELLS`. Named surface
    patches come from named face cell sets (gmsh physical surfaces); node sets from the
    file's point sets (Abaqus ``*NSET``).

    Parameters
    ----------
    path : str or path-like
        The mesh file; coordinates are taken as metres.

    Returns
    -------
    SolidMesh
        The mesh, node order checked (:func:`check_node_order`).

    Raises
    ------
    InputError
        File missing or unreadable, no supported volume cells, or mixed volume types.
    """
    import meshio

    source = Path(path)
    if not source.is_file():
        raise InputError("mesh file does not exist", source=source)
    try:
        m = meshio.read(source)
    except Exception as exc:  # meshio raises many types for malformed files
        raise InputError(f"cannot read mesh: {exc}", source=source) from None
    vol_types = {b.type for b in m.cells if b.type in SUPPORTED_CELLS}
    other_vol = {b.type for b in m.cells if b.dim == 3} - vol_types
    if not vol_types:
        raise InputError(
            f"no supported volume elements (found {sorted({b.type for b in m.cells})}; "
            f"expected one of {list(SUPPORTED_CELLS)})",
            source=source,
        )
    if len(vol_types) > 1 or other_vol:
        raise InputError(
            f"mixed volume element types {sorted(vol_types | other_vol)}; one type expected",
            source=source,
        )
    ct = vol_types.pop()
    cells = np.vstack([b.data for b in m.cells if b.type == ct]).astype(np.int64)
    points = np.asarray(m.points, dtype=float)
    if points.shape[1] != 3:
        raise InputError("points must have three coordinates", source=source)
    ft = FACE_TYPE[ct]
    surfaces: dict[str, np.ndarray] = {}
    for name, per_block in (m.cell_sets or {}).items():
        if name.startswith("gmsh:"):
            continue
        faces = [
            m.cells[i].data[idx]
            for i, idx in enumerate(per_block)
            if idx is not None and len(idx) and m.cells[i].type == ft
        ]
        if faces:
            surfaces[name] = np.vstack(faces).astype(np.int64)
    node_sets = {
        name: np.asarray(v, dtype=np.int64).ravel() for name, v in (m.point_sets or {}).items()
    }
    points, cells, surfaces, node_sets = _compact(points, cells, surfaces, node_sets)
    mesh = SolidMesh(
        points=points,
        cell_type=ct,
        cells=cells,
        surfaces=surfaces,
        node_sets=node_sets,
        source=str(source),
    )
    return check_node_order(mesh)


def mesh_from_gmsh(source: str = "gmsh") -> SolidMesh:
    """Build a :class:`SolidMesh` from the current gmsh model (after ``generate(3)``).

    Physical surfaces (dimension 2) become named surface patches, physical points and
    curves become node sets. gmsh must be initialised by the caller.

    Parameters
    ----------
    source : str, optional
        Recorded as the mesh's origin (:attr:`SolidMesh.source`).

    Returns
    -------
    SolidMesh
        The mesh (gmsh's model units, m), node order checked.
    """
    import gmsh

    tags, coords, _ = gmsh.model.mesh.getNodes()
    tag_to_idx = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    tag_to_idx[tags.astype(np.int64)] = np.arange(tags.size)
    points = coords.reshape(-1, 3)
    types, _, node_tags = gmsh.model.mesh.getElements(dim=3)
    blocks = [(int(t), nt) for t, nt in zip(types, node_tags, strict=True)]
    kinds = {_GMSH_TYPES.get(t, f"gmsh type {t}") for t, _ in blocks}
    if len(kinds) != 1 or next(iter(kinds)) not in SUPPORTED_CELLS:
        raise InputError(
            f"gmsh produced volume elements {sorted(kinds)}; one supported type expected"
        )
    ct = kinds.pop()
    nn = reference_element(ct).n_nodes
    cells = np.vstack([tag_to_idx[nt.astype(np.int64)].reshape(-1, nn) for _, nt in blocks])
    if ct in _GMSH_TO_VTK:
        cells = cells[:, _GMSH_TO_VTK[ct]]
    surfaces: dict[str, np.ndarray] = {}
    node_sets: dict[str, np.ndarray] = {}
    for dim, ptag in gmsh.model.getPhysicalGroups():
        name = gmsh.model.getPhysicalName(dim, ptag) or f"physical_{dim}_{ptag}"
        if dim == 2:
            faces = []
            for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, ptag):
                ftypes, _, fnodes = gmsh.model.mesh.getElements(2, int(ent))
                for ft, fn in zip(ftypes, fnodes, strict=True):
                    kind = _GMSH_TYPES.get(int(ft))
                    if kind != FACE_TYPE[ct]:
                        continue
                    f = tag_to_idx[fn.astype(np.int64)].reshape(-1, reference_element(kind).n_nodes)
                    faces.append(f[:, _GMSH_TO_VTK[kind]] if kind in _GMSH_TO_VTK else f)
            if faces:
                surfaces[name] = np.vstack(faces)
        elif dim in (0, 1):
            ntags, _ = gmsh.model.mesh.getNodesForPhysicalGroup(dim, ptag)
            node_sets[name] = tag_to_idx[ntags.astype(np.int64)]
    points, cells, surfaces, node_sets = _compact(points, cells, surfaces, node_sets)
    mesh = SolidMesh(
        points=points,
        cell_type=ct,
        cells=cells,
        surfaces=surfaces,
        node_sets=node_sets,
        source=source,
    )
    return check_node_order(mesh)


def write_mesh(
    mesh: SolidMesh,
    path: str | os.PathLike[str],
    point_data: Mapping[str, np.ndarray] | None = None,
) -> None:
    """Write ``mesh`` (volume cells and named surfaces) with meshio, atomically.

    The format follows the suffix (``.msh``, ``.vtu``, ``.inp``...). Named surfaces are
    written as face cell blocks with cell sets; ``point_data`` arrays (n_nodes, ...) are
    attached to the nodes (VTU only keeps them all).

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    path : str or path-like
        The output file; its suffix picks the format.
    point_data : mapping of str to ndarray, optional
        Arrays of shape (n_nodes, ...) attached to the nodes (mode shapes...).
    """
    import meshio

    from railmodal.io.atomic import atomic_path

    cells = [(mesh.cell_type, mesh.cells)]
    cell_sets = {}
    suffix = Path(path).suffix.lower()
    if suffix not in (".vtu", ".vtk"):
        offset = mesh.n_cells
        for name, faces in mesh.surfaces.items():
            cells.append((mesh.face_type, faces))
            cell_sets[name] = [np.array([], dtype=np.int64)] * (len(cells) - 1) + [
                np.arange(faces.shape[0])
            ]
            offset += faces.shape[0]
        n_blocks = len(cells)
        cell_sets = {
            k: v + [np.array([], dtype=np.int64)] * (n_blocks - len(v))
            for k, v in cell_sets.items()
        }
    out = meshio.Mesh(
        mesh.points, cells, point_data=dict(point_data or {}), cell_sets=cell_sets or None
    )
    file_format = {".msh": "gmsh22"}.get(suffix)
    with atomic_path(path, suffix=suffix) as tmp:
        if file_format:
            out.write(tmp, file_format=file_format)
        else:
            out.write(tmp)


def generate_mesh(order: int = 2, high_order_optimize: int = 2) -> None:
    """Mesh the current gmsh model in 3-D with elements of ``order`` (1 or 2).

    ``high_order_optimize`` is gmsh's ``Mesh.HighOrderOptimize`` (2 = elastic + optimisation),
    which untangles curved quadratic elements on thin walls.

    Parameters
    ----------
    order : {1, 2}, optional
        Element order.
    high_order_optimize : int, optional
        The value of gmsh's ``Mesh.HighOrderOptimize`` (0 none, 2 elastic + optimisation);
        ignored for linear elements.
    """
    import gmsh

    gmsh.option.setNumber("Mesh.ElementOrder", order)
    gmsh.option.setNumber("Mesh.HighOrderOptimize", high_order_optimize if order > 1 else 0)
    gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)
    gmsh.option.setNumber("Mesh.Algorithm3D", 1)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 10)
    gmsh.model.mesh.generate(3)


#: Seconds gmsh may take to mesh the built-in frame in its child process (default).
FRAME_MESH_TIME_LIMIT_S = 600.0

_CHILD = """
import json, os, sys
if sys.platform.startswith("linux") and os.environ.get("RAILMODAL_GMSH_ASLR") != "1":
    # gmsh's high-order optimisation visits elements in an order that depends on memory
    # addresses, so the curved nodes differ (up to 0.25 mm) from run to run under address
    # space layout randomisation: re-run this child once without it (what
    # 'setarch -R' does) so that the same sizes always give the same mesh
    import ctypes
    ADDR_NO_RANDOMIZE = 0x0040000
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        current = libc.personality(0xFFFFFFFF)
        if current != -1 and not current & ADDR_NO_RANDOMIZE:
            if libc.personality(current | ADDR_NO_RANDOMIZE) != -1:
                from railmodal.fem.mesh import _CHILD
                os.environ["RAILMODAL_GMSH_ASLR"] = "1"
                os.execv(sys.executable, [sys.executable, "-c", _CHILD, *sys.argv[1:]])
    except (OSError, AttributeError):
        pass
import gmsh
from railmodal.fem.geometry import FrameParameters, build_frame
from railmodal.fem.mesh import generate_mesh
params, order, out = json.loads(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
gmsh.initialize(interruptible=False)
gmsh.option.setNumber("General.Terminal", 0)
build_frame(FrameParameters(**params))
generate_mesh(order=order)
gmsh.option.setNumber("Mesh.Binary", 1)  # exact coordinates
gmsh.write(out)
gmsh.finalize()
"""


def _describe_sizes(p: FrameParameters) -> str:
    return (
        f"mesh_size_m {p.mesh_size_m:g} m / joint_mesh_size_m {p.joint_mesh_size_m:g} m, "
        f"walls {p.side_beam_wall_m * 1e3:g} / {p.cross_beam_wall_m * 1e3:g} mm"
    )


def frame_mesh(
    params: FrameParameters | None = None,
    order: int = 2,
    write_to: str | os.PathLike[str] | None = None,
    max_elements: int = 1_000_000,
    time_limit_s: float | None = FRAME_MESH_TIME_LIMIT_S,
) -> SolidMesh:
    """Build, mesh and return the parametric bogie frame (:mod:`railmodal.fem.geometry`).

    gmsh meshes in a child process (it writes a ``.msh`` that is then loaded here, which
    does not mesh again): an abort inside gmsh's C++ code (it calls ``abort()`` when
    curving or optimising fails) or a meshing that does not finish within
    ``time_limit_s`` becomes one :class:`InputError` line instead of killing or hanging
    the caller.

    Parameters
    ----------
    params : FrameParameters, optional
        Frame dimensions and mesh sizes (defaults: :class:`FrameParameters`).
    order : int
        Element order: 2 (``tetra10``, default) or 1 (``tetra``).
    write_to : path, optional
        Also write gmsh's own ``.msh`` (with physical groups) there, atomically.
    max_elements : int
        Refuse (before meshing) sizes estimated to give more elements than this.
    time_limit_s : float or None
        Wall-clock limit (s) of the meshing child; None: no limit.

    Returns
    -------
    SolidMesh
        The frame's mesh (m), with the named seat surfaces of
        :data:`railmodal.fem.geometry.SEAT_NAMES`.

    Raises
    ------
    InputError
        The mesh sizes would exceed ``max_elements``, gmsh aborted, or it did not finish
        in time.
    """
    import json
    import subprocess
    import sys
    import tempfile

    import gmsh

    from railmodal.fem.geometry import FrameParameters, check_mesh_size

    p = params or FrameParameters()
    check_mesh_size(p, max_elements)
    from railmodal.io.atomic import atomic_path

    with tempfile.TemporaryDirectory(prefix="railmodal_gmsh_") as tmp:
        out = Path(tmp) / "frame.msh"
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p_ for p_ in sys.path if p_)}
        try:
            proc = subprocess.run(
                [sys.executable, "-c", _CHILD, json.dumps(p.as_dict()), str(order), str(out)],
                capture_output=True,
                text=True,
                timeout=time_limit_s,
                env=env,
            )
        except subprocess.TimeoutExpired:
            raise InputError(
                f"gmsh did not finish meshing the built-in frame within "
                f"{time_limit_s:g} s ({_describe_sizes(p)}); thin walls with "
                "coarse elements can stall it: use smaller mesh sizes or thicker "
                "walls",
                field="frame.mesh_size_m",
            ) from None
        if proc.returncode != 0 or not out.exists():
            how = (
                f"was killed by signal {-proc.returncode}"
                if proc.returncode < 0
                else f"failed (exit code {proc.returncode})"
            )
            last = (proc.stderr.strip().splitlines() or [""])[-1][:160]
            raise InputError(
                f"gmsh {how} while meshing the built-in frame "
                f"({_describe_sizes(p)})"
                + (f": {last}" if last else "")
                + "; try other mesh sizes",
                field="frame.mesh_size_m",
            )
        started = gmsh.isInitialized()
        if not started:
            gmsh.initialize(interruptible=False)
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.open(str(out))  # reads the mesh and its physical groups; no meshing
            if write_to is not None:
                with atomic_path(write_to, suffix=Path(write_to).suffix or ".msh") as tmp_out:
                    gmsh.write(str(tmp_out))
            return mesh_from_gmsh(source="built-in frame")
        finally:
            if not started:
                gmsh.finalize()


def box_mesh(
    lengths_m: Sequence[float],
    divisions: Sequence[int],
    cell_type: str = "hexahedron20",
    origin_m: Sequence[float] = (0.0, 0.0, 0.0),
) -> SolidMesh:
    """Structured mesh of a rectangular block (hexahedron or hexahedron20).

    Parameters
    ----------
    lengths_m : 3 floats
        Edge lengths in x, y, z (m).
    divisions : 3 ints
        Elements along x, y, z.
    cell_type : {"hexahedron", "hexahedron20"}
        Element type.
    origin_m : 3 floats
        Corner with the smallest coordinates (m).

    Returns
    -------
    SolidMesh
        The block's mesh (m), without named surfaces.

    Raises
    ------
    ValueError
        ``cell_type`` is not a hexahedron type.
    """
    if cell_type not in ("hexahedron", "hexahedron20"):
        raise ValueError("box_mesh makes hexahedron or hexahedron20 elements")
    nx, ny, nz = (int(d) for d in divisions)
    step = 2 if cell_type == "hexahedron20" else 1
    gx, gy, gz = step * nx + 1, step * ny + 1, step * nz + 1
    ii, jj, kk = np.meshgrid(np.arange(gx), np.arange(gy), np.arange(gz), indexing="ij")
    lx, ly, lz = lengths_m
    pts = np.stack(
        [ii.ravel() * lx / (gx - 1), jj.ravel() * ly / (gy - 1), kk.ravel() * lz / (gz - 1)], axis=1
    ) + np.asarray(origin_m, dtype=float)
    gid = np.arange(gx * gy * gz).reshape(gx, gy, gz)
    ref = reference_element(cell_type).nodes  # in [-1, 1]
    off = ((ref + 1) / 2 * step).astype(np.int64)  # (nn, 3) offsets in the fine grid
    ex, ey, ez = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    base = np.stack([ex.ravel(), ey.ravel(), ez.ravel()], axis=1) * step
    idx = base[:, None, :] + off[None, :, :]
    cells = gid[idx[..., 0], idx[..., 1], idx[..., 2]]
    points, cells, _, _ = _compact(pts, cells, {}, {})
    return SolidMesh(points=points, cell_type=cell_type, cells=cells, source="box")
