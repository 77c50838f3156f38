"""Accelerometer layouts on the vehicle and the rigid-body fit that turns their vertical
accelerations into the bounce, pitch and roll of each body.

A sensor sits on one rigid body at ``(x, y)`` about the body's centre of gravity (m; x
forward towards axle 1, y left) and measures the vertical acceleration of that point times
its ``direction`` (+1 when its sensitive axis points up, ``+z``; −1 when mounted upside
down, ``-z``). With the model's convention (:mod:`railmodal.vehicle.model`) the point moves
by ``w = z - x·θ + y·φ``, so a body with sensors ``i = 1…n`` gives the linear system::

    a_i = d_i (z̈ - x_i θ̈ + y_i φ̈),      A_b = [d_i, -d_i x_i, d_i y_i]  (n × 3)

solved in the least-squares sense, ``[z̈, θ̈, φ̈] = A_b⁺ a``. It needs at least three
sensors on the body that are not on one line. The conditioning is reported as the
2-norm condition number of ``A_b`` with its columns scaled to unit length (m and rad
weigh alike), and the fit residual per sensor.

The paper's layout (drop-test paper, Figure 2): five cross-sections of the carbody
underframe with an accelerometer at each of the two vertices, plus sensors on the bogie
frames and the equipment. The number and position of the bogie and equipment sensors are
not given there; the default puts one over each axle box of each bogie frame and one at
each mount of the equipment (four per body, so that one faulty sensor can be detected).

Layout files (YAML/TOML)::

    description: "test car 12, drop test 2025-05"
    sensors:
      - {name: C1L, body: carbody, x_m: 6.3, y_m: 1.4}
      - {name: C1R, body: carbody, x_m: 6.3, y_m: -1.4, direction: "-z"}
      - {name: B1a, body: front_bogie, x_m: 1.1, y_m: 1.0}
      ...

``name`` is the channel name in the recording. Unknown keys are rejected.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from railmodal.errors import InputError
from railmodal.vehicle.model import BODIES, MOTIONS, VehicleModel

BodyName = Literal["carbody", "front_bogie", "rear_bogie", "equipment"]

MOTION_TYPES = tuple(
    f"{body} {motion}" for body in ("carbody", "bogie", "equipment") for motion in MOTIONS
)
"""The nine motion types of the paper's Table 3, in table order."""


@dataclass(frozen=True)
class SensorPoint:
    """A vertical accelerometer on a body.

    Attributes
    ----------
    name : str
        Channel name.
    body : str
        ``"carbody"``, ``"front_bogie"``, ``"rear_bogie"`` or ``"equipment"``.
    x_m, y_m : float
        Position about the body's centre of gravity, m (x forward, y left).
    direction : float
        +1 when the sensitive axis points up (``+z``), −1 when it points down (``-z``).
    """

    name: str
    body: str
    x_m: float
    y_m: float
    direction: float = 1.0


class SensorSpec(BaseModel):
    """One sensor of a layout file."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(min_length=1, description="channel name in the recording")
    body: BodyName = Field(description="body the sensor is fixed to")
    x_m: float = Field(
        allow_inf_nan=False, description="longitudinal position about the body's CoG, + forward (m)"
    )
    y_m: float = Field(
        allow_inf_nan=False, description="lateral position about the body's CoG, + left (m)"
    )
    direction: Literal["+z", "-z"] = Field("+z", description="sensitive axis, up or down")


class SensorLayoutFile(BaseModel):
    """Schema of a sensor layout file."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    description: str = Field("", description="free text")
    sensors: list[SensorSpec] = Field(min_length=1, description="the accelerometers")


def load_sensor_layout(path: str | os.PathLike[str]) -> list[SensorPoint]:
    """Read a sensor layout file (YAML/TOML, schema in the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        The layout file.

    Returns
    -------
    list of SensorPoint
        The sensors in file order (positions in m about their body's centre of gravity).

    Raises
    ------
    InputError
        Missing file, bad syntax, an unknown key, a bad body name, duplicate names.
    """
    from railmodal.io.config import load_config_file, validate_model

    layout = validate_model(SensorLayoutFile, load_config_file(path), source=path)
    names = [s.name for s in layout.sensors]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise InputError(
            f"duplicate sensor names {duplicates}", source=os.fspath(path), field="sensors"
        )
    return [
        SensorPoint(s.name, s.body, s.x_m, s.y_m, 1.0 if s.direction == "+z" else -1.0)
        for s in layout.sensors
    ]


def sensor_layout_yaml(sensors: list[SensorPoint], description: str = "") -> str:
    """Write a layout file (YAML text) for ``sensors``; :func:`load_sensor_layout` reads it.

    Parameters
    ----------
    sensors : list of SensorPoint
        The sensors (positions in m).
    description : str
        Free text for the file's ``description`` field.

    Returns
    -------
    str
        The YAML text.
    """
    import json

    lines = [
        "# railmodal sensor layout: positions about each body's CoG (m), x forward,",
        "# y left; direction +z = sensitive axis up.",
        f"description: {json.dumps(description)}",
        "sensors:",
    ]
    for s in sensors:
        lines.append(
            f"  - {{name: {json.dumps(s.name)}, body: {s.body}, x_m: {s.x_m!r}, "
            f'y_m: {s.y_m!r}, direction: "{"+z" if s.direction > 0 else "-z"}"}}'
        )
    return "\n".join(lines) + "\n"


