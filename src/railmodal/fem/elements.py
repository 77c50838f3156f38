"""Reference elements of the solid mesh: node orderings, shape functions and quadrature.

Every element type is stored in **VTK/meshio node order**, which is also the order of
Abaqus/CalculiX (``C3D4``, ``C3D10``, ``C3D8``, ``C3D20``):

* ``tetra``: vertices 0-3.
* ``tetra10``: vertices 0-3, then the mid-edge nodes of (0,1), (1,2), (2,0), (0,3), (1,3),
  (2,3). Gmsh swaps the last two (its node 8 is on edge (2,3), node 9 on (1,3)).
* ``hexahedron``: bottom face 0-3, top face 4-7 (counter-clockwise seen from +ζ).
* ``hexahedron20``: corners 0-7, then mid-edge nodes of (0,1), (1,2), (2,3), (3,0),
  (4,5), (5,6), (6,7), (7,4), (0,4), (1,5), (2,6), (3,7). Nastran ``CHEXA`` and gmsh use
  other orders; :mod:`railmodal.fem.mesh` converts them.

Shape functions are built from a monomial basis and the reference node coordinates
(inverting the Vandermonde matrix), so value and gradient come from one definition.
Reference coordinates: the unit tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1) and the cube
[-1, 1]³; faces: the unit triangle and the square [-1, 1]².
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

__all__ = [
    "FACE_TYPE",
    "ReferenceElement",
    "face_local_nodes",
    "gauss_hex",
    "gauss_quad",
    "gauss_tet",
    "gauss_tri",
    "reference_element",
]

_TET_VERTS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
_TET_EDGES = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
_HEX_VERTS = np.array(
    [
        [-1, -1, -1],
        [1, -1, -1],
        [1, 1, -1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, 1],
        [-1, 1, 1],
    ],
    dtype=float,
)
#: The 12 edges of a hexahedron as corner-node pairs (0-based); the mid-side nodes of the
#: ``hexahedron20`` reference element follow in this order.
HEX_EDGES = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 0),
    (4, 5),
    (5, 6),
    (6, 7),
    (7, 4),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
]
_TRI_VERTS = np.array([[0, 0], [1, 0], [0, 1]], dtype=float)
_TRI_EDGES = [(0, 1), (1, 2), (2, 0)]
_QUAD_VERTS = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
_QUAD_EDGES = [(0, 1), (1, 2), (2, 3), (3, 0)]

#: Face type of each volume type.
FACE_TYPE = {
    "tetra": "triangle",
    "tetra10": "triangle6",
    "hexahedron": "quad",
    "hexahedron20": "quad8",
}

# Faces as local node lists: vertices first (cyclic), then mid-edge nodes in the same cycle.
_FACES = {
    "tetra": [[0, 1, 2], [0, 1, 3], [1, 2, 3], [0, 2, 3]],
    "tetra10": [[0, 1, 2, 4, 5, 6], [0, 1, 3, 4, 8, 7], [1, 2, 3, 5, 9, 8], [0, 2, 3, 6, 9, 7]],
    "hexahedron": [
        [0, 1, 2, 3],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ],
    "hexahedron20": [
        [0, 1, 2, 3, 8, 9, 10, 11],
        [4, 5, 6, 7, 12, 13, 14, 15],
        [0, 1, 5, 4, 8, 17, 12, 16],
        [1, 2, 6, 5, 9, 18, 13, 17],
        [2, 3, 7, 6, 10, 19, 14, 18],
        [3, 0, 4, 7, 11, 16, 15, 19],
    ],
}


def face_local_nodes(cell_type: str) -> np.ndarray:
    """Return the local node indices of the faces of a volume element.

    Parameters
    ----------
    cell_type : {"tetra", "tetra10", "hexahedron", "hexahedron20"}
        The volume element type (meshio name).

    Returns
    -------
    ndarray of int, shape (n_faces, n_face_nodes)
        Per face: vertices first (cyclic), then the mid-edge nodes in the same cycle.
    """
    return np.array(_FACES[cell_type], dtype=np.int64)


def _with_midpoints(verts: np.ndarray, edges: list[tuple[int, int]]) -> np.ndarray:
    mids = np.array([(verts[a] + verts[b]) / 2 for a, b in edges])
    return np.vstack([verts, mids])


def _monomials(kind: str) -> list[tuple[int, ...]]:
    if kind == "tetra":
        return [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
    if kind == "tetra10":
        return [
            (0, 0, 0),
            (1, 0, 0),
            (0, 1, 0),
            (0, 0, 1),
            (2, 0, 0),
            (0, 2, 0),
            (0, 0, 2),
            (1, 1, 0),
            (0, 1, 1),
            (1, 0, 1),
        ]
    if kind == "hexahedron":
        return [(i, j, k) for i in (0, 1) for j in (0, 1) for k in (0, 1)]
    if kind == "hexahedron20":
        full = [(i, j, k) for i in range(3) for j in range(3) for k in range(3)]
        # 20-node serendipity space: no monomial with more than one squared variable
        return [m for m in full if sum(e == 2 for e in m) <= 1]
    if kind == "triangle":
        return [(0, 0), (1, 0), (0, 1)]
    if kind == "triangle6":
        return [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]
    if kind == "quad":
        return [(0, 0), (1, 0), (0, 1), (1, 1)]
    if kind == "quad8":
        return [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (2, 1), (1, 2)]
    raise KeyError(kind)


def _ref_nodes(kind: str) -> np.ndarray:
    return {
        "tetra": _TET_VERTS,
        "tetra10": _with_midpoints(_TET_VERTS, _TET_EDGES),
        "hexahedron": _HEX_VERTS,
        "hexahedron20": _with_midpoints(_HEX_VERTS, HEX_EDGES),
        "triangle": _TRI_VERTS,
        "triangle6": _with_midpoints(_TRI_VERTS, _TRI_EDGES),
        "quad": _QUAD_VERTS,
        "quad8": _with_midpoints(_QUAD_VERTS, _QUAD_EDGES),
    }[kind]


def _eval_monomials(exps: list[tuple[int, ...]], x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values (n_pts, n_mono) and gradients (n_pts, n_mono, dim) of monomials at ``x``."""
    x = np.atleast_2d(x)
    e = np.array(exps, dtype=float)  # (n_mono, dim)
    dim = e.shape[1]
    vals = np.prod(x[:, None, :] ** e[None, :, :], axis=2)
    grads = np.zeros((x.shape[0], len(exps), dim))
    for d in range(dim):
        ed = e.copy()
        coef = ed[:, d].copy()
        ed[:, d] = np.maximum(ed[:, d] - 1, 0)
        grads[:, :, d] = coef[None, :] * np.prod(x[:, None, :] ** ed[None, :, :], axis=2)
    return vals, grads


