"""Physically plausible bounds and strict types shared by every parameter-file schema.

:func:`reject_bools` (in the body of the strict base model of the schemas of vehicle
parameters, FE configurations, frequency plans, batch configurations and manifests) refuses
a boolean where a number is expected (YAML's ``true`` would otherwise become 1 kg). The
annotated types below bound a value to what a railway vehicle can plausibly have; a value
outside gets one line naming the range and the unit, e.g. ``expected a wheel diameter
between 0.3 and 1.5 m, got 84``.

=====================  ======================  ==========================================
type                   range                   used for
=====================  ======================  ==========================================
``Mass``               1 g … 10⁶ kg            bodies, frames, equipment, lumped masses
``Inertia``            1 g·m² … 10⁸ kg·m²      rotary inertias
``InertiaOrZero``      0 … 10⁸ kg·m²           inertias that may be zero
``Stiffness``          1 … 10¹² N/m            springs
``StiffnessOrZero``    0 … 10¹² N/m            spring components that may be zero
``Damping``            0 … 10⁹ N·s/m           viscous dampers
``Length``             1 mm … 100 m            dimensions, distances, lengths
``Position``           −1000 … 1000 m          coordinates
``Modulus``            10⁵ … 10¹⁶ Pa           Young's modulus (rubber to quasi-rigid parts)
``Density``            1 … 25 000 kg/m³        material density
``WheelDiameter``      0.3 … 1.5 m             wheel rolling diameters
``Speed``              0 … 600 km/h            running speeds
``Frequency``          0 … 10⁶ Hz              frequencies
``Gravity``            0.1 … 100 m/s²          gravitational acceleration
=====================  ======================  ==========================================
"""

from __future__ import annotations

import math
import types
import typing
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator


def _accepts_bool(annotation: Any) -> bool:
    """True if ``annotation`` (or any type inside it) is ``bool`` or unconstrained."""
    if annotation is bool or annotation is Any or annotation is object:
        return True
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _accepts_bool(typing.get_args(annotation)[0])
    if origin is typing.Literal:
        return any(isinstance(a, bool) for a in typing.get_args(annotation))
    args = typing.get_args(annotation)
    if origin in (typing.Union, types.UnionType) or origin in (list, tuple, dict, set, frozenset):
        return any(_accepts_bool(a) for a in args if a is not type(None) and a is not ...)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return False
    return False


def _has_bool(value: Any) -> bool:
    if isinstance(value, bool):
        return True
    if isinstance(value, list | tuple):
        return any(_has_bool(v) for v in value)
    return False


def _no_bool_for_numbers(cls: type[BaseModel], data: Any) -> Any:
    if not isinstance(data, dict):
        return data
    for key, value in data.items():
        field = cls.model_fields.get(key) if isinstance(key, str) else None
        if field is not None and _has_bool(value) and not _accepts_bool(field.annotation):
            # "[key] " lets railmodal.io.config.validate_model name the field itself
            raise ValueError(f"[{key}] expected a number, got a boolean ({str(value).lower()})")
    return data


def reject_bools() -> Any:
    """Return a validator for a schema's body: ``_no_bools = bounds.reject_bools()``.

    A ``true``/``false`` given to a field that does not accept booleans (directly or
    inside a list) is refused with ``expected a number, got a boolean``.

    Returns
    -------
    object
        A pydantic ``mode="before"`` model validator, to assign in the class body.
    """
    # A plain function whose first argument is `cls`: pydantic makes it a classmethod.
    return model_validator(mode="before")(_no_bool_for_numbers)


class StrictModel(BaseModel):
    """Base for new schemas: unknown keys rejected, booleans are not numbers."""

    model_config = ConfigDict(extra="forbid")
    _no_bools = reject_bools()


def _fmt(x: float) -> str:
    return f"{x:g}"


def bounded(
    low: float, high: float, unit: str, what: str, *, low_open: bool = False, integer: bool = False
) -> Any:
    """Return an annotated float (or int) type bounded to ``low … high``.

    ``low`` is excluded if ``low_open``.

    Parameters
    ----------
    low, high : float
        Range in ``unit``.
    unit : str
        Unit shown in the message.
    what : str
        Quantity named in the message ("a mass").
    low_open : bool
        Exclude ``low`` itself (``> low`` instead of ``≥ low``).
    integer : bool
        An integer instead of a float.

    Returns
    -------
    object
        An :data:`typing.Annotated` type for a pydantic field, whose validator raises
        ``ValueError`` naming ``what``, the range and ``unit``.
    """

    def check(value: float) -> float:
        v = float(value)
        bad_low = v <= low if low_open else v < low
        if not math.isfinite(v) or bad_low or v > high:
            lo = f"above {_fmt(low)}" if low_open else f"between {_fmt(low)}"
            range_text = (
                f"{lo} and {_fmt(high)} {unit}"
                if not low_open
                else f"{lo} and at most {_fmt(high)} {unit}"
            )
            raise ValueError(f"expected {what} {range_text}, got {_fmt(v)}")
        return value

    base = int if integer else float
    return Annotated[
        base, Field(allow_inf_nan=False) if not integer else Field(), AfterValidator(check)
    ]


Mass = bounded(1e-3, 1e6, "kg", "a mass", low_open=False)
Inertia = bounded(1e-3, 1e8, "kg·m²", "an inertia")
InertiaOrZero = bounded(0.0, 1e8, "kg·m²", "an inertia")
Stiffness = bounded(1.0, 1e12, "N/m", "a stiffness")
StiffnessOrZero = bounded(0.0, 1e12, "N/m", "a stiffness")
Damping = bounded(0.0, 1e9, "N·s/m", "a damping coefficient")
Length = bounded(1e-3, 100.0, "m", "a length")
Position = bounded(-1000.0, 1000.0, "m", "a coordinate")
Modulus = bounded(1e5, 1e16, "Pa", "a Young's modulus")
Density = bounded(1.0, 25000.0, "kg/m³", "a density")
WheelDiameter = bounded(0.3, 1.5, "m", "a wheel diameter")
Speed = bounded(0.0, 600.0, "km/h", "a speed")
Frequency = bounded(0.0, 1e6, "Hz", "a frequency")
Gravity = bounded(0.1, 100.0, "m/s²", "a gravitational acceleration")


def check_value(value: float, low: float, high: float, unit: str, what: str) -> float:
    """Check one value outside a schema (e.g. a command-line option).

    Parameters
    ----------
    value : float
        The value, in ``unit``.
    low, high : float
        Allowed range (inclusive), in ``unit``.
    unit : str
        Unit shown in the message.
    what : str
        Quantity named in the message ("a mass").

    Returns
    -------
    float
        The value as a float.

    Raises
    ------
    ValueError
        The value is not finite or outside ``low … high``.
    """
    v = float(value)
    if not (math.isfinite(v) and low <= v <= high):
        raise ValueError(
            f"expected {what} between {_fmt(low)} and {_fmt(high)} {unit}, got {_fmt(v)}"
        )
    return v
