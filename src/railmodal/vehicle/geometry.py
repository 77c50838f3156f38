"""Drawing geometry of the vertical vehicle model: a wireframe and its node motion.

The model of :mod:`railmodal.vehicle.model` is vertical-only and has no heights; this module
gives it a 3-D wireframe for pictures (report animations) and maps a mode shape onto the
wireframe's nodes. No rendering here: renderers take the arrays.

Conventions (those of :mod:`railmodal.vehicle.model`):

- axes: x forward (towards axle 1), y left, z up; coordinates in m from the carbody centre;
- DOF order: ``carbody.{bounce, pitch, roll}``, ``front_bogie.*``, ``rear_bogie.*`` and,
  with equipment, ``equipment.*`` (``VehicleModel.dof_names``); bounce in m (+ up), pitch
  and roll in rad (right-hand rule about +y and +x);
- a body-fixed point at ``(x, y)`` about its body's centre of gravity moves vertically by
  ``w = z − x·θ + y·φ`` (positive pitch lowers the front, positive roll raises the left
  side), :meth:`VehicleModel.point_row`.

The heights ``*_Z_M`` below are drawing heights above the rail only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "BOGIE_Z_M",
    "EQUIPMENT_BOTTOM_M",
    "EQUIPMENT_TOP_M",
    "FLOOR_Z_M",
    "ROOF_Z_M",
    "VehicleWireframe",
    "vehicle_node_displacements",
    "vehicle_wireframe_geometry",
]

BOGIE_Z_M = 0.7
"""Drawing height of the bogie frames above the rail (m)."""
FLOOR_Z_M = 1.3
"""Drawing height of the carbody floor (m)."""
ROOF_Z_M = 3.7
"""Drawing height of the carbody roof (m)."""
EQUIPMENT_TOP_M = 1.15
"""Drawing height of the top of the equipment box (m)."""
EQUIPMENT_BOTTOM_M = 0.85
"""Drawing height of the bottom of the equipment box (m)."""


@dataclass(frozen=True, eq=False)
class VehicleWireframe:
    """Nodes and lines of the vehicle drawing, and the body point behind every node.

    Parameters
    ----------
    node_names : tuple of str
        Node names, e.g. ``"carbody floor 1"``.
    coordinates_m : numpy.ndarray
        ``(n_nodes, 3)`` positions in m: x forward from the carbody centre, y left, z up
        (drawing heights).
    lines : tuple of (int, int)
        Node index pairs joined by a line.
    points : tuple of (str, float, float)
        For every node its body and the point ``(x, y)`` about that body's centre of
        gravity in m, for :meth:`railmodal.vehicle.model.VehicleModel.point_row`.
    """

    node_names: tuple[str, ...]
    coordinates_m: np.ndarray
    lines: tuple[tuple[int, int], ...]
    points: tuple[tuple[str, float, float], ...]


def vehicle_wireframe_geometry(model: Any) -> VehicleWireframe:
    """Return the wireframe of the vehicle model and the body-fixed point behind every node.

    Carbody: a box (floor and roof corners) of half-length ``l_b + l_w + 1.5 m`` and
    half-width ``d_s + 0.4 m``; bogie frames: the rectangle ``(±l_w, ±d_p)`` about each
    bogie centre with the cross beam between the air-spring seats ``(0, ±d_s)``; the air
    springs as lines from those seats to the carbody floor at ``(±l_b, ±d_s)``; the
    equipment box (mount rectangle ``(±a, ±b)`` enlarged by 0.2 m) at its position.

    Parameters
    ----------
    model : railmodal.vehicle.model.VehicleModel
        The vehicle model (``parameters`` and ``bodies``).

    Returns
    -------
    VehicleWireframe
        Node names and coordinates (m), the lines joining them, and the body and
        body-fixed point (m) behind every node.
    """
    p = model.parameters
    g = p.geometry
    lb, lw = g.bogie_semi_distance_m, g.semi_wheelbase_m
    dp, ds = g.primary_lateral_semi_span_m, g.secondary_lateral_semi_span_m
    half_length, half_width = lb + lw + 1.5, ds + 0.4
    names: list[str] = []
    xyz: list[tuple[float, float, float]] = []
    points: list[tuple[str, float, float]] = []
    lines: list[tuple[int, int]] = []

    def node(
        name: str, body: str, x: float, y: float, z: float, x0: float = 0.0, y0: float = 0.0
    ) -> int:
        names.append(name)
        xyz.append((x, y, z))
        points.append((body, x - x0, y - y0))
        return len(names) - 1

    def ring(indices: list[int]) -> None:
        lines.extend(zip(indices, indices[1:] + indices[:1], strict=True))

    corners = [(1, 1), (1, -1), (-1, -1), (-1, 1)]
    floor = [
        node(f"carbody floor {i + 1}", "carbody", sx * half_length, sy * half_width, FLOOR_Z_M)
        for i, (sx, sy) in enumerate(corners)
    ]
    roof = [
        node(f"carbody roof {i + 1}", "carbody", sx * half_length, sy * half_width, ROOF_Z_M)
        for i, (sx, sy) in enumerate(corners)
    ]
    ring(floor)
    ring(roof)
    lines.extend(zip(floor, roof, strict=True))
    for body, xc in (("front_bogie", lb), ("rear_bogie", -lb)):
        frame = [
            node(f"{body} corner {i + 1}", body, xc + sx * lw, sy * dp, BOGIE_Z_M, xc)
            for i, (sx, sy) in enumerate(corners)
        ]
        ring(frame)
        seats = [
            node(f"{body} air spring {side}", body, xc, sy * ds, BOGIE_Z_M, xc)
            for side, sy in (("left", 1.0), ("right", -1.0))
        ]
        lines.append((seats[0], seats[1]))
        for seat, (side, sy) in zip(seats, (("left", 1.0), ("right", -1.0)), strict=True):
            top = node(f"carbody over {body} {side}", "carbody", xc, sy * ds, FLOOR_Z_M)
            lines.append((seat, top))
    if p.equipment is not None and "equipment" in model.bodies:
        e = p.equipment
        ex, ey = e.position_x_m, e.position_y_m
        a, b = e.mount_semi_length_m + 0.2, e.mount_semi_width_m + 0.2
        low = [
            node(
                f"equipment bottom {i + 1}",
                "equipment",
                ex + sx * a,
                ey + sy * b,
                EQUIPMENT_BOTTOM_M,
                ex,
                ey,
            )
            for i, (sx, sy) in enumerate(corners)
        ]
        high = [
            node(
                f"equipment top {i + 1}",
                "equipment",
                ex + sx * a,
                ey + sy * b,
                EQUIPMENT_TOP_M,
                ex,
                ey,
            )
            for i, (sx, sy) in enumerate(corners)
        ]
        ring(low)
        ring(high)
        lines.extend(zip(low, high, strict=True))
    return VehicleWireframe(tuple(names), np.array(xyz), tuple(lines), tuple(points))


def vehicle_node_displacements(
    model: Any, points: Sequence[tuple[str, float, float]], shape: ArrayLike
) -> np.ndarray:
    """Return the vertical displacement ``w = z − x·θ + y·φ`` of every node for one shape.

    Parameters
    ----------
    model : VehicleModel
        The model (:meth:`point_row` maps the DOF vector to a point's vertical motion).
    points : sequence of (str, float, float)
        Body and body-fixed point (m) of each node (:attr:`VehicleWireframe.points`).
    shape : array_like of complex
        Mode shape over the model's DOFs (m, rad), in ``dof_names`` order.

    Returns
    -------
    numpy.ndarray
        Complex ``(n_nodes, 3)`` in m; x and y are 0 (the model is vertical-only).
    """
    q = np.asarray(shape, dtype=complex).reshape(-1)
    rows = np.array([model.point_row(body, x, y) for body, x, y in points])
    out = np.zeros((len(points), 3), dtype=complex)
    out[:, 2] = rows @ q
    return out