@dataclass(frozen=True)
class ReferenceElement:
    """Shape functions of one element type on its reference domain.

    Attributes
    ----------
    kind : str
        meshio cell type name (``tetra10``, ``hexahedron20``, ``triangle6``...).
    nodes : ndarray, shape (n_nodes, dim)
        Reference coordinates of the nodes, in the module's node order (dimensionless).
    coefficients : ndarray, shape (n_mono, n_nodes)
        Monomial coefficients of each shape function.
    """

    kind: str
    nodes: np.ndarray
    coefficients: np.ndarray

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return self.nodes.shape[0]

    def values(self, x: np.ndarray) -> np.ndarray:
        """Return the shape-function values at reference points.

        Parameters
        ----------
        x : ndarray, shape (n_pts, dim)
            Reference coordinates (dimensionless).

        Returns
        -------
        ndarray, shape (n_pts, n_nodes)
            Value of each shape function (-), in the module's node order.
        """
        v, _ = _eval_monomials(_monomials(self.kind), x)
        return v @ self.coefficients

    def gradients(self, x: np.ndarray) -> np.ndarray:
        """Return the shape-function gradients with respect to the reference coordinates.

        Parameters
        ----------
        x : ndarray, shape (n_pts, dim)
            Reference coordinates (dimensionless).

        Returns
        -------
        ndarray, shape (n_pts, n_nodes, dim)
            ∂N/∂ξ of each shape function (-).
        """
        _, g = _eval_monomials(_monomials(self.kind), x)
        return np.einsum("pmd,mn->pnd", g, self.coefficients)


