"""Wedge drop tests of the vehicle: wheel inputs, time integration, sensor responses.

The vehicle stands in static equilibrium with some wheels raised on wedges by the drop
height ``h``; it is pushed off and those wheels drop to the rail. The wheels are
prescribed vertical inputs entering through the primary suspension (see
:mod:`railmodal.vehicle.model`). The response is reported **about the static equilibrium
after the drop** (all wheels on the rail), so it decays to zero.

The four conditions of the drop-test paper (Figure 3):

``a``  all 8 wheels (bounce modes);
``b``  the 2 wheels of axle 1 (pitch modes);
``c``  the 4 wheels of axles 1 and 2 (front bogie, pitch of the bogie);
``d``  the 4 right-hand wheels (roll modes).

Drop profiles of each dropping wheel, starting at its drop time ``t0``:

``step``      ``u`` jumps from ``h`` to 0 at ``t0``; ``u̇ = 0`` (a step in displacement
              only: the ``c·u̇`` impulse of an ideal step would depend on Δt);
``freefall``  ``u = h - ½g(t-t0)²`` and ``u̇ = -g(t-t0)`` until it reaches the rail at
              ``t0 + √(2h/g)``;
``ramp``      down a 1:``ramp_ratio`` slope at the vehicle speed: ``u̇ = -v/ramp_ratio``.

Timing — when each dropping wheel leaves its wedge. The vehicle is pushed off the wedges at
``speed_kmh`` (the paper: at most 3 km/h), so a wheel drops when it has rolled to the end
face of its wedge; the wedge positions decide the sequence:

``procedure`` (default)  each condition's own wedge arrangement
                         (:attr:`DropCondition.sequence`): ``together`` when the wedges end
                         at the same distance ahead of every dropping wheel, ``axle-by-axle``
                         when the dropping axles leave the same wedge end one after the
                         other, later by their distance behind the leading dropping axle
                         over the speed (``Δt = spacing / v``, 2.64 s for a 2.2 m wheelbase
                         at 3 km/h).
``simultaneous``         every dropping wheel leaves at ``t = pre_drop_s``.
``sequential``           every condition axle by axle.

The paper's text gives no wedge positions (its Figure 3 is not in the extraction). Its
Step 2 says the vehicle "will fall off from the wedge as a whole", which fits (a), (b) and
(d) (all dropping wheels together); for (c), meant "to stimulate the pitch modes of the
bogie", only an axle-by-axle drop does so: two axles of one bogie dropping together excite
its bounce, not its pitch (motion-mode energy: 0 % front-bogie pitch together, 37–45 %
axle by axle). So the default arrangement is ``together`` for (a), (b), (d) and
``axle-by-axle`` for (c); ``--timing`` overrides it. Axle by axle, (a) and (d) would turn
into four single-axle drops spread over 18–26 s, the last of which (axle 4) sets the free
decay: no longer a bounce or roll test.

A record starts ``pre_drop_s`` before the first drop; the free decay (the paper's "initial 0.5 s")
starts when the last dropping wheel has reached the rail; ``duration_s`` counts from the
moment it leaves its wedge.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from railmodal.errors import InputError
from railmodal.vehicle.model import WHEELS, VehicleModel, axle_positions_m
from railmodal.vehicle.sensors import SensorPoint, default_sensors, sensor_matrix

Profile = Literal["step", "freefall", "ramp"]
Timing = Literal["procedure", "simultaneous", "sequential"]
Sequence = Literal["together", "axle-by-axle"]
Integrator = Literal["wilson-theta", "newmark", "exact"]


@dataclass(frozen=True)
class DropCondition:
    """Which wheels stand on wedges.

    Attributes
    ----------
    name : str
        ``"a"`` … ``"d"`` for the paper's conditions, anything for a custom one.
    description : str
        What it is meant to excite.
    wheels : tuple of int
        Indices into :data:`railmodal.vehicle.model.WHEELS` (0 = axle1.left …).
    sequence : {"together", "axle-by-axle"}
        The wedge arrangement's drop sequence used by the ``procedure`` timing (module
        docstring).
    target : tuple of str
        Motion types (``"<body> <motion>"``, e.g. ``"bogie pitch"``) the condition is
        meant to excite (the paper's Figure 3 text); used only to report whether it does.
    """

    name: str
    description: str
    wheels: tuple[int, ...]
    sequence: Sequence = "together"
    target: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.wheels:
            raise InputError("a drop condition needs at least one wheel", field="wheels")
        bad = [w for w in self.wheels if not 0 <= w < 8]
        if bad:
            raise InputError(f"wheel indices {bad} outside 0..7", field="wheels")
        object.__setattr__(self, "wheels", tuple(sorted(set(self.wheels))))
        if self.sequence not in ("together", "axle-by-axle"):
            raise InputError(
                f"unknown sequence {self.sequence!r} (expected together or axle-by-axle)",
                field="sequence",
            )


CONDITIONS: dict[str, DropCondition] = {
    "a": DropCondition(
        "a", "all 8 wheels: bounce modes", tuple(range(8)), target=("carbody bounce",)
    ),
    "b": DropCondition(
        "b", "the 2 wheels of axle 1: pitch modes", (0, 1), target=("carbody pitch",)
    ),
    "c": DropCondition(
        "c",
        "the 4 wheels of axles 1 and 2, axle by axle: bogie pitch",
        (0, 1, 2, 3),
        sequence="axle-by-axle",
        target=("bogie pitch",),
    ),
    "d": DropCondition(
        "d", "the 4 right-hand wheels: roll modes", (1, 3, 5, 7), target=("carbody roll",)
    ),
}


def custom_condition(wheel_names: list[str], name: str = "custom") -> DropCondition:
    """Build a condition from wheel names such as ``["axle1.left", "axle3.left"]``.

    Parameters
    ----------
    wheel_names : list of str
        Names from :data:`railmodal.vehicle.model.WHEELS`.
    name : str
        Name of the condition.

    Returns
    -------
    DropCondition
        Those wheels dropping together.

    Raises
    ------
    InputError
        An unknown wheel name.
    """
    unknown = [w for w in wheel_names if w not in WHEELS]
    if unknown:
        raise InputError(
            f"unknown wheel(s) {unknown}; expected names like {', '.join(WHEELS[:2])}",
            field="wheels",
        )
    return DropCondition(
        name,
        "custom wheel set: " + ", ".join(wheel_names),
        tuple(WHEELS.index(w) for w in wheel_names),
    )


def resolve_conditions(spec: str) -> list[DropCondition]:
    """Resolve a condition specification to drop conditions.

    Parameters
    ----------
    spec : str
        ``"a"``, ``"all"``, ``"a,c"`` or a comma list of wheel names.

    Returns
    -------
    list of DropCondition
        The paper's conditions named, or one custom condition of the wheels named.

    Raises
    ------
    InputError
        Neither condition names nor wheel names.
    """
    spec = spec.strip()
    if spec == "all":
        return list(CONDITIONS.values())
    parts = [p.strip() for p in spec.split(",") if p.strip()]
    if parts and all(p in CONDITIONS for p in parts):
        return [CONDITIONS[p] for p in parts]
    if parts and all(p in WHEELS for p in parts):
        return [custom_condition(parts)]
    raise InputError(
        f"unknown drop condition '{spec}' (expected a, b, c, d, all, or wheel names "
        "like axle1.left,axle1.right)",
        field="condition",
    )


@dataclass(frozen=True)
class DropSettings:
    """Settings of a simulated drop test.

    Attributes
    ----------
    height_m : float
        Drop height ``h`` in m (default 0.02; see ``REFERENCES.md`` on the paper's
        "200 mm").
    profile : {"step", "freefall", "ramp"}
        Drop profile (module docstring).
    timing : {"procedure", "simultaneous", "sequential"}
        Drop timing of the dropping axles (module docstring).
    speed_kmh : float
        Speed in km/h at which the vehicle is pushed off the wedges (axle-by-axle timing,
        ``ramp`` profile); the paper: at most 3 km/h.
    ramp_ratio : float
        Slope of the ramp, 1:``ramp_ratio`` (default 20).
    duration_s : float
        Simulated time after the last dropping wheel has left its wedge, s.
    dt_s : float
        Time step in s (default 0.5 ms: Wilson-θ's period error on the 13 Hz equipment
        modes is then 0.03 %, against 0.12 % at 1 ms).
    pre_drop_s : float
        Time at rest on the wedges before the first drop, s (0: the drop starts at t = 0).
    integrator : {"wilson-theta", "newmark", "exact"}
        Time integration method.
    theta : float
        Wilson's θ.
    gravity_m_s2 : float, optional
        Gravity for the free-fall profile; default the model's.
    """

    height_m: float = 0.02
    profile: Profile = "step"
    timing: Timing = "procedure"
    speed_kmh: float = 3.0
    ramp_ratio: float = 20.0
    duration_s: float = 10.0
    dt_s: float = 5e-4
    pre_drop_s: float = 0.0
    integrator: Integrator = "wilson-theta"
    theta: float = 1.4
    gravity_m_s2: float | None = None

    def __post_init__(self) -> None:
        checks = {
            "height_m": self.height_m > 0,
            "duration_s": self.duration_s > 0,
            "dt_s": 0 < self.dt_s <= self.duration_s,
            "speed_kmh": self.speed_kmh > 0,
            "ramp_ratio": self.ramp_ratio > 0,
            "pre_drop_s": self.pre_drop_s >= 0,
        }
        for name, ok in checks.items():
            value = getattr(self, name)
            if not ok or not np.isfinite(value):
                raise InputError(f"invalid value {value!r}", field=name)
        if self.profile not in ("step", "freefall", "ramp"):
            raise InputError(
                f"unknown profile {self.profile!r} (expected step, freefall or ramp)",
                field="profile",
            )
        if self.timing not in ("procedure", "simultaneous", "sequential"):
            raise InputError(f"unknown timing {self.timing!r}", field="timing")
        if self.integrator not in ("wilson-theta", "newmark", "exact"):
            raise InputError(f"unknown integrator {self.integrator!r}", field="integrator")


@dataclass(frozen=True, eq=False)
class WheelInput:
    """Prescribed wheel motion (8 wheels in :data:`WHEELS` order).

    Attributes
    ----------
    time_s : numpy.ndarray
        (T,), s.
    displacement_m : numpy.ndarray
        (T, 8), m, + up; 0 on the rail.
    velocity_m_s : numpy.ndarray
        (T, 8), m/s.
    initial_m : numpy.ndarray
        (8,) wheel heights before the drop, m.
    drop_times_s : numpy.ndarray
        (8,) drop start per wheel, s (NaN for wheels that do not drop).
    """

    time_s: np.ndarray
    displacement_m: np.ndarray
    velocity_m_s: np.ndarray
    initial_m: np.ndarray
    drop_times_s: np.ndarray


def drop_delays_s(
    model: VehicleModel, condition: DropCondition, settings: DropSettings
) -> np.ndarray:
    """Return the delay of each wheel's drop after the first one.

    Axle by axle, an axle drops ``(x_lead - x_axle) / v`` after the leading dropping axle
    (x along the track, v the push-off speed); together, all at once.

    Parameters
    ----------
    model : VehicleModel
        The vehicle (its axle positions, m).
    condition : DropCondition
        Which wheels drop, and their sequence.
    settings : DropSettings
        Timing and push-off speed (km/h).

    Returns
    -------
    numpy.ndarray
        ``(8,)`` delays in s, NaN for wheels not dropping.
    """
    axle_sequence = settings.timing == "sequential" or (
        settings.timing == "procedure" and condition.sequence == "axle-by-axle"
    )
    speed = settings.speed_kmh / 3.6
    axles = np.array(axle_positions_m(model.parameters))
    lead_x = max(axles[w // 2] for w in condition.wheels)
    delays = np.full(8, np.nan)
    for w in condition.wheels:
        delays[w] = (lead_x - axles[w // 2]) / speed if axle_sequence else 0.0
    return delays


def wheel_input(
    model: VehicleModel, condition: DropCondition, settings: DropSettings
) -> WheelInput:
    """Return the wheel displacements and velocities for a drop condition.

    The record starts at ``t = 0``, the first wheel drops at ``pre_drop_s`` and the record
    runs ``duration_s`` beyond the last wheel's drop.

    Parameters
    ----------
    model : VehicleModel
        The vehicle (axle positions in m, gravity in m/s²).
    condition : DropCondition
        Which wheels drop.
    settings : DropSettings
        Height (m), profile, timing, duration (s) and step (s).

    Returns
    -------
    WheelInput
        Time (s), wheel displacement (m, about the final level) and velocity (m/s).
    """
    h = settings.height_m
    speed = settings.speed_kmh / 3.6
    dropping = np.zeros(8, dtype=bool)
    dropping[list(condition.wheels)] = True
    start = settings.pre_drop_s + drop_delays_s(model, condition, settings)
    last = float(np.nanmax(start))
    n_steps = round((last + settings.duration_s) / settings.dt_s)
    time = np.arange(n_steps + 1) * settings.dt_s
    u = np.zeros((time.size, 8))
    v = np.zeros((time.size, 8))
    g = settings.gravity_m_s2 or model.parameters.gravity_m_s2
    for w in np.flatnonzero(dropping):
        tau = time - start[w]
        before = tau < 0
        if settings.profile == "step":
            u[before, w] = h
        elif settings.profile == "freefall":
            falling = (tau >= 0) & (tau < np.sqrt(2 * h / g))
            u[before, w] = h
            u[falling, w] = h - 0.5 * g * tau[falling] ** 2
            v[falling, w] = -g * tau[falling]
        else:
            rate = speed / settings.ramp_ratio
            descending = (tau >= 0) & (tau < h / rate)
            u[before, w] = h
            u[descending, w] = h - rate * tau[descending]
            v[descending, w] = -rate
    return WheelInput(
        time_s=time,
        displacement_m=u,
        velocity_m_s=v,
        initial_m=np.where(dropping, h, 0.0),
        drop_times_s=start,
    )


@dataclass(frozen=True, eq=False)
class DropResponse:
    """Simulated response of one drop condition, about the final static equilibrium.

    Attributes
    ----------
    condition : DropCondition
    settings : DropSettings
    time_s : numpy.ndarray
        (T,), s; the first drop at ``settings.pre_drop_s``.
    displacement, velocity, acceleration : numpy.ndarray
        (T, n_dof): m / rad, m/s / rad/s, m/s² / rad/s², DOFs in model order, about the
        static equilibrium with all wheels on the rail.
    static_before, static_after : numpy.ndarray
        (n_dof,) static equilibria on the wedges and on the rail (about the unloaded
        reference), m / rad.
    sensors : tuple of SensorPoint
    sensor_acceleration_m_s2 : numpy.ndarray
        (T, n_sensors) vertical accelerations, m/s².
    sensor_displacement_m : numpy.ndarray
        (T, n_sensors) vertical displacements about the final equilibrium, m.
    wheels : WheelInput
    """

    condition: DropCondition
    settings: DropSettings
    time_s: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    static_before: np.ndarray
    static_after: np.ndarray
    sensors: tuple[SensorPoint, ...]
    sensor_acceleration_m_s2: np.ndarray
    sensor_displacement_m: np.ndarray
    wheels: WheelInput = field(repr=False)

    @property
    def sensor_names(self) -> list[str]:
        """Sensor channel names."""
        return [s.name for s in self.sensors]


def simulate_drop(
    model: VehicleModel,
    condition: DropCondition,
    settings: DropSettings | None = None,
    sensors: list[SensorPoint] | None = None,
) -> DropResponse:
    """Integrate a drop test and return responses about the final equilibrium.

    Parameters
    ----------
    model : VehicleModel
        The vehicle.
    condition : DropCondition
        Which wheels drop.
    settings : DropSettings, optional
        Height, profile, timing, duration, step, integrator.
    sensors : list of SensorPoint, optional
        Sensor positions (m) and directions; default :func:`default_sensors`.

    Returns
    -------
    DropResponse
        DOF and sensor time histories about the final equilibrium (m, m/s, m/s²; rad for
        rotations), with the static equilibria before and after the drop.

    Examples
    --------
    All eight wheels dropped together by a 20 mm step (condition ``"a"``). The whole car
    comes down rigidly, so every bounce DOF starts 20 mm above its final equilibrium; at
    ``t = 0+`` only the primary springs are stretched, so Newton's law gives the bogie's
    acceleration ``-4 k_p h / m_b`` = -4 · 1.7 MN/m · 0.02 m / 3420 kg:

    >>> from railmodal.vehicle import build_vehicle_model, load_preset
    >>> model = build_vehicle_model(load_preset("metro"))
    >>> settings = DropSettings(height_m=0.02, timing="simultaneous", duration_s=1.0,
    ...                         integrator="exact")
    >>> response = simulate_drop(model, CONDITIONS["a"], settings)
    >>> bounce = [model.dof_names.index(f"{body}.bounce")
    ...           for body in ("carbody", "front_bogie", "equipment")]
    >>> [round(float(x), 6) for x in response.displacement[0, bounce]]
    [0.02, 0.02, 0.02]
    >>> round(float(response.acceleration[0, bounce[1]]), 2), round(-4 * 1.7e6 * 0.02 / 3420, 2)
    (-39.77, -39.77)
    """
    from railmodal.dynamics import exact_response, newmark, wilson_theta

    settings = settings or DropSettings()
    sensors = sensors if sensors is not None else default_sensors(model)
    wheels = wheel_input(model, condition, settings)
    static_before = model.static_equilibrium(wheels.initial_m)
    static_after = model.static_equilibrium()
    # Load about the final equilibrium: M ẍ + C ẋ + K x = K_u u + C_u u̇ (gravity cancels).
    force = wheels.displacement_m @ model.wheel_stiffness.T + (
        wheels.velocity_m_s @ model.wheel_damping.T
    )
    x0 = static_before - static_after
    args = (model.mass, model.damping, model.stiffness, force, settings.dt_s)
    if settings.integrator == "wilson-theta":
        response = wilson_theta(*args, u0=x0, theta=settings.theta)
    elif settings.integrator == "newmark":
        response = newmark(*args, u0=x0)
    else:
        response = exact_response(*args, u0=x0)
    rows = sensor_matrix(model, sensors)
    return DropResponse(
        condition=condition,
        settings=settings,
        time_s=response.time_s,
        displacement=response.displacement,
        velocity=response.velocity,
        acceleration=response.acceleration,
        static_before=static_before,
        static_after=static_after,
        sensors=tuple(sensors),
        sensor_acceleration_m_s2=response.acceleration @ rows.T,
        sensor_displacement_m=response.displacement @ rows.T,
        wheels=wheels,
    )
