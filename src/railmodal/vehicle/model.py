"""The 3-D vertical vehicle system model: mass, damping and stiffness matrices.

Degrees of freedom (12 with equipment, 9 without), in this order::

    0 carbody.bounce       z_c  (m, + up)
    1 carbody.pitch        θ_c  (rad, + about +y)
    2 carbody.roll         φ_c  (rad, + about +x)
    3 front_bogie.bounce   z_b1        6 rear_bogie.bounce  z_b2
    4 front_bogie.pitch    θ_b1        7 rear_bogie.pitch   θ_b2
    5 front_bogie.roll     φ_b1        8 rear_bogie.roll    φ_b2
    9 equipment.bounce     z_e        10 equipment.pitch    θ_e     11 equipment.roll  φ_e

Axes: x forward (towards axle 1), y left, z up. Small rotations about the body's centre
of gravity move a body-fixed point at ``(x, y)`` vertically by::

    w = z - x·θ + y·φ

so **positive pitch lowers the front (nose down)** and **positive roll raises the left
side** (right-hand rule about +y and +x). Coordinates are measured from the body's
centre of gravity.

Wheels (8 prescribed vertical displacement inputs ``u``, m, + up), in this order::

    0 axle1.left  1 axle1.right  2 axle2.left  3 axle2.right
    4 axle3.left  5 axle3.right  6 axle4.left  7 axle4.right

Axle 1 leads (``x = l_b + l_w``), axle 2 at ``l_b - l_w`` (both front bogie), axle 3 at
``-l_b + l_w`` and axle 4 at ``-l_b - l_w`` (rear bogie). Each axle box carries one
primary spring/damper between the bogie frame at ``(±l_w, ±d_p)`` and the wheel input.
The air springs join the carbody at ``(±l_b, ±d_s)`` and the bogie frame centre line at
``(0, ±d_s)``; the equipment mounts join the carbody at the mount positions and the
equipment at ``(±a, ±b)`` about its centre of gravity.

Equation of motion about the undeformed reference (springs unloaded at ``q = u = 0``)::

    M q̈ + C q̇ + K q = K_u u + C_u u̇ + f_g,      f_g = -g · (masses on bounce DOFs)

and the static equilibrium under gravity with the wheels at ``u`` is
``q_st = K⁻¹ (f_g + K_u u)`` (``z`` negative: the springs compress).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railmodal.vehicle.params import VehicleParameters

BODIES = ("carbody", "front_bogie", "rear_bogie", "equipment")
"""Body names in DOF order."""

MOTIONS = ("bounce", "pitch", "roll")
"""Motion names in DOF order within a body."""

WHEELS = tuple(f"axle{axle}.{side}" for axle in (1, 2, 3, 4) for side in ("left", "right"))
"""Wheel input names in input order."""


@dataclass(frozen=True)
class Connection:
    """A vertical spring–damper joining two body points, or a body point and a wheel.

    Attributes
    ----------
    name : str
        E.g. ``"primary.axle1.left"``.
    row : numpy.ndarray
        ``b`` with ``b @ q`` the relative vertical displacement (upper minus lower
        point, m) for zero wheel input.
    wheel : int or None
        Wheel input index for primary suspension elements (the lower end), else None.
    stiffness_n_per_m, damping_n_s_per_m : float
        Spring stiffness (N/m) and viscous damping (N·s/m).
    """

    name: str
    row: np.ndarray
    wheel: int | None
    stiffness_n_per_m: float
    damping_n_s_per_m: float


@dataclass(frozen=True, eq=False)
class VehicleModel:
    """Matrices of the vehicle system model (see the module docstring for conventions).

    Attributes
    ----------
    parameters : VehicleParameters
        The parameters the model was built from.
    dof_names : tuple of str
        ``"<body>.<motion>"`` per DOF.
    mass, damping, stiffness : numpy.ndarray
        ``M`` (kg, kg·m²), ``C`` (N·s/m, N·m·s/rad), ``K`` (N/m, N·m/rad); n × n,
        symmetric.
    wheel_stiffness, wheel_damping : numpy.ndarray
        ``K_u`` (n × 8, N/m) and ``C_u`` (n × 8, N·s/m): generalized forces from the wheel
        displacements and velocities.
    gravity_force : numpy.ndarray
        ``f_g`` (n,), N: weight on the bounce DOFs (negative, z up).
    connections : tuple of Connection
        Every suspension element, for forces and deflections.
    """

    parameters: VehicleParameters
    dof_names: tuple[str, ...]
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    wheel_stiffness: np.ndarray
    wheel_damping: np.ndarray
    gravity_force: np.ndarray
    connections: tuple[Connection, ...]

    @property
    def n_dof(self) -> int:
        """Number of DOFs (12, or 9 without equipment)."""
        return len(self.dof_names)

    @property
    def bodies(self) -> tuple[str, ...]:
        """Body names present in the model, in DOF order."""
        return tuple(dict.fromkeys(name.split(".")[0] for name in self.dof_names))

    def dof_index(self, name: str) -> int:
        """Return the index of a DOF by name.

        Parameters
        ----------
        name : str
            DOF name, e.g. ``"front_bogie.pitch"`` (see :attr:`dof_names`).

        Returns
        -------
        int
            Its index in ``q``.
        """
        return self.dof_names.index(name)

    def point_row(self, body: str, x_m: float, y_m: float) -> np.ndarray:
        """Return the row mapping ``q`` to the vertical displacement of a body-fixed point.

        Parameters
        ----------
        body : str
            One of :attr:`bodies`.
        x_m, y_m : float
            Point position about the body's centre of gravity (m; x forward, y left).

        Returns
        -------
        numpy.ndarray
            ``(n_dof,)``: the point's displacement in m is ``row @ q`` (q in m and rad).

        Raises
        ------
        ValueError
            An unknown body.
        """
        if body not in self.bodies:
            raise ValueError(f"unknown body {body!r}; expected one of {self.bodies}")
        row = np.zeros(self.n_dof)
        base = self.dof_index(f"{body}.bounce")
        row[base : base + 3] = (1.0, -x_m, y_m)
        return row

    def wheel_positions_m(self) -> np.ndarray:
        """Return the wheel positions in the carbody frame.

        Returns
        -------
        numpy.ndarray
            ``(8, 2)`` wheel (x, y) positions in m, in :data:`WHEELS` order.
        """
        g = self.parameters.geometry
        out = []
        for axle_x in axle_positions_m(self.parameters):
            for side in (1.0, -1.0):
                out.append((axle_x, side * g.primary_lateral_semi_span_m))
        return np.array(out)

    def static_equilibrium(self, wheel_displacement_m: np.ndarray | None = None) -> np.ndarray:
        """Return the static displacement ``q_st`` under gravity with the wheels at ``u``.

        Parameters
        ----------
        wheel_displacement_m : numpy.ndarray, optional
            Wheel heights (8,), m, + up; zero by default.

        Returns
        -------
        numpy.ndarray
            ``q_st`` ``(n_dof,)`` in m and rad.
        """
        rhs = self.gravity_force.copy()
        if wheel_displacement_m is not None:
            rhs = rhs + self.wheel_stiffness @ np.asarray(wheel_displacement_m, dtype=float)
        return np.linalg.solve(self.stiffness, rhs)

    def connection_forces_n(
        self, displacement: np.ndarray, wheel_displacement_m: np.ndarray | None = None
    ) -> dict[str, float]:
        """Return the spring force of every element at a static state.

        Parameters
        ----------
        displacement : numpy.ndarray
            ``q`` ``(n_dof,)`` in m and rad.
        wheel_displacement_m : numpy.ndarray, optional
            Wheel heights (8,), m, + up; zero by default.

        Returns
        -------
        dict of str to float
            Element name → spring force in N, + compression.
        """
        u = np.zeros(8) if wheel_displacement_m is None else np.asarray(wheel_displacement_m)
        forces = {}
        for element in self.connections:
            deflection = element.row @ displacement
            if element.wheel is not None:
                deflection -= u[element.wheel]
            forces[element.name] = -element.stiffness_n_per_m * float(deflection)
        return forces


def axle_positions_m(parameters: VehicleParameters) -> tuple[float, float, float, float]:
    """Return the longitudinal positions of axles 1–4 in the carbody frame.

    Parameters
    ----------
    parameters : VehicleParameters
        The vehicle's geometry.

    Returns
    -------
    tuple of float
        Positions x of axles 1–4 in m, + forward.
    """
    g = parameters.geometry
    lb, lw = g.bogie_semi_distance_m, g.semi_wheelbase_m
    return (lb + lw, lb - lw, -lb + lw, -lb - lw)


def build_vehicle_model(parameters: VehicleParameters) -> VehicleModel:
    """Assemble ``M``, ``C``, ``K`` and the wheel input matrices.

    Parameters
    ----------
    parameters : VehicleParameters
        Validated parameter set.

    Returns
    -------
    VehicleModel
        Matrices in SI units (kg, N·s/m, N/m; kg·m² and N·m/rad for rotations), DOFs in
        the order of :attr:`VehicleModel.dof_names`.
    """
    bodies = [b for b in BODIES if b != "equipment" or parameters.equipment is not None]
    dof_names = tuple(f"{body}.{motion}" for body in bodies for motion in MOTIONS)
    n = len(dof_names)
    index = {name: i for i, name in enumerate(dof_names)}

    def row(body: str, x: float, y: float) -> np.ndarray:
        out = np.zeros(n)
        base = index[f"{body}.bounce"]
        out[base : base + 3] = (1.0, -x, y)
        return out

    body_data = {
        "carbody": parameters.carbody,
        "front_bogie": parameters.bogie,
        "rear_bogie": parameters.bogie,
    }
    if parameters.equipment is not None:
        body_data["equipment"] = parameters.equipment
    mass = np.zeros((n, n))
    gravity = np.zeros(n)
    for body, data in body_data.items():
        base = index[f"{body}.bounce"]
        mass[base, base] = data.mass_kg
        mass[base + 1, base + 1] = data.pitch_inertia_kg_m2
        mass[base + 2, base + 2] = data.roll_inertia_kg_m2
        gravity[base] = -data.mass_kg * parameters.gravity_m_s2

    g, s = parameters.geometry, parameters.suspension
    lb, lw = g.bogie_semi_distance_m, g.semi_wheelbase_m
    dp, ds = g.primary_lateral_semi_span_m, g.secondary_lateral_semi_span_m
    connections: list[Connection] = []
    sides = (("left", 1.0), ("right", -1.0))

    # Primary suspension: bogie frame at (±l_w, ±d_p) over each wheel.
    wheel = 0
    for axle, (bogie, x_local) in enumerate(
        (("front_bogie", lw), ("front_bogie", -lw), ("rear_bogie", lw), ("rear_bogie", -lw)),
        start=1,
    ):
        for side, sign in sides:
            connections.append(
                Connection(
                    f"primary.axle{axle}.{side}",
                    row(bogie, x_local, sign * dp),
                    wheel,
                    s.primary_stiffness_n_per_m,
                    s.primary_damping_n_s_per_m,
                )
            )
            wheel += 1

    # Secondary suspension: carbody at (±l_b, ±d_s) over the bogie frame at (0, ±d_s).
    for bogie, x_car in (("front_bogie", lb), ("rear_bogie", -lb)):
        for side, sign in sides:
            connections.append(
                Connection(
                    f"secondary.{bogie}.{side}",
                    row("carbody", x_car, sign * ds) - row(bogie, 0.0, sign * ds),
                    None,
                    s.secondary_stiffness_n_per_m,
                    s.secondary_damping_n_s_per_m,
                )
            )

    # Equipment mounts: equipment at (±a, ±b) under the carbody at (x_e ± a, y_e ± b).
    e = parameters.equipment
    if e is not None:
        for end, ex in (("front", e.mount_semi_length_m), ("rear", -e.mount_semi_length_m)):
            for side, sign in sides:
                ey = sign * e.mount_semi_width_m
                connections.append(
                    Connection(
                        f"mount.{end}.{side}",
                        row("equipment", ex, ey)
                        - row("carbody", e.position_x_m + ex, e.position_y_m + ey),
                        None,
                        e.mount_stiffness_n_per_m,
                        e.mount_damping_n_s_per_m,
                    )
                )

    stiffness = np.zeros((n, n))
    damping = np.zeros((n, n))
    wheel_stiffness = np.zeros((n, 8))
    wheel_damping = np.zeros((n, 8))
    for element in connections:
        b = element.row
        stiffness += element.stiffness_n_per_m * np.outer(b, b)
        damping += element.damping_n_s_per_m * np.outer(b, b)
        if element.wheel is not None:
            # Deflection b·q - u: the wheel displacement enters as +k·b·u on the right.
            wheel_stiffness[:, element.wheel] += element.stiffness_n_per_m * b
            wheel_damping[:, element.wheel] += element.damping_n_s_per_m * b

    return VehicleModel(
        parameters=parameters,
        dof_names=dof_names,
        mass=mass,
        damping=damping,
        stiffness=stiffness,
        wheel_stiffness=wheel_stiffness,
        wheel_damping=wheel_damping,
        gravity_force=gravity,
        connections=tuple(connections),
    )
