"""Boundary surface of an FE mesh as triangles, for drawing mode shapes.

Pure geometry on :class:`railmodal.fem.mesh.SolidMesh` (no rendering): the renderers (the
report's surface animations) take the arrays.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["fe_surface"]


def fe_surface(model: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the boundary triangles of an FE mesh on its own (compacted) corner nodes.

    Parameters
    ----------
    model : railmodal.fem.analysis.FEModel
        The FE model (its ``mesh``; ``mesh.points`` in m).

    Returns
    -------
    node_indices : numpy.ndarray
        Mesh node index of every surface node, ``(n_surface,)``.
    coordinates_m : numpy.ndarray
        Their positions ``(n_surface, 3)`` in m.
    triangles : numpy.ndarray
        ``(n_triangles, 3)`` indices into the surface nodes (quadrilateral faces split
        along the 0–2 diagonal; quadratic mid-side nodes left out), corners in the order
        of :func:`railmodal.fem.mesh.boundary_faces`.
    """
    from railmodal.fem.mesh import boundary_faces

    mesh = model.mesh
    faces = boundary_faces(mesh)
    if mesh.face_type.startswith("tri"):
        tri = faces[:, :3]
    else:
        quad = faces[:, :4]
        tri = np.vstack([quad[:, [0, 1, 2]], quad[:, [0, 2, 3]]])
    nodes, local = np.unique(tri, return_inverse=True)
    return nodes, mesh.points[nodes], local.reshape(tri.shape).astype(np.int64)