def default_sensors(model: VehicleModel, carbody_half_width_m: float = 1.4) -> list[SensorPoint]:
    """Return the paper's carbody layout plus four sensors per bogie frame and equipment.

    Carbody: five cross-sections (at the bogie centres, halfway to the centre and at the
    centre) × two vertices at ``y = ±carbody_half_width_m`` (``C1L`` … ``C5R``). Bogie
    frames: over each axle box at ``(±l_w, ±d_p)`` (``B1a``–``B1d``, ``B2a``–``B2d``).
    Equipment: at its four mounts (``E1``–``E4``).

    Parameters
    ----------
    model : VehicleModel
        The vehicle (its geometry in m).
    carbody_half_width_m : float
        Half the lateral distance of the two sensors of a carbody cross-section (m).

    Returns
    -------
    list of SensorPoint
        Upward-measuring sensors, carbody first.
    """
    p = model.parameters
    lb = p.geometry.bogie_semi_distance_m
    sensors = []
    for section, x in enumerate((lb, lb / 2, 0.0, -lb / 2, -lb), start=1):
        for side, y in (("L", carbody_half_width_m), ("R", -carbody_half_width_m)):
            sensors.append(SensorPoint(f"C{section}{side}", "carbody", x, y))
    lw, dp = p.geometry.semi_wheelbase_m, p.geometry.primary_lateral_semi_span_m
    corners = (("a", 1, 1), ("b", 1, -1), ("c", -1, 1), ("d", -1, -1))
    for number, body in ((1, "front_bogie"), (2, "rear_bogie")):
        for letter, sx, sy in corners:
            sensors.append(SensorPoint(f"B{number}{letter}", body, sx * lw, sy * dp))
    if p.equipment is not None:
        e = p.equipment
        for k, (_, sx, sy) in enumerate(corners, start=1):
            sensors.append(
                SensorPoint(
                    f"E{k}", "equipment", sx * e.mount_semi_length_m, sy * e.mount_semi_width_m
                )
            )
    return sensors


def sensor_matrix(model: VehicleModel, sensors: list[SensorPoint]) -> np.ndarray:
    """Return the map from the model DOFs to the sensor outputs (direction included).

    Parameters
    ----------
    model : VehicleModel
        The vehicle.
    sensors : list of SensorPoint
        The sensors.

    Returns
    -------
    numpy.ndarray
        ``(n_sensors, n_dof)``: sensor output in m is ``matrix @ q`` (q in m and rad).
    """
    try:
        return np.vstack([s.direction * model.point_row(s.body, s.x_m, s.y_m) for s in sensors])
    except ValueError as exc:
        raise InputError(str(exc), field="sensors") from None


@dataclass(frozen=True, eq=False)
class RigidBodyFit:
    """Least-squares map from sensor outputs to body motions.

    Attributes
    ----------
    sensors : tuple of SensorPoint
        The sensors fitted (positions in m).
    motion_names : tuple of str
        ``"<body>.<motion>"`` of every fitted motion, bodies in model order (a body with
        fewer than three non-collinear sensors is left out).
    operator : numpy.ndarray
        ``(n_motions, n_sensors)``: motions = operator @ sensor outputs (m/s² → m/s² and
        rad/s²).
    condition_number : dict of str to float
        Per fitted body: condition number of its column-scaled sensor matrix.
    sensor_counts : dict of str to int
        Sensors per body.
    missing_bodies : tuple of str
        Bodies without enough sensors for a fit, with the reason.
    """

    sensors: tuple[SensorPoint, ...]
    motion_names: tuple[str, ...]
    operator: np.ndarray
    condition_number: dict[str, float]
    sensor_counts: dict[str, int]
    missing_bodies: tuple[str, ...]

    def motions(self, sensor_data: np.ndarray) -> np.ndarray:
        """Return the body motions fitted to sensor outputs.

        Parameters
        ----------
        sensor_data : numpy.ndarray
            Sensor outputs ``(n_sensors, T)`` (m, m/s or m/s²).

        Returns
        -------
        numpy.ndarray
            Motions ``(n_motions, T)``: bounce in the sensors' unit, pitch and roll in
            that unit per m (rad, rad/s or rad/s²).
        """
        return self.operator @ np.asarray(sensor_data, dtype=float)

    def residuals(self, sensor_data: np.ndarray) -> np.ndarray:
        """Return the sensor outputs minus their rigid-body reconstruction.

        Parameters
        ----------
        sensor_data : numpy.ndarray
            Sensor outputs ``(n_sensors, T)`` (m, m/s or m/s²).

        Returns
        -------
        numpy.ndarray
            Residuals ``(n_sensors, T)``, same unit.
        """
        data = np.asarray(sensor_data, dtype=float)
        return data - self.reconstruction @ self.operator @ data

    @property
    def reconstruction(self) -> np.ndarray:
        """Map from the fitted motions to the sensor outputs, ``(n_sensors, n_motions)``.

        Zero rows for sensors on bodies without a fit.
        """
        out = np.zeros((len(self.sensors), len(self.motion_names)))
        for i, s in enumerate(self.sensors):
            if f"{s.body}.bounce" in self.motion_names:
                base = self.motion_names.index(f"{s.body}.bounce")
                out[i, base : base + 3] = s.direction * np.array([1.0, -s.x_m, s.y_m])
        return out

    @property
    def lever_arms_m(self) -> dict[str, tuple[float, float]]:
        """Per body, the largest |x| and |y| of its sensors (m)."""
        out: dict[str, tuple[float, float]] = {}
        for s in self.sensors:
            lx, ly = out.get(s.body, (0.0, 0.0))
            out[s.body] = (max(lx, abs(s.x_m)), max(ly, abs(s.y_m)))
        return out

    def to_dict(self) -> dict:
        """Return a JSON-ready summary of the fit's conditioning.

        Returns
        -------
        dict
            Motion names, condition number per body, sensor counts, bodies not fitted.
        """
        return {
            "motions": list(self.motion_names),
            "condition_number": self.condition_number,
            "sensor_counts": self.sensor_counts,
            "bodies_not_fitted": list(self.missing_bodies),
        }


