"""Schema of the FE modal configuration file (YAML/TOML), validated with pydantic.

Example (``railmodal fem template`` prints a commented one)::

    mesh: frame.inp            # or: frame: {parameters of the built-in frame}
    material: {youngs_modulus_pa: 2.06e11, poisson_ratio: 0.3, density_kg_m3: 7850}
    supports: [{select: {box: [[x0, y0, z0], [x1, y1, z1]]}, fix: [x, y, z]}]
    springs:  [{select: {surface: air_spring_left}, stiffness_n_per_m: [kx, ky, kz]}]
    masses:   [{mass_kg: 600, inertia_kg_m2: [ix, iy, iz], position_m: [x, y, z],
                attach: {surface: motor_mount}}]
    n_modes: 20

Units are SI and named in the keys. A spring's stiffness is either one triple
(``stiffness_n_per_m``) or one triple per load condition (``stiffness_by_load_n_per_m:
{AW0: [...], AW3: [...]}``).
"""

from __future__ import annotations

import os
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from railmodal import bounds

__all__ = [
    "AirSpringConfig",
    "FEConfig",
    "FrameConfig",
    "MassConfig",
    "MaterialConfig",
    "RubberSpringConfig",
    "SelectConfig",
    "SensorConfig",
    "SolverConfig",
    "SpringConfig",
    "SupportConfig",
    "SuspensionElementConfig",
    "VehicleLoadConfig",
]

Vec3 = tuple[float, float, float]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")
    _no_bools = bounds.reject_bools()


