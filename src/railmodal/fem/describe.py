"""Describing FE modes: effective modal masses, pattern labels, sensor shapes, VTU fields.

Conventions: axes x longitudinal, y lateral (left = +y), z vertical (the frame of
:mod:`railmodal.fem.geometry`; imported meshes should follow it for the labels to mean
what they say). Mode shapes are mass-normalised (φᵀ M φ = 1, units kg^-1/2).

Effective modal mass of mode j in direction d: ``m_eff = (φ_jᵀ M r_d)²`` with r_d the
unit rigid-body motion (translations x, y, z in kg; rotations about the axes through the
structure's mass centre in kg·m²). Summed over all modes they give the total mass and the
mass moments of inertia.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from railmodal.fem.mesh import SolidMesh

__all__ = [
    "PATTERNS",
    "Sensor",
    "effective_masses",
    "label_modes",
    "pattern_scores",
    "rigid_body_vectors",
    "sensor_shapes",
    "short_label",
    "vtu_point_data",
]


@dataclass(frozen=True)
class Sensor:
    """A measurement point.

    Attributes
    ----------
    name : str
        Sensor name (e.g. ``S01``); coordinates are ``"S01.z"``.
    position_m : 3-tuple
        Location (m); the nearest mesh node is used.
    directions : tuple of str
        Measured directions among ``x``, ``y``, ``z`` (positive along the global axis).
    """

    name: str
    position_m: tuple[float, float, float]
    directions: tuple[str, ...] = ("x", "y", "z")


def rigid_body_vectors(
    points: np.ndarray, centre: np.ndarray, body_positions: Sequence[Sequence[float]] = ()
) -> np.ndarray:
    """Return the six unit rigid-body motions of the nodes (and bodies).

    Columns: translations x, y, z (1 m); rotations about x, y, z (1 rad, right-handed)
    through ``centre``.

    Parameters
    ----------
    points : ndarray, shape (n_nodes, 3)
        Node coordinates (m); DOFs are node-major x, y, z.
    centre : ndarray, shape (3,)
        Centre of the rotations (m).
    body_positions : sequence of 3-sequences, optional
        Rigid bodies (m) whose six DOFs ``[u, θ]`` follow the node DOFs (the extended DOF
        vector of :class:`railmodal.fem.analysis.FEModel`); each adds six rows,
        ``u = t + θ × (p - centre)``, ``θ``.

    Returns
    -------
    ndarray, shape (3 n_nodes + 6 n_bodies, 6)
        The rigid-body vectors (m per m, m per rad; rad per rad for the body rotations).
    """
    n = points.shape[0]
    r = points - centre
    rb = np.zeros((n, 3, 6))
    rb[:, 0, 0] = rb[:, 1, 1] = rb[:, 2, 2] = 1.0
    # θ × r
    rb[:, 1, 3], rb[:, 2, 3] = -r[:, 2], r[:, 1]
    rb[:, 0, 4], rb[:, 2, 4] = r[:, 2], -r[:, 0]
    rb[:, 0, 5], rb[:, 1, 5] = -r[:, 1], r[:, 0]
    out = rb.reshape(3 * n, 6)
    if len(body_positions):
        bodies = np.asarray(body_positions, dtype=float).reshape(-1, 3)
        extra = np.zeros((bodies.shape[0], 2, 3, 6))
        extra[:, 0] = rigid_body_vectors(bodies, centre).reshape(-1, 3, 6)
        extra[:, 1, :, 3:] = np.eye(3)
        out = np.vstack([out, extra.reshape(-1, 6)])
    return out


def mass_centre(
    points: np.ndarray, mass: sp.spmatrix, body_positions: Sequence[Sequence[float]] = ()
) -> np.ndarray:
    """Return the centre of mass of a system.

    Parameters
    ----------
    points : ndarray, shape (n_nodes, 3)
        Node coordinates (m).
    mass : sparse matrix
        Mass matrix (kg; kg·m² on body rotations) on the node DOFs and the bodies' DOFs.
    body_positions : sequence of 3-sequences, optional
        Rigid-body positions (m), as in :func:`rigid_body_vectors`.

    Returns
    -------
    ndarray, shape (3,)
        Centre of mass (m).
    """
    rb = rigid_body_vectors(points, np.zeros(3), body_positions)
    mt = rb.T @ (mass @ rb)
    # rigid translation t carries momentum M t; its moment about the origin gives m·c
    total = np.trace(mt[:3, :3]) / 3
    # mt[3:, :3] = m [c]×  (θ · (c × t) m): read c off the skew part
    skew = mt[3:, :3] / total
    return np.array([skew[1, 2], skew[2, 0], skew[0, 1]]) * -1.0


def effective_masses(
    points: np.ndarray,
    mass: sp.spmatrix,
    vectors: np.ndarray,
    body_positions: Sequence[Sequence[float]] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """Return the effective modal masses and the totals they add up to.

    Translations in kg, rotations in kg·m² about the axes through the mass centre.

    Parameters
    ----------
    points : ndarray, shape (n_nodes, 3)
        Node coordinates (m).
    mass : sparse matrix
        Mass matrix (kg, kg·m²) on the node DOFs and the bodies' DOFs.
    vectors : ndarray, shape (n_dof, n_modes)
        Mass-normalised mode shapes (kg^-1/2).
    body_positions : sequence of 3-sequences, optional
        Rigid-body positions (m), as in :func:`rigid_body_vectors`.

    Returns
    -------
    effective : ndarray, shape (n_modes, 6)
        Effective masses x, y, z (kg), rx, ry, rz (kg·m²) per mode.
    totals : ndarray, shape (6,)
        Total mass (kg) and moments of inertia (kg·m²).
    """
    centre = mass_centre(points, mass, body_positions)
    rb = rigid_body_vectors(points, centre, body_positions)
    mr = mass @ rb
    gamma = vectors.T @ mr  # (n_modes, 6)
    totals = np.einsum("ij,ij->j", rb, mr)
    return gamma**2, totals


#: A deformation pattern: (x, y, z normalised to [-1, 1]) -> displacements (u, v, w).
Pattern = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


# Pattern library: name -> function (x, y, z normalised to [-1, 1]) -> (u, v, w)
def _side(y: np.ndarray) -> np.ndarray:
    return np.sign(y)


PATTERNS: Mapping[str, Pattern] = {
    "frame torsion": lambda x, y, z: (0 * x, 0 * x, x * y),
    "vertical bending, side beams in phase": lambda x, y, z: (0 * x, 0 * x, x**2),
    "vertical bending, side beams in anti-phase": lambda x, y, z: (0 * x, 0 * x, x**2 * _side(y)),
    "lateral bending, side beams in phase": lambda x, y, z: (0 * x, x**2, 0 * x),
    "lateral bending, side beams in anti-phase": lambda x, y, z: (0 * x, x**2 * _side(y), 0 * x),
    "racking (horizontal shear)": lambda x, y, z: (y, x, 0 * x),
    "cross-beam vertical bending": lambda x, y, z: (0 * x, 0 * x, y**2),
    "cross-beam longitudinal bending": lambda x, y, z: (y**2, 0 * x, 0 * x),
    "side-beam 2nd vertical bending": lambda x, y, z: (0 * x, 0 * x, x**3),
    "side-beam 2nd vertical bending, anti-phase": lambda x, y, z: (0 * x, 0 * x, x**3 * _side(y)),
    "side-beam 2nd lateral bending": lambda x, y, z: (0 * x, x**3, 0 * x),
    "side-beam 2nd lateral bending, anti-phase": lambda x, y, z: (0 * x, x**3 * _side(y), 0 * x),
    "side-beam longitudinal, anti-phase (racking of the ends)": lambda x, y, z: (
        _side(y) * 1.0,
        0 * x,
        0 * x,
    ),
    "frame torsion, 2nd order": lambda x, y, z: (0 * x, 0 * x, x**3 * y),
}


#: Short forms of the pattern labels for narrow tables.
SHORT_LABELS: Mapping[str, str] = {
    "frame torsion": "torsion",
    "vertical bending, side beams in phase": "SB vert. bend.",
    "vertical bending, side beams in anti-phase": "SB vert. bend. anti",
    "lateral bending, side beams in phase": "SB lat. bend.",
    "lateral bending, side beams in anti-phase": "SB lat. bend. anti",
    "racking (horizontal shear)": "racking",
    "cross-beam vertical bending": "CB vert. bend.",
    "cross-beam longitudinal bending": "CB long. bend.",
    "side-beam 2nd vertical bending": "SB 2nd vert.",
    "side-beam 2nd vertical bending, anti-phase": "SB 2nd vert. anti",
    "side-beam 2nd lateral bending": "SB 2nd lat.",
    "side-beam 2nd lateral bending, anti-phase": "SB 2nd lat. anti",
    "side-beam longitudinal, anti-phase (racking of the ends)": "SB long. anti",
    "frame torsion, 2nd order": "torsion 2nd",
}


def short_label(label: str) -> str:
    """Return the compact form of a mode label.

    Parameters
    ----------
    label : str
        A label of :func:`label_modes` or of a mass on its mount.

    Returns
    -------
    str
        The short form (``SB`` = side beams, ``CB`` = cross beams), or ``label`` itself.
    """
    if label.startswith("local / higher order"):
        return "local/higher"
    if " on its mount" in label:
        return label.split(" on its mount")[0] + " on mount"
    if label.startswith("masses on their mounts"):
        return "masses on mounts"
    return SHORT_LABELS.get(label, label)


def pattern_scores(
    points: np.ndarray,
    mass: sp.spmatrix,
    vectors: np.ndarray,
    patterns: Mapping[str, Pattern] | None = None,
) -> tuple[list[str], np.ndarray]:
    """Mass-weighted MAC of each mode with each deformation pattern.

    Patterns are evaluated on the structure's nodes (coordinates normalised by the bounding
    box half-extents, origin at the box centre), their rigid-body part is removed, then
    ``MAC = (pᵀ M φ)² / ((pᵀ M p)(φᵀ M φ))``.

    Parameters
    ----------
    points : ndarray, shape (n_nodes, 3)
        Node coordinates (m); x longitudinal, y lateral, z vertical.
    mass : sparse matrix, shape (3 n_nodes, 3 n_nodes)
        Mass matrix (kg), DOFs node-major x, y, z.
    vectors : ndarray, shape (3 n_nodes, n_modes)
        Mode shapes.
    patterns : mapping of str to callable, optional
        Name → pattern (default :data:`PATTERNS`).

    Returns
    -------
    names : list of str
        The pattern names.
    scores : ndarray, shape (n_modes, n_patterns)
        MAC (0–1) of each mode with each pattern.
    """
    patterns = patterns or PATTERNS
    lo, hi = points.min(axis=0), points.max(axis=0)
    c, h = (lo + hi) / 2, np.maximum((hi - lo) / 2, 1e-12)
    xn = (points - c) / h
    names = list(patterns)
    pm = np.zeros((points.shape[0] * 3, len(names)))
    for j, name in enumerate(names):
        u, v, w = patterns[name](xn[:, 0], xn[:, 1], xn[:, 2])
        pm[:, j] = np.stack([u, v, w], axis=1).ravel()
    rb = rigid_body_vectors(points, mass_centre(points, mass))
    mrb = mass @ rb
    coef = np.linalg.solve(rb.T @ mrb, mrb.T @ pm)
    pm = pm - rb @ coef
    mp = mass @ pm
    num = (vectors.T @ mp) ** 2
    den = np.outer(np.einsum("ij,ij->j", vectors, mass @ vectors), np.einsum("ij,ij->j", pm, mp))
    return names, num / np.maximum(den, 1e-300)


def label_modes(
    points: np.ndarray, mass: sp.spmatrix, vectors: np.ndarray, threshold: float = 0.3
) -> list[str]:
    """Return a deformation-pattern label per mode.

    Parameters
    ----------
    points : ndarray, shape (n_nodes, 3)
        Node coordinates (m).
    mass : sparse matrix, shape (3 n_nodes, 3 n_nodes)
        Mass matrix (kg).
    vectors : ndarray, shape (3 n_nodes, n_modes)
        Mode shapes.
    threshold : float, optional
        Smallest pattern MAC (0–1) that names a mode.

    Returns
    -------
    list of str
        The best-matching pattern, or ``"local / higher order"`` (with the closest
        pattern and its MAC) when no pattern scores ``threshold`` or more.
    """
    names, scores = pattern_scores(points, mass, vectors)
    labels = []
    for row in scores:
        best = int(np.argmax(row))
        if row[best] >= threshold:
            labels.append(names[best])
        else:
            labels.append(f"local / higher order (closest: {names[best]}, {row[best]:.2f})")
    return labels


def sensor_nodes(mesh: SolidMesh, sensors: Sequence[Sensor]) -> tuple[np.ndarray, np.ndarray]:
    """Return the nearest node of each sensor and its distance.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    sensors : sequence of Sensor
        The sensor points.

    Returns
    -------
    nodes : ndarray of int, shape (n_sensors,)
        Nearest node index per sensor.
    distance_m : ndarray, shape (n_sensors,)
        Its distance (m).
    """
    from scipy.spatial import cKDTree

    tree = cKDTree(mesh.points)
    pos = np.array([s.position_m for s in sensors], dtype=float).reshape(-1, 3)
    dist, nodes = tree.query(pos)
    return np.asarray(nodes, dtype=np.int64), np.asarray(dist, dtype=float)


def sensor_shapes(
    mesh: SolidMesh, sensors: Sequence[Sensor], vectors: np.ndarray
) -> tuple[tuple[str, ...], np.ndarray]:
    """Return the mode shapes at the sensors, sampled at the nearest node of each.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (m).
    sensors : sequence of Sensor
        The sensor points and directions.
    vectors : ndarray, shape (3 n_nodes, n_modes)
        Mode shapes, DOFs node-major x, y, z.

    Returns
    -------
    names : tuple of str
        Coordinate names, ``"S01.z"`` (positive along the global axis).
    shapes : ndarray, shape (n_coordinates, n_modes)
        The shapes' values there.
    """
    nodes, _ = sensor_nodes(mesh, sensors)
    names, rows = [], []
    axis = {"x": 0, "y": 1, "z": 2}
    for s, node in zip(sensors, nodes, strict=True):
        for d in s.directions:
            names.append(f"{s.name}.{d}")
            rows.append(3 * node + axis[d])
    return tuple(names), vectors[np.array(rows, dtype=np.int64)] if rows else np.zeros(
        (0, vectors.shape[1])
    )


def vtu_point_data(vectors: np.ndarray, frequencies_hz: Sequence[float]) -> dict[str, np.ndarray]:
    """Return the mode shapes as VTU point-data arrays for ParaView.

    Parameters
    ----------
    vectors : ndarray, shape (3 n_nodes, n_modes)
        Mode shapes, DOFs node-major x, y, z.
    frequencies_hz : sequence of float
        Their frequencies (Hz), for the array names.

    Returns
    -------
    dict of str to ndarray
        ``mode_01_36.92Hz`` → displacements, shape (n_nodes, 3).
    """
    out = {}
    for j, f in enumerate(frequencies_hz):
        out[f"mode_{j + 1:02d}_{f:.2f}Hz"] = vectors[:, j].reshape(-1, 3)
    return out
