"""Validated parameters of the 12-DOF vehicle system model.

Every field carries its SI unit in its name. Unknown keys are rejected; physically
impossible values (non-positive mass or inertia, negative stiffness or damping) are
rejected with a message naming the field (see :func:`railmodal.io.config.validate_model`).

Geometry and sign conventions (used throughout :mod:`railmodal.vehicle`):

* x forward (towards axle 1, the leading axle), y to the left, z up; right-handed.
* Bogie 1 ("front") is centred at ``x = +bogie_semi_distance_m`` under the carbody,
  bogie 2 ("rear") at ``x = -bogie_semi_distance_m``. Axles 1, 2 belong to the front
  bogie (axle 1 at ``x = +l_b + l_w``), axles 3, 4 to the rear bogie.
* Lateral positions: left = ``+y``, right = ``-y``.
* The equipment box's centre of gravity sits at ``(position_x_m, position_y_m)`` in the
  carbody frame; its mounts at ``(±mount_semi_length_m, ±mount_semi_width_m)`` about it.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from railmodal import bounds

PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    _no_bools = bounds.reject_bools()


class RigidBody(_Strict):
    """Mass and inertias of a rigid body about its centre of gravity."""

    mass_kg: bounds.Mass = Field(description="mass (kg)")
    roll_inertia_kg_m2: bounds.Inertia = Field(description="roll inertia about x (kg·m²)")
    pitch_inertia_kg_m2: bounds.Inertia = Field(description="pitch inertia about y (kg·m²)")


class Carbody(RigidBody):
    """The carbody (car body shell with its fixed mass, without the equipment box)."""


class BogieFrame(RigidBody):
    """One bogie frame (both bogies are identical); wheelsets are not model DOFs."""


class Equipment(RigidBody):
    """Under-chassis equipment box, elastically mounted under the carbody floor."""

    position_x_m: bounds.Position = Field(
        0.0, description="longitudinal position of its CoG from the carbody centre, + forward (m)"
    )
    position_y_m: bounds.Position = Field(
        0.0, description="lateral position of its CoG from the carbody centre line, + left (m)"
    )
    mount_semi_length_m: bounds.Length = Field(
        description="half the longitudinal distance between its mounts (m); four mounts"
    )
    mount_semi_width_m: bounds.Length = Field(
        description="half the lateral distance between its mounts (m)"
    )
    mount_stiffness_n_per_m: bounds.Stiffness = Field(
        description="vertical stiffness of each of the four mounts (N/m)"
    )
    mount_damping_n_s_per_m: bounds.Damping = Field(
        description="vertical viscous damping of each mount (N·s/m)"
    )


class Suspension(_Strict):
    """Vertical suspension: primary per axle box, secondary (air spring) per spring."""

    primary_stiffness_n_per_m: bounds.Stiffness = Field(
        description="primary vertical stiffness per axle box (N/m); 8 axle boxes"
    )
    primary_damping_n_s_per_m: bounds.Damping = Field(
        description="primary vertical damping per axle box (N·s/m)"
    )
    secondary_stiffness_n_per_m: bounds.Stiffness = Field(
        description="secondary (air spring) vertical stiffness per spring (N/m); 2 per bogie"
    )
    secondary_damping_n_s_per_m: bounds.Damping = Field(
        description="secondary vertical damping per air spring (N·s/m)"
    )


class Geometry(_Strict):
    """Longitudinal and lateral positions of the suspension elements."""

    bogie_semi_distance_m: bounds.Length = Field(
        description="half the distance between the bogie centres (m)"
    )
    semi_wheelbase_m: bounds.Length = Field(description="half the bogie wheelbase (m)")
    primary_lateral_semi_span_m: bounds.Length = Field(
        description="half the lateral distance between the primary springs of an axle (m)"
    )
    secondary_lateral_semi_span_m: bounds.Length = Field(
        description="half the lateral distance between the two air springs of a bogie (m)"
    )


class VehicleParameters(_Strict):
    """All parameters of the vehicle system model.

    ``equipment`` may be ``null``/omitted for a vehicle without an under-chassis box,
    which gives a 9-DOF model (carbody and two bogie frames). The scalar fields are
    described by their ``Field(description=...)``, with units.

    Attributes
    ----------
    carbody : Carbody
        Carbody mass (kg) and inertias (kg·m²).
    bogie : BogieFrame
        Mass (kg) and inertias (kg·m²) of one bogie frame (both are identical).
    equipment : Equipment or None
        Under-chassis equipment box, its position (m) and mounts (N/m, N·s/m).
    suspension : Suspension
        Primary and secondary vertical stiffness (N/m) and damping (N·s/m).
    geometry : Geometry
        Positions of the suspension elements (m).
    """

    name: str = Field("vehicle", description="name of the vehicle or parameter set")
    description: str = Field("", description="free text: sources of the values")
    assumptions: tuple[str, ...] = Field(
        (), description="values that are assumed rather than published, and why"
    )
    gravity_m_s2: bounds.Gravity = Field(9.81, description="gravitational acceleration (m/s²)")
    carbody: Carbody
    bogie: BogieFrame
    equipment: Equipment | None = None
    suspension: Suspension
    geometry: Geometry


def parameter_template(data: dict, model: type[BaseModel] = VehicleParameters) -> str:
    """Write a commented YAML parameter file: ``data``'s values, fields described.

    Parameters
    ----------
    data : dict
        Values to fill in (e.g. a preset's dictionary).
    model : pydantic model class
        Schema whose field descriptions become the comments.

    Returns
    -------
    str
        The YAML text, one comment line above each described field.
    """
    import json

    lines = [
        "# railmodal vehicle parameter file (YAML). SI units: m, kg, s, N, rad.",
        "# Validate and use it with: railmodal vehicle modes --vehicle THIS_FILE.yaml",
        "# Axes: x forward (axle 1 leads), y left, z up. Unknown keys are rejected.",
        "# 'extends: <preset>' takes every value not given here from a shipped preset.",
    ]

    def emit(schema: type[BaseModel], values: dict, indent: int) -> None:
        pad = "  " * indent
        for name, info in schema.model_fields.items():
            if name not in values:
                continue
            value = values[name]
            annotation = info.annotation
            sub = _submodel(annotation)
            if info.description:
                lines.append(f"{pad}# {info.description}")
            if sub is not None and isinstance(value, dict):
                lines.append(f"{pad}{name}:")
                emit(sub, value, indent + 1)
            elif isinstance(value, list | tuple):
                lines.append(f"{pad}{name}:")
                for item in value:
                    lines.append(f"{pad}  - {json.dumps(item, ensure_ascii=False)}")
            else:
                lines.append(f"{pad}{name}: {json.dumps(value, ensure_ascii=False)}")

    emit(model, data, 0)
    return "\n".join(lines) + "\n"


def _submodel(annotation: object) -> type[BaseModel] | None:
    """The pydantic model inside an annotation such as ``Equipment | None``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()):
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            return arg
    return None