class SelectConfig(_Strict):
    """A part of the mesh: exactly one of ``surface``, ``node_set``, ``box``.

    Attributes
    ----------
    surface : str or None
        Name of a surface patch of the mesh.
    node_set : str or None
        Name of a node set of the mesh.
    box : pair of 3-tuples or None
        Opposite corners ``[[x0, y0, z0], [x1, y1, z1]]`` (m) of an axis-aligned box;
        nodes on its faces are included.
    """

    surface: str | None = None
    node_set: str | None = None
    box: tuple[Vec3, Vec3] | None = None

    @model_validator(mode="after")
    def _one(self) -> SelectConfig:
        given = [k for k in ("surface", "node_set", "box") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of surface, node_set, box")
        return self


class MaterialConfig(_Strict):
    """Isotropic linear-elastic material.

    Attributes
    ----------
    youngs_modulus_pa : float
        Young's modulus E (Pa).
    poisson_ratio : float
        Poisson's ratio ν (-), in (-1, 0.5).
    density_kg_m3 : float
        Density ρ (kg/m³).
    """

    youngs_modulus_pa: bounds.Modulus
    poisson_ratio: float = Field(gt=-1, lt=0.5)
    density_kg_m3: bounds.Density


class SupportConfig(_Strict):
    """Fixed DOFs on a selection.

    Attributes
    ----------
    name : str or None
        Label used in reports.
    select : SelectConfig
        The supported nodes.
    fix : list of {"x", "y", "z"}
        The fixed displacement directions (global axes).
    """

    name: str | None = None
    select: SelectConfig
    fix: list[Literal["x", "y", "z"]] = Field(min_length=1)


def _nonneg(v: Vec3, what: str, high: float = 1e12) -> Vec3:
    if any(not (0 <= c <= high) for c in v):  # bounds: railmodal.bounds (1e12 N/m, kg·m²)
        raise ValueError(f"{what} must be within 0–{high:g}, got {list(v)}")
    return v


class SpringConfig(_Strict):
    """Grounded springs distributed over a seat, with a total stiffness per direction.

    Attributes
    ----------
    name : str or None
        Label used in reports (default: the selection's name).
    select : SelectConfig
        The seat surface.
    stiffness_n_per_m : 3-tuple or None
        Total stiffness in x, y, z (N/m), the same in every load condition.
    stiffness_by_load_n_per_m : dict of str to 3-tuple or None
        Total stiffness in x, y, z (N/m) per load condition (``AW0``...); exactly one
        of the two is given.
    """

    name: str | None = None
    select: SelectConfig
    stiffness_n_per_m: Vec3 | None = None
    stiffness_by_load_n_per_m: dict[str, Vec3] | None = None

    @model_validator(mode="after")
    def _one(self) -> SpringConfig:
        if (self.stiffness_n_per_m is None) == (self.stiffness_by_load_n_per_m is None):
            raise ValueError("give exactly one of stiffness_n_per_m, stiffness_by_load_n_per_m")
        if self.stiffness_n_per_m is not None:
            _nonneg(self.stiffness_n_per_m, "stiffness")
        else:
            if not self.stiffness_by_load_n_per_m:
                raise ValueError("stiffness_by_load_n_per_m is empty")
            for v in self.stiffness_by_load_n_per_m.values():
                _nonneg(v, "stiffness")
        return self


class MassConfig(_Strict):
    """Lumped mass with rotary inertia (about its centre, global axes) on a mount surface.

    ``attachment`` (:func:`railmodal.fem.boundary.attach_equipment`): ``springs`` (default,
    the paper's way: a rigid body on stiff springs to the seat, total stiffness
    ``link_stiffness_n_per_m`` per direction, N/m, default 1e10), ``rbe2`` (the seat
    follows the body rigidly) or ``rbe3`` (kinematic averaging, no added stiffness).

    Attributes
    ----------
    name : str or None
        Label used in reports (default: the mount surface's name).
    mass_kg : float
        Mass (kg).
    inertia_kg_m2 : 3-tuple
        Moments of inertia Ixx, Iyy, Izz about its centre, global axes (kg·m²).
    position_m : 3-tuple
        Centre of mass (m).
    attach : SelectConfig
        The mount surface.
    attachment : {"springs", "rbe2", "rbe3"}
        How the mass is attached.
    link_stiffness_n_per_m : 3-tuple or None
        Total link stiffness in x, y, z (N/m, > 0) of a ``springs`` attachment.
    """

    name: str | None = None
    mass_kg: bounds.Mass
    inertia_kg_m2: Vec3 = (0.0, 0.0, 0.0)
    position_m: Vec3
    attach: SelectConfig
    attachment: Literal["springs", "rbe2", "rbe3"] = "springs"
    link_stiffness_n_per_m: Vec3 | None = None

    @model_validator(mode="after")
    def _check(self) -> MassConfig:
        _nonneg(self.inertia_kg_m2, "inertia")
        if self.link_stiffness_n_per_m is not None:
            if self.attachment != "springs":
                raise ValueError("link_stiffness_n_per_m belongs to attachment: springs")
            _nonneg(self.link_stiffness_n_per_m, "link_stiffness_n_per_m", high=1e15)
            if min(self.link_stiffness_n_per_m) <= 0:
                raise ValueError(
                    "link_stiffness_n_per_m must be > 0 in x, y and z (a "
                    "body on a zero spring is not attached)"
                )
        return self


class SensorConfig(_Strict):
    """A sensor point and its measured directions.

    Attributes
    ----------
    name : str
        Sensor name; its coordinates are ``"<name>.x"``...
    position_m : 3-tuple
        Location (m); the nearest mesh node is used.
    directions : list of {"x", "y", "z"}
        Measured directions (positive along the global axis).
    """

    name: str = Field(min_length=1)
    position_m: Vec3
    directions: list[Literal["x", "y", "z"]] = Field(default=["x", "y", "z"], min_length=1)


class SolverConfig(_Strict):
    """Eigensolver settings.

    Attributes
    ----------
    factorization : {"auto", "cholmod", "pardiso", "scipy"}
        Sparse factorization of the shift-invert eigensolver (``auto``: the fastest
        installed).
    threads : int or None
        Threads of the factorization (None: the library's default).
    shift_hz : float or None
        Shift of the shift-invert transformation (Hz, > 0); None: chosen by the solver.
    assembly : {"native", "skfem"}
        Assembly of K and M: railmodal's own, or scikit-fem's.
    """

    factorization: Literal["auto", "cholmod", "pardiso", "scipy"] = "auto"
    threads: int | None = Field(default=None, ge=1)
    shift_hz: float | None = Field(default=None, gt=0)
    assembly: Literal["native", "skfem"] = "native"


class FrameConfig(_Strict):
    """Parameters of the built-in frame (see :class:`railmodal.fem.geometry.FrameParameters`).

    Axes: x longitudinal, y lateral (left = +y), z vertical up; all lengths in m.

    Attributes
    ----------
    side_beam_length_m, side_beam_width_m, side_beam_height_m, side_beam_wall_m : float
        Outer length (x), width (y), height (z) and wall thickness of each side beam (m).
    side_beam_spacing_m : float
        Lateral distance between the side-beam centre lines (m).
    cross_beam_spacing_m : float
        Longitudinal distance between the two cross-beam axes (m).
    cross_beam_diameter_m, cross_beam_wall_m : float
        Outer diameter and wall thickness of the tubular cross beams (m).
    air_spring_seat_diameter_m, primary_seat_diameter_m, seat_thickness_m : float
        Pad diameters and thickness of the seats (m).
    primary_seat_inset_m : float
        Distance of the primary-spring seat centre from the beam end (m).
    mount_plate_thickness_m, mount_plate_length_m, mount_plate_height_m : float
        Bracket plates (motor and gearbox mounts): thickness (y), reach (x), height (z) (m).
    motor_mount_y_m, gearbox_mount_y_m : float
        Lateral position (m) of the motor bracket pair and of the gearbox plate.
    mesh_size_m, joint_mesh_size_m : float
        Target element size, and the size near the beam joints and seats (m).
    element_order : {1, 2}
        Order of the tetrahedra (2: 10-node).
    max_elements : int
        Largest estimated element count accepted before meshing.
    mesh_time_limit_s : float
        Wall-clock limit (s) of gmsh's meshing (it runs in a child process).
    """

    side_beam_length_m: float = Field(default=2.9, gt=0)
    side_beam_width_m: float = Field(default=0.22, gt=0)
    side_beam_height_m: float = Field(default=0.32, gt=0)
    side_beam_wall_m: float = Field(default=0.016, gt=0)
    side_beam_spacing_m: float = Field(default=2.0, gt=0)
    cross_beam_spacing_m: float = Field(default=0.7, gt=0)
    cross_beam_diameter_m: float = Field(default=0.2, gt=0)
    cross_beam_wall_m: float = Field(default=0.014, gt=0)
    air_spring_seat_diameter_m: float = Field(default=0.2, gt=0)
    primary_seat_diameter_m: float = Field(default=0.16, gt=0)
    seat_thickness_m: float = Field(default=0.025, gt=0)
    primary_seat_inset_m: float = Field(default=0.15, gt=0)
    mount_plate_thickness_m: float = Field(default=0.025, gt=0)
    mount_plate_length_m: float = Field(default=0.18, gt=0)
    mount_plate_height_m: float = Field(default=0.2, gt=0)
    motor_mount_y_m: float = 0.35
    gearbox_mount_y_m: float = 0.45
    mesh_size_m: float = Field(default=0.07, gt=0)
    joint_mesh_size_m: float = Field(default=0.035, gt=0)
    element_order: Literal[1, 2] = 2
    max_elements: int = Field(default=1_000_000, ge=1)
    mesh_time_limit_s: float = Field(default=600.0, gt=0)


class AirSpringConfig(_Strict):
    """Air spring with auxiliary reservoir (:class:`railmodal.fem.suspension.AirSpring`).

    Attributes
    ----------
    effective_area_m2 : float
        Effective area A_e at the design height (m²).
    effective_area_slope_m : float
        dA_e/dz (m²/m), positive when A_e grows on compression.
    bag_volume_m3, reservoir_volume_m3 : float
        Volume of the bellows and of the auxiliary reservoir (m³).
    polytropic_exponent : float
        n (-): 1.4 adiabatic (fast), 1.0 isothermal (slow).
    orifice_time_constant_s : float
        τ of the linearised orifice/pipe between bag and reservoir (s).
    lateral_stiffness_per_pa_m : float
        Lateral (and longitudinal) stiffness per Pa of gauge pressure (N/m per Pa = m).
    lateral_stiffness_at_zero_n_per_m : float
        Lateral stiffness of the unpressurised spring (N/m).
    """

    effective_area_m2: float = Field(gt=0)
    effective_area_slope_m: float = 0.0
    bag_volume_m3: float = Field(gt=0)
    reservoir_volume_m3: float = Field(default=0.0, ge=0)
    polytropic_exponent: float = Field(default=1.4, ge=1.0, le=1.4)
    orifice_time_constant_s: float = Field(default=0.05, gt=0)
    lateral_stiffness_per_pa_m: float = Field(default=0.0, ge=0)
    lateral_stiffness_at_zero_n_per_m: float = Field(default=0.0, ge=0)


class RubberSpringConfig(_Strict):
    """Progressive rubber spring (:class:`railmodal.fem.suspension.RubberSpring`).

    Attributes
    ----------
    initial_stiffness_n_per_m : 3-tuple
        Static stiffness in x, y, z at zero preload (N/m); z is the load axis.
    limit_deflection_m : float
        δ_max of the hardening law (m).
    shear_exponent : float
        γ of the shear law ``k_xy = k_xy,0 h^(2γ)`` (-).
    dynamic_ratio : float
        Dynamic-to-static stiffness ratio at the frame's frequencies (-, ≥ 1).
    loss_factor : float
        Loss factor of the rubber (-), reported only.
    """

    initial_stiffness_n_per_m: Vec3
    limit_deflection_m: float = Field(gt=0)
    shear_exponent: float = Field(default=0.5, ge=0)
    dynamic_ratio: float = Field(default=1.0, ge=1.0)
    loss_factor: float = Field(default=0.1, ge=0)

    @model_validator(mode="after")
    def _check(self) -> RubberSpringConfig:
        _nonneg(self.initial_stiffness_n_per_m, "initial_stiffness_n_per_m")
        if self.initial_stiffness_n_per_m[2] <= 0:
            raise ValueError("initial_stiffness_n_per_m: the load-axis (z) stiffness must be > 0")
        return self


class SuspensionElementConfig(_Strict):
    """A physical suspension element on a seat.

    Exactly one of ``air_spring`` (carries its share of the carbody) and ``rubber``
    (carries its share of the carbody and of the bogie's sprung mass).

    Attributes
    ----------
    name : str
        Label; elements of one kind are grouped in the sensitivities.
    select : SelectConfig
        The seat surface.
    air_spring : AirSpringConfig or None
        An air spring.
    rubber : RubberSpringConfig or None
        A rubber (primary) spring.
    """

    name: str = Field(min_length=1)
    select: SelectConfig
    air_spring: AirSpringConfig | None = None
    rubber: RubberSpringConfig | None = None

    @model_validator(mode="after")
    def _one(self) -> SuspensionElementConfig:
        if (self.air_spring is None) == (self.rubber is None):
            raise ValueError("give exactly one of air_spring, rubber")
        return self


class VehicleLoadConfig(_Strict):
    """Passenger load conditions and the masses the suspension carries.

    ``passengers`` maps a load condition (AW0 … AW3) to the passengers on board; the
    carbody load is shared equally by the air springs of all ``bogies_per_car`` bogies,
    the primary (rubber) springs carry the carbody share of their bogie plus the bogie's
    sprung mass (default: the FE model's frame and lumped masses). Stiffnesses are
    evaluated at ``evaluation_frequency_hz`` (Hz).

    Attributes
    ----------
    carbody_tare_mass_kg : float
        Empty carbody mass (kg).
    passenger_mass_kg : float
        Mass per passenger (kg).
    passengers : dict of str to int
        Passengers on board per load condition.
    bogies_per_car : int
        Bogies sharing the carbody.
    bogie_sprung_mass_kg : float or None
        Bogie mass (kg) the primary springs carry besides the carbody share; None: the
        meshed structure plus the lumped masses.
    evaluation_frequency_hz : float
        Frequency (Hz) at which the suspension stiffnesses are evaluated.
    """

    carbody_tare_mass_kg: float = Field(gt=0)
    passenger_mass_kg: float = Field(gt=0)
    passengers: dict[str, int] = Field(min_length=1)
    bogies_per_car: int = Field(default=2, ge=1)
    bogie_sprung_mass_kg: float | None = Field(default=None, ge=0)
    evaluation_frequency_hz: float = Field(default=45.0, gt=0)

    @model_validator(mode="after")
    def _check(self) -> VehicleLoadConfig:
        if any(n < 0 for n in self.passengers.values()):
            raise ValueError("passengers must be ≥ 0")
        return self


class FEConfig(_Strict):
    """The whole FE modal configuration.

    Attributes
    ----------
    mesh : str or None
        Mesh file; exactly one of ``mesh`` and ``frame`` is given.
    frame : FrameConfig or None
        The built-in frame's parameters.
    material : MaterialConfig
        The material (Pa, -, kg/m³).
    supports : list of SupportConfig
        Fixed DOFs.
    springs : list of SpringConfig
        Grounded springs (N/m).
    masses : list of MassConfig
        Lumped masses (kg, kg·m², m).
    sensors : list of SensorConfig
        Sensor points of the mode sets.
    n_modes : int
        Elastic modes wanted, 1–500.
    band_hz : pair of float or None
        Frequency band ``[f_lo, f_hi]`` (Hz) of the modes; None: the lowest ``n_modes``.
    load_conditions : list of str or None
        Load conditions; None: those the springs and ``vehicle_load`` name.
    solver : SolverConfig
        Eigensolver settings.
    suspension : list of SuspensionElementConfig
        Physical suspension elements (need ``vehicle_load``).
    vehicle_load : VehicleLoadConfig or None
        Passenger load conditions and carried masses (kg).
    """

    mesh: str | None = None
    frame: FrameConfig | None = None
    material: MaterialConfig
    supports: list[SupportConfig] = []
    springs: list[SpringConfig] = []
    masses: list[MassConfig] = []
    sensors: list[SensorConfig] = []
    n_modes: int = Field(default=20, ge=1, le=500)
    band_hz: tuple[float, float] | None = None
    load_conditions: list[str] | None = None
    solver: SolverConfig = SolverConfig()
    suspension: list[SuspensionElementConfig] = []
    vehicle_load: VehicleLoadConfig | None = None

    @model_validator(mode="after")
    def _check(self) -> FEConfig:
        if (self.mesh is None) == (self.frame is None):
            raise ValueError("give exactly one of mesh (a file) and frame (built-in frame)")
        if self.band_hz is not None and not 0 <= self.band_hz[0] < self.band_hz[1]:
            raise ValueError("band_hz must be [f_lo, f_hi] with 0 ≤ f_lo < f_hi")
        if self.suspension and self.vehicle_load is None:
            raise ValueError(
                "suspension elements need a vehicle_load section (the carbody "
                "mass and the passengers of each load condition)"
            )
        loads = self.loads()
        for i, s in enumerate(self.springs):
            if s.stiffness_by_load_n_per_m is not None:
                missing = set(loads) - set(s.stiffness_by_load_n_per_m)
                if missing:
                    raise ValueError(
                        f"springs[{i}] has no stiffness for load condition(s) {sorted(missing)}"
                    )
        return self

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> FEConfig:
        """Read and validate a configuration file (YAML or TOML).

        See :func:`railmodal.io.fe_config.load_fe_config`.

        Parameters
        ----------
        path : str or path-like
            The configuration file.

        Returns
        -------
        FEConfig
            The validated configuration.
        """
        from railmodal.io.fe_config import load_fe_config

        return load_fe_config(path)

    @classmethod
    def builtin_frame(cls) -> FEConfig:
        """The built-in bogie frame in service (``railmodal fem template`` prints it)."""
        from railmodal.io.fe_config import builtin_frame_config

        return builtin_frame_config()

    def loads(self) -> list[str]:
        """Return the load conditions.

        Returns
        -------
        list of str
            The declared list, else those named by ``vehicle_load`` and the springs, in
            order of appearance.
        """
        if self.load_conditions:
            return list(self.load_conditions)
        seen: list[str] = []
        if self.suspension and self.vehicle_load is not None:
            seen += list(self.vehicle_load.passengers)
        for s in self.springs:
            for k in s.stiffness_by_load_n_per_m or {}:
                if k not in seen:
                    seen.append(k)
        return seen