@cache
def reference_element(kind: str) -> ReferenceElement:
    """Return the :class:`ReferenceElement` of a meshio cell type (cached).

    Parameters
    ----------
    kind : str
        meshio cell type (``tetra``, ``tetra10``, ``hexahedron``, ``hexahedron20``,
        ``triangle``, ``triangle6``, ``quad``, ``quad8``).

    Returns
    -------
    ReferenceElement
        Its nodes and shape functions.

    Raises
    ------
    KeyError
        Unknown ``kind``.
    """
    nodes = _ref_nodes(kind)
    exps = _monomials(kind)
    vander, _ = _eval_monomials(exps, nodes)
    if vander.shape[0] != vander.shape[1]:
        raise ValueError(f"{kind}: {len(exps)} monomials for {nodes.shape[0]} nodes")
    coeff = np.linalg.inv(vander)  # columns: coefficients of each shape function
    return ReferenceElement(kind=kind, nodes=nodes, coefficients=coeff)


def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(n)


def gauss_hex(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the n×n×n Gauss rule on the cube [-1, 1]³.

    Parameters
    ----------
    n : int
        Points per direction (exact for degree 2n - 1 in each variable).

    Returns
    -------
    points : ndarray, shape (n³, 3)
        Reference coordinates.
    weights : ndarray, shape (n³,)
        Weights, summing to 8 (the volume).
    """
    x, w = _gauss_legendre(n)
    pts = np.array([[a, b, c] for a in x for b in x for c in x])
    wts = np.array([wa * wb * wc for wa in w for wb in w for wc in w])
    return pts, wts


def gauss_quad(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the n×n Gauss rule on the square [-1, 1]².

    Parameters
    ----------
    n : int
        Points per direction (exact for degree 2n - 1 in each variable).

    Returns
    -------
    points : ndarray, shape (n², 2)
        Reference coordinates.
    weights : ndarray, shape (n²,)
        Weights, summing to 4 (the area).
    """
    x, w = _gauss_legendre(n)
    pts = np.array([[a, b] for a in x for b in x])
    wts = np.array([wa * wb for wa in w for wb in w])
    return pts, wts


def gauss_tet(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature on the unit tetrahedron exact for polynomials of ``degree``.

    Degree ≤ 1: centroid; degree 2: the classical symmetric 4-point rule (the one CalculiX
    uses for ``C3D10``); higher: a collapsed (Duffy) Gauss product rule with
    ``(degree + 3) // 2 + 1`` points per direction.

    Parameters
    ----------
    degree : int
        Polynomial degree integrated exactly.

    Returns
    -------
    points : ndarray, shape (n_q, 3)
        Reference coordinates.
    weights : ndarray, shape (n_q,)
        Weights, summing to 1/6 (the volume).
    """
    if degree <= 1:
        return np.array([[0.25, 0.25, 0.25]]), np.array([1.0 / 6.0])
    if degree == 2:
        a, b = 0.5854101966249685, 0.1381966011250105
        pts = np.array([[b, b, b], [a, b, b], [b, a, b], [b, b, a]])
        return pts, np.full(4, 1.0 / 24.0)
    n = (degree + 3) // 2 + 1
    x, w = _gauss_legendre(n)
    t = (x + 1) / 2
    wt = w / 2
    pts_list, wts_list = [], []
    for i, u in enumerate(t):
        for j, v in enumerate(t):
            for k, s in enumerate(t):
                # map the unit cube to the tetrahedron (Duffy): z = s, y = v(1-s), x = u(1-v)(1-s)
                z = s
                y = v * (1 - s)
                xx = u * (1 - v) * (1 - s)
                pts_list.append([xx, y, z])
                wts_list.append(wt[i] * wt[j] * wt[k] * (1 - v) * (1 - s) ** 2)
    return np.array(pts_list), np.array(wts_list)


def gauss_tri(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Return a quadrature rule on the unit triangle.

    Degree ≤ 1: the centroid; higher: a collapsed (Duffy) Gauss product rule.

    Parameters
    ----------
    degree : int
        Polynomial degree integrated exactly.

    Returns
    -------
    points : ndarray, shape (n_q, 2)
        Reference coordinates.
    weights : ndarray, shape (n_q,)
        Weights, summing to 1/2 (the area).
    """
    if degree <= 1:
        return np.array([[1 / 3, 1 / 3]]), np.array([0.5])
    n = (degree + 2) // 2 + 1
    x, w = _gauss_legendre(n)
    t = (x + 1) / 2
    wt = w / 2
    pts, wts = [], []
    for i, u in enumerate(t):
        for j, v in enumerate(t):
            pts.append([u * (1 - v), v])
            wts.append(wt[i] * wt[j] * (1 - v))
    return np.array(pts), np.array(wts)