def rigid_body_fit(
    sensors: list[SensorPoint], bodies: tuple[str, ...] = BODIES, max_condition: float = 1e6
) -> RigidBodyFit:
    """The least-squares rigid-body fit of each body with enough sensors.

    Parameters
    ----------
    sensors : list of SensorPoint
        The sensor layout (positions in m).
    bodies : tuple of str
        Bodies present in the model, in DOF order.
    max_condition : float
        Bodies whose scaled sensor matrix is worse conditioned than this (collinear
        sensors) are not fitted.

    Returns
    -------
    RigidBodyFit
        The least-squares operator, its conditioning per body and the bodies not fitted.
    """
    names: list[str] = []
    blocks: list[np.ndarray] = []
    conditions: dict[str, float] = {}
    counts: dict[str, int] = {}
    missing: list[str] = []
    for body in bodies:
        index = [i for i, s in enumerate(sensors) if s.body == body]
        counts[body] = len(index)
        if len(index) < 3:
            missing.append(f"{body}: {len(index)} sensor(s), a fit needs 3 not on one line")
            continue
        a = np.array(
            [
                [s.direction, -s.direction * s.x_m, s.direction * s.y_m]
                for s in (sensors[i] for i in index)
            ]
        )
        scale = np.linalg.norm(a, axis=0)
        scale = np.where(scale > 0, scale, 1.0)  # a zero column (all y = 0): rank-deficient
        singular = np.linalg.svd(a / scale, compute_uv=False)
        cond = float(singular[0] / singular[-1]) if singular[-1] > 0 else np.inf
        if not np.isfinite(cond) or cond > max_condition:
            missing.append(f"{body}: sensors on one line (condition number {cond:.3g})")
            continue
        conditions[body] = cond
        block = np.zeros((3, len(sensors)))
        block[:, index] = np.linalg.pinv(a)
        blocks.append(block)
        names += [f"{body}.{motion}" for motion in MOTIONS]
    operator = np.vstack(blocks) if blocks else np.zeros((0, len(sensors)))
    return RigidBodyFit(
        sensors=tuple(sensors),
        motion_names=tuple(names),
        operator=operator,
        condition_number=conditions,
        sensor_counts=counts,
        missing_bodies=tuple(missing),
    )


def motion_accelerations(
    fit: RigidBodyFit, sensor_data: np.ndarray, model: VehicleModel
) -> dict[str, np.ndarray]:
    """Motion accelerations of each body for the per-motion identification.

    Carbody and bogie frames: their absolute bounce (m/s²), pitch and roll (rad/s²).
    Equipment: its motion **relative to the carbody** (the deflection of its mounts,
    rigid-body transfer of the carbody motion to the equipment's centre of gravity),
    because its absolute motion is dominated by the carbody it hangs from. Without a
    carbody fit the equipment's absolute motion is used.

    Parameters
    ----------
    fit : RigidBodyFit
        Rigid-body fit of the sensor layout.
    sensor_data : numpy.ndarray
        Sensor outputs ``(n_sensors, T)``, m/s².
    model : VehicleModel
        For the equipment's position under the carbody.

    Returns
    -------
    dict of str to numpy.ndarray
        ``"<body>.<motion>"`` → ``(T,)``.
    """
    motions = fit.motions(sensor_data)
    out = {name: motions[i] for i, name in enumerate(fit.motion_names)}
    e = model.parameters.equipment
    if e is not None and "equipment.bounce" in out and "carbody.bounce" in out:
        z, theta, phi = (out[f"carbody.{m}"] for m in MOTIONS)
        out["equipment.bounce"] = out["equipment.bounce"] - (
            z - e.position_x_m * theta + e.position_y_m * phi
        )
        out["equipment.pitch"] = out["equipment.pitch"] - theta
        out["equipment.roll"] = out["equipment.roll"] - phi
    return out
