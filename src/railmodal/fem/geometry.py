"""Parametric bogie frame built with gmsh's OpenCASCADE kernel.

The frame is an H: two box-section side beams along x, two tubular cross beams along y,
welded (fused) into one solid. Pads carry the named seat surfaces, plates the mounts:

* ``air_spring_left`` / ``air_spring_right``: top faces of the air-spring pads at x = 0;
* ``primary_spring_fl``, ``_fr``, ``_rl``, ``_rr``: bottom faces of the primary-spring pads
  near the beam ends (f = +x end, l = +y side);
* ``motor_mount_front`` / ``motor_mount_rear``: outer faces of the motor bracket plates on
  the front (+x) and rear cross beam;
* ``gearbox_mount_front`` / ``gearbox_mount_rear``: outer faces of the gearbox link plates.

Axes: x longitudinal (running direction), y lateral (left = +y), z vertical up; origin at
the frame centre, z = 0 at the side-beam mid-height. All lengths in metres.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

__all__ = ["SEAT_NAMES", "FrameParameters", "build_frame", "check_mesh_size", "estimated_elements"]

SEAT_NAMES = (
    "air_spring_left",
    "air_spring_right",
    "primary_spring_fl",
    "primary_spring_fr",
    "primary_spring_rl",
    "primary_spring_rr",
    "motor_mount_front",
    "motor_mount_rear",
    "gearbox_mount_front",
    "gearbox_mount_rear",
)


@dataclass(frozen=True)
class FrameParameters:
    """Dimensions of the parametric H-frame (all in m).

    Attributes
    ----------
    side_beam_length_m, side_beam_width_m, side_beam_height_m, side_beam_wall_m : float
        Outer length (x), width (y), height (z) and wall thickness of each side beam.
    side_beam_spacing_m : float
        Lateral distance between the side-beam centre lines.
    cross_beam_spacing_m : float
        Longitudinal distance between the two cross-beam axes.
    cross_beam_diameter_m, cross_beam_wall_m : float
        Outer diameter and wall thickness of the tubular cross beams.
    air_spring_seat_diameter_m, primary_seat_diameter_m, seat_thickness_m : float
        Pad diameters and thickness of the seats.
    primary_seat_inset_m : float
        Distance of the primary-spring seat centre from the beam end.
    mount_plate_thickness_m, mount_plate_length_m, mount_plate_height_m : float
        Bracket plates (motor and gearbox mounts): thickness (y), reach (x), height (z).
    motor_mount_y_m, gearbox_mount_y_m : float
        Lateral position of the motor bracket pair (front one at +y, rear one at -y) and of
        the gearbox plate (front at -y, rear at +y).
    mesh_size_m, joint_mesh_size_m : float
        Target element size, and the size near the beam joints and seats.
    """

    side_beam_length_m: float = 2.9
    side_beam_width_m: float = 0.22
    side_beam_height_m: float = 0.32
    side_beam_wall_m: float = 0.016
    side_beam_spacing_m: float = 2.0
    cross_beam_spacing_m: float = 0.7
    cross_beam_diameter_m: float = 0.2
    cross_beam_wall_m: float = 0.014
    air_spring_seat_diameter_m: float = 0.2
    primary_seat_diameter_m: float = 0.16
    seat_thickness_m: float = 0.025
    primary_seat_inset_m: float = 0.15
    mount_plate_thickness_m: float = 0.025
    mount_plate_length_m: float = 0.18
    mount_plate_height_m: float = 0.2
    motor_mount_y_m: float = 0.35
    gearbox_mount_y_m: float = 0.45
    mesh_size_m: float = 0.07
    joint_mesh_size_m: float = 0.035

    def as_dict(self) -> dict[str, float]:
        """Return the parameters as a plain dictionary.

        Returns
        -------
        dict of str to float
            Field name → value (m).
        """
        return asdict(self)


#: Elements per (volume / (h² · min(h, wall))) for gmsh's tetrahedra on the frame's walls,
#: and the elements the seats, plates and curved tubes need at any size; fitted to gmsh
#: 4 on the built-in frame: 6 576 / 7 438 / 11 927 / 22 241 / 29 495 tetrahedra at
#: h = 0.3 / 0.2 / 0.11 / 0.07 / 0.11 m (joints 0.3 / 0.12 / 0.055 / 0.035 / 0.02 m).
_ELEMENTS_PER_CELL = 5.0
_FEATURE_ELEMENTS = 5000.0


def estimated_elements(p: FrameParameters) -> float:
    """Rough number of tetrahedra gmsh makes for ``p`` (within about 30 % on the fit).

    The wall volume is split into the joint regions (mesh size ``joint_mesh_size_m``,
    within about one cross-beam diameter of the four joints) and the rest
    (``mesh_size_m``); each part contributes volume / (h² · min(h, wall thickness)) cells,
    an element being no thicker than the wall it fills.

    Parameters
    ----------
    p : FrameParameters
        Frame dimensions and mesh sizes (m).

    Returns
    -------
    float
        Estimated number of tetrahedra.
    """
    import math

    L, W, H, t = (
        p.side_beam_length_m,
        p.side_beam_width_m,
        p.side_beam_height_m,
        p.side_beam_wall_m,
    )
    D, tw = p.cross_beam_diameter_m, p.cross_beam_wall_m
    span = max(p.side_beam_spacing_m - W + t, 0.0)
    v_side = 2 * L * max(2 * (W + H) * t - 4 * t * t, 0.0)
    v_cross = 2 * span * math.pi * max(D * tw - tw * tw, 0.0)
    volume = v_side + v_cross
    v_joint = min(volume, 4 * (math.pi * D * tw * D + 2 * (2 * D) ** 2 * t))
    wall = min(t, tw)

    def cells(v: float, h: float) -> float:
        return v / (h * h * min(h, wall))

    return _FEATURE_ELEMENTS + _ELEMENTS_PER_CELL * (
        cells(volume - v_joint, p.mesh_size_m) + cells(v_joint, p.joint_mesh_size_m)
    )


def check_mesh_size(p: FrameParameters, max_elements: int) -> None:
    """Refuse mesh sizes that would make more than ``max_elements`` elements.

    Parameters
    ----------
    p : FrameParameters
        Frame dimensions and mesh sizes (m).
    max_elements : int
        Largest estimated element count (:func:`estimated_elements`) accepted.

    Raises
    ------
    InputError
        One line naming the sizes, the estimate and the limit.
    """
    from railmodal.errors import InputError

    n = estimated_elements(p)
    if n > max_elements:
        raise InputError(
            f"mesh_size_m {p.mesh_size_m:g} m / joint_mesh_size_m {p.joint_mesh_size_m:g} m "
            f"would make about {n:.2g} elements (limit frame.max_elements = "
            f"{max_elements:.3g}); use larger sizes (the walls are "
            f"{min(p.side_beam_wall_m, p.cross_beam_wall_m) * 1e3:g} mm thick)",
            field="frame.mesh_size_m",
        )


def _face_in_box(gmsh, box, tol=1e-6):
    x0, y0, z0, x1, y1, z1 = box
    return [
        tag
        for dim, tag in gmsh.model.getEntitiesInBoundingBox(
            x0 - tol, y0 - tol, z0 - tol, x1 + tol, y1 + tol, z1 + tol, dim=2
        )
    ]


def build_frame(params: FrameParameters | None = None) -> dict[str, list[int]]:
    """Create the frame in the current gmsh model, with physical groups and size fields.

    gmsh must be initialised; the model is cleared first. The volume physical group is
    ``frame``; each seat of :data:`SEAT_NAMES` is a physical surface.

    Parameters
    ----------
    params : FrameParameters or None, optional
        Frame dimensions and mesh sizes (m); None: the defaults.

    Returns
    -------
    dict of str to list of int
        The gmsh face tags of each named seat.

    Raises
    ------
    RuntimeError
        A seat's faces were not found in the built geometry.
    """
    import gmsh

    p = params or FrameParameters()
    occ = gmsh.model.occ
    gmsh.model.remove()
    gmsh.model.add("bogie_frame")
    L, W, H, t = (
        p.side_beam_length_m,
        p.side_beam_width_m,
        p.side_beam_height_m,
        p.side_beam_wall_m,
    )
    b = p.side_beam_spacing_m / 2
    parts = []
    # side beams: hollow boxes
    for sign in (1, -1):
        yc = sign * b
        outer = occ.addBox(-L / 2, yc - W / 2, -H / 2, L, W, H)
        inner = occ.addBox(-L / 2 + t, yc - W / 2 + t, -H / 2 + t, L - 2 * t, W - 2 * t, H - 2 * t)
        box, _ = occ.cut([(3, outer)], [(3, inner)])
        parts.extend(box)
    # cross beams: tubes reaching half a wall into the inner side walls
    R, tw = p.cross_beam_diameter_m / 2, p.cross_beam_wall_m
    y_start = -(b - W / 2 + t / 2)
    span = 2 * (b - W / 2 + t / 2)
    xs = (p.cross_beam_spacing_m / 2, -p.cross_beam_spacing_m / 2)
    for xc in xs:
        outer = occ.addCylinder(xc, y_start, 0, 0, span, 0, R)
        inner = occ.addCylinder(xc, y_start, 0, 0, span, 0, R - tw)
        tube, _ = occ.cut([(3, outer)], [(3, inner)])
        parts.extend(tube)
    ts = p.seat_thickness_m
    # air-spring pads on top of the side beams at x = 0
    for sign in (1, -1):
        parts.append(
            (
                3,
                occ.addCylinder(
                    0, sign * b, H / 2 - 1e-3, 0, 0, ts + 1e-3, p.air_spring_seat_diameter_m / 2
                ),
            )
        )
    # primary-spring pads under the beam ends
    xp = L / 2 - p.primary_seat_inset_m
    for sx in (1, -1):
        for sy in (1, -1):
            parts.append(
                (
                    3,
                    occ.addCylinder(
                        sx * xp,
                        sy * b,
                        -H / 2 + 1e-3,
                        0,
                        0,
                        -ts - 1e-3,
                        p.primary_seat_diameter_m / 2,
                    ),
                )
            )
    # bracket plates: motor pair and gearbox plate on each cross beam
    tp, lp, hp = p.mount_plate_thickness_m, p.mount_plate_length_m, p.mount_plate_height_m
    plates: dict[str, list[tuple[float, float]]] = {}
    for name, xc, direction, ys in (
        ("motor_mount_front", xs[0], 1, (p.motor_mount_y_m - 0.1, p.motor_mount_y_m + 0.1)),
        ("motor_mount_rear", xs[1], -1, (-p.motor_mount_y_m + 0.1, -p.motor_mount_y_m - 0.1)),
        ("gearbox_mount_front", xs[0], 1, (-p.gearbox_mount_y_m,)),
        ("gearbox_mount_rear", xs[1], -1, (p.gearbox_mount_y_m,)),
    ):
        x_in = xc + direction * (R - tw)
        x_out = xc + direction * (R + lp)
        x0 = min(x_in, x_out)
        plates[name] = []
        for yp in ys:
            parts.append((3, occ.addBox(x0, yp - tp / 2, -hp / 2, abs(x_out - x_in), tp, hp)))
            plates[name].append((x_out, yp))
    fused, _ = occ.fuse(parts[:1], parts[1:])
    occ.synchronize()
    volumes = [tag for dim, tag in fused if dim == 3]
    gmsh.model.addPhysicalGroup(3, volumes, name="frame")

    seats: dict[str, list[int]] = {}
    for sign, name in ((1, "air_spring_left"), (-1, "air_spring_right")):
        r = p.air_spring_seat_diameter_m / 2
        z = H / 2 + ts
        seats[name] = _face_in_box(gmsh, (-r, sign * b - r, z, r, sign * b + r, z))
    for sx, fx in ((1, "f"), (-1, "r")):
        for sy, fy in ((1, "l"), (-1, "r")):
            r = p.primary_seat_diameter_m / 2
            z = -H / 2 - ts
            seats[f"primary_spring_{fx}{fy}"] = _face_in_box(
                gmsh, (sx * xp - r, sy * b - r, z, sx * xp + r, sy * b + r, z)
            )
    for name, faces in plates.items():
        tags = []
        for x_out, yp in faces:
            tags += _face_in_box(gmsh, (x_out, yp - tp / 2, -hp / 2, x_out, yp + tp / 2, hp / 2))
        seats[name] = tags
    for name, tags in seats.items():
        if not tags:
            raise RuntimeError(f"frame geometry: seat {name} not found")
        gmsh.model.addPhysicalGroup(2, tags, name=name)

    # local refinement near the joints (cross-beam ends) and at the seats
    joint_curves = []
    for xc in xs:
        for sign in (1, -1):
            yj = sign * (b - W / 2)
            joint_curves += [
                tag
                for _, tag in gmsh.model.getEntitiesInBoundingBox(
                    xc - R - 1e-3, yj - t, -R - 1e-3, xc + R + 1e-3, yj + t, R + 1e-3, dim=1
                )
            ]
    field = gmsh.model.mesh.field
    dist = field.add("Distance")
    field.setNumbers(dist, "CurvesList", joint_curves)
    field.setNumber(dist, "Sampling", 40)
    thr = field.add("Threshold")
    field.setNumber(thr, "InField", dist)
    field.setNumber(thr, "SizeMin", p.joint_mesh_size_m)
    field.setNumber(thr, "SizeMax", p.mesh_size_m)
    field.setNumber(thr, "DistMin", 0.5 * p.cross_beam_diameter_m)
    field.setNumber(thr, "DistMax", 1.5 * p.cross_beam_diameter_m)
    field.setAsBackgroundMesh(thr)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeMax", p.mesh_size_m)
    return seats
