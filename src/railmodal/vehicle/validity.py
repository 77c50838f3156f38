"""Checks that a simulated drop stays inside the linear model's assumptions.

The 12-DOF model (:mod:`railmodal.vehicle.model`) prescribes the wheel heights and joins
every body by linear springs that can push and pull. A drop breaks that when

* a **primary spring goes into tension** (its force, preload included, changes sign): the
  axle box would pull the wheelset up, i.e. the wheel leaves the rail — with a step drop
  of ``h`` the spring is suddenly stretched by ``h`` minus its static deflection, so any
  drop higher than the static deflection lifts the wheels;
* an **air spring goes into tension** (it cannot pull);
* **rotations are not small** (more than ``max_angle_rad``);
* the **step profile** is used for a drop whose fall time ``√(2h/g)`` is longer than the
  shortest modal period (the wheels would still be falling while the bogie vibrates);
* the push-off **speed exceeds 3 km/h**, the paper's limit.

Forces are those of the linear model about the unloaded springs (gravity preload
included), positive in compression. Because the response is linear in ``h``, the largest
drop height without tension is ``h · min_t F_static / (F_static − F(t))`` over the
elements whose force falls below zero or approaches it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railmodal.vehicle.droptest import DropResponse
from railmodal.vehicle.model import VehicleModel
from railmodal.vehicle.modes import VehicleModes


@dataclass(frozen=True)
class ValidityWarning:
    """One departure from the model's assumptions.

    Attributes
    ----------
    code : str
        ``"wheel_lift"``, ``"air_spring_tension"``, ``"large_rotation"``,
        ``"step_profile"``, ``"speed"``.
    message : str
        One line for the console.
    details : dict
        Numbers behind it (SI units named in the keys).
    """

    code: str
    message: str
    details: dict


@dataclass(frozen=True)
class ValidityReport:
    """Result of :func:`check_drop`.

    Attributes
    ----------
    warnings : tuple of ValidityWarning
    min_primary_force_n : float
        Smallest primary spring force over the record (N, + compression).
    max_height_without_lift_m : float or None
        Largest drop height keeping every primary spring in compression (m); None when
        the dynamic part never unloads them.
    max_angle_rad : float
        Largest pitch or roll angle of any body (rad).
    """

    warnings: tuple[ValidityWarning, ...]
    min_primary_force_n: float
    max_height_without_lift_m: float | None
    max_angle_rad: float

    @property
    def ok(self) -> bool:
        """True when nothing departs from the assumptions."""
        return not self.warnings

    def lines(self) -> list[str]:
        """Return one line per warning.

        Returns
        -------
        list of str
            The warnings' messages.
        """
        return [w.message for w in self.warnings]

    def to_dict(self) -> dict:
        """Return the report as a JSON-ready dict.

        Returns
        -------
        dict
            ``ok``, the warnings, the smallest primary force (N), the largest height
            without wheel lift (m) and the largest angle (rad).
        """
        return {
            "ok": self.ok,
            "warnings": [
                {"code": w.code, "message": w.message, **w.details} for w in self.warnings
            ],
            "min_primary_force_n": self.min_primary_force_n,
            "max_height_without_wheel_lift_m": self.max_height_without_lift_m,
            "max_angle_rad": self.max_angle_rad,
        }


def element_forces_n(model: VehicleModel, response: DropResponse) -> dict[str, np.ndarray]:
    """Return the force history of every suspension element.

    Parameters
    ----------
    model : VehicleModel
        The vehicle (its elements' stiffness in N/m and damping in N·s/m).
    response : DropResponse
        A simulated drop.

    Returns
    -------
    dict of str to numpy.ndarray
        Element name → force (T,) in N, + compression, preload included.
    """
    elements = model.connections
    rows = np.array([e.row for e in elements])
    stiffness = np.array([e.stiffness_n_per_m for e in elements])
    damping = np.array([e.damping_n_s_per_m for e in elements])
    deflection = (response.displacement + response.static_after) @ rows.T
    rate = response.velocity @ rows.T
    for j, e in enumerate(elements):
        if e.wheel is not None:
            deflection[:, j] -= response.wheels.displacement_m[:, e.wheel]
            rate[:, j] -= response.wheels.velocity_m_s[:, e.wheel]
    forces = -(deflection * stiffness + rate * damping)
    return {e.name: forces[:, j] for j, e in enumerate(elements)}


def check_drop(
    model: VehicleModel,
    modes: VehicleModes,
    response: DropResponse,
    max_angle_rad: float = 0.02,
    max_speed_kmh: float = 3.0,
) -> ValidityReport:
    """Check a simulated drop against the linear model's assumptions (module docstring).

    Parameters
    ----------
    model : VehicleModel
        The vehicle.
    modes : VehicleModes
        Its eigen analysis.
    response : DropResponse
        The simulated drop.
    max_angle_rad : float
        Rotations above this (rad) count as not small.
    max_speed_kmh : float
        The procedure's speed limit (km/h).

    Returns
    -------
    ValidityReport
        Warnings, the smallest primary force (N), the height limit (m), the largest angle.
    """
    settings = response.settings
    h = settings.height_m
    forces = element_forces_n(model, response)
    static = model.connection_forces_n(response.static_after)
    warnings: list[ValidityWarning] = []

    primary = {k: f for k, f in forces.items() if k.startswith("primary.")}
    worst_name = min(primary, key=lambda k: primary[k].min())
    worst = primary[worst_name]
    min_force = float(worst.min())
    # Linear in h: F(t) = F_static + h·g(t); the force stays ≥ 0 for h ≤ F_static/(-g).
    limits = []
    for name, f in primary.items():
        dynamic = (f - static[name]) / h
        if dynamic.min() < 0:
            limits.append(static[name] / -dynamic.min())
    h_max = float(min(limits)) if limits else None
    if min_force < 0:
        k = model.parameters.suspension.primary_stiffness_n_per_m
        when = float(response.time_s[int(np.argmin(worst))])
        warnings.append(
            ValidityWarning(
                "wheel_lift",
                f"wheel lift: primary spring {worst_name.removeprefix('primary.')} in tension "
                f"({-min_force / 1e3:.1f} kN, {-min_force / k * 1e3:.0f} mm beyond unloaded) at "
                f"t = {when:.3f} s; the wheels would leave the rail and the linear model does not "
                f"hold — drops up to {1e3 * (h_max or 0):.1f} mm keep contact; use --contact",
                {
                    "element": worst_name,
                    "min_force_n": min_force,
                    "tension_extension_m": -min_force / k,
                    "time_s": when,
                    "max_height_without_wheel_lift_m": h_max,
                },
            )
        )

    secondary = {k: f for k, f in forces.items() if k.startswith("secondary.")}
    name = min(secondary, key=lambda k: secondary[k].min())
    if secondary[name].min() < 0:
        warnings.append(
            ValidityWarning(
                "air_spring_tension",
                f"air spring {name.removeprefix('secondary.')} in tension "
                f"({-secondary[name].min() / 1e3:.1f} kN): an air spring cannot pull",
                {"element": name, "min_force_n": float(secondary[name].min())},
            )
        )

    rotation = [i for i, n in enumerate(model.dof_names) if not n.endswith(".bounce")]
    q = response.displacement + response.static_after
    angles = np.abs(q[:, rotation]).max(axis=0)
    angle = float(angles.max())
    if angle > max_angle_rad:
        dof = model.dof_names[rotation[int(np.argmax(angles))]]
        warnings.append(
            ValidityWarning(
                "large_rotation",
                f"{dof} reaches {angle:.3f} rad (> {max_angle_rad:g} rad): the small-angle "
                "kinematics of the model no longer hold",
                {"dof": dof, "max_angle_rad": angle},
            )
        )

    if settings.profile == "step":
        g = settings.gravity_m_s2 or model.parameters.gravity_m_s2
        fall = float(np.sqrt(2 * h / g))
        periods = [1 / m.damped_frequency_hz for m in modes.damped if not m.overdamped]
        shortest = min(periods)
        if fall > shortest:
            warnings.append(
                ValidityWarning(
                    "step_profile",
                    f"a {1e3 * h:.0f} mm drop takes {1e3 * fall:.0f} ms to fall, longer than the "
                    f"shortest modal period ({1e3 * shortest:.0f} ms): the step profile is no "
                    "drop; use --profile freefall",
                    {"fall_time_s": fall, "shortest_period_s": shortest},
                )
            )
    if settings.speed_kmh > max_speed_kmh:
        warnings.append(
            ValidityWarning(
                "speed",
                f"push-off speed {settings.speed_kmh:g} km/h exceeds the procedure's "
                f"{max_speed_kmh:g} km/h",
                {"speed_kmh": settings.speed_kmh},
            )
        )
    return ValidityReport(tuple(warnings), min_force, h_max, angle)
