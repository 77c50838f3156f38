"""The drop with unilateral wheel–rail contact: wheelsets as bodies, contact that cannot pull.

The linear 12-DOF model prescribes the wheel heights, so its primary springs pull the
wheels down onto the rail whatever happens. Here each of the four wheelsets is a body with
bounce ``z_w`` and roll ``φ_w`` (DOFs 12–19, axle 1 first, bounce then roll), hanging from
its two primary springs; each wheel touches the rail (or the wedge) through a contact
spring that only pushes::

    δ_i = r_i(t) - (z_w + y_i φ_w)          (m, penetration; r_i the rail or wedge height)
    F_i = k_c δ_i + c_c δ̇_i   while δ_i > 0, else 0   (N, + up on the wheelset)

so a wheel that would need a pull leaves the rail and flies until it lands again. The
wedge is the same prescribed height profile as in :mod:`railmodal.vehicle.droptest`; with
the ``step`` profile the wedge vanishes at the drop and the wheel falls under gravity and
the spring force — a real drop.

Integration: Newmark's average acceleration (β = ¼, γ = ½, unconditionally stable for the
stiff contact) with an active-set iteration per step (the contact set is updated until
it agrees with the signs of the penetrations), at a step of at most ``max_step_s``; the
result is sampled at the drop settings' ``dt_s``. The wheelset values and the contact
stiffness and damping are **assumed** (:class:`ContactOptions`). While a wheel is in
contact (δ > 0) its damper acts both ways; the reported contact force is clipped at zero.

The response is returned as a :class:`~railmodal.vehicle.droptest.DropResponse` of the 12
body DOFs about the final equilibrium (all wheels on the rail), so the same MEM and
identification run on it; :class:`ContactDrop` adds the contact forces and flight phases.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railmodal.errors import InputError
from railmodal.vehicle.droptest import (
    DropCondition,
    DropResponse,
    DropSettings,
    SensorPoint,
    default_sensors,
    sensor_matrix,
    wheel_input,
)
from railmodal.vehicle.model import VehicleModel


@dataclass(frozen=True)
class ContactOptions:
    """Wheelsets and contact of the nonlinear drop.

    Attributes
    ----------
    wheelset_mass_kg : float
        Mass of one wheelset (kg); default 1813 kg, the Manchester Benchmark value (assumed
        for other vehicles).
    wheelset_roll_inertia_kg_m2 : float
        Roll inertia of one wheelset about x (kg·m²); default 1100 (assumed).
    contact_stiffness_n_per_m : float
        Linearized wheel–rail contact stiffness per wheel (N/m); default 1.0 GN/m (assumed,
        the order of linearized Hertz values).
    contact_damping_n_s_per_m : float
        Contact damping per wheel (N·s/m); default 0.2 MN·s/m (assumed: about 10 % of
        critical for half a wheelset on the contact spring). Without it a wheelset
        landing on a stiff, lossless contact rebounds like a ball.
    max_step_s : float
        Largest integration step (s); default 0.5 ms (the contact resonance of about
        170 Hz gets about 12 steps per period; its own period error, some 0.6 %, does not
        reach the body modes).
    """

    wheelset_mass_kg: float = 1813.0
    wheelset_roll_inertia_kg_m2: float = 1100.0
    contact_stiffness_n_per_m: float = 1.0e9
    contact_damping_n_s_per_m: float = 2.0e5
    max_step_s: float = 5e-4

    def __post_init__(self) -> None:
        if not (
            math.isfinite(self.contact_damping_n_s_per_m) and self.contact_damping_n_s_per_m >= 0
        ):
            raise InputError(
                f"must be ≥ 0, got {self.contact_damping_n_s_per_m!r}",
                field="contact_damping_n_s_per_m",
            )
        for name in (
            "wheelset_mass_kg",
            "wheelset_roll_inertia_kg_m2",
            "contact_stiffness_n_per_m",
            "max_step_s",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"must be a positive number, got {value!r}", field=name)


@dataclass(frozen=True, eq=False)
class ContactDrop:
    """Result of :func:`simulate_contact_drop`.

    Attributes
    ----------
    response : DropResponse
        Body DOFs (12) about the final equilibrium, sensors, the wedge profile.
    contact_force_n : numpy.ndarray
        ``(T, 8)`` wheel–rail forces (N, ≥ 0), wheels in :data:`WHEELS` order.
    wheelset_displacement : numpy.ndarray
        ``(T, 8)`` wheelset bounce (m) and roll (rad) about the final equilibrium.
    flight_time_s : numpy.ndarray
        ``(8,)`` total time each wheel is off the rail after its drop (s).
    max_lift_m : numpy.ndarray
        ``(8,)`` largest gap between wheel and rail after its drop (m).
    options : ContactOptions
    """

    response: DropResponse
    contact_force_n: np.ndarray
    wheelset_displacement: np.ndarray
    flight_time_s: np.ndarray
    max_lift_m: np.ndarray
    options: ContactOptions

    @property
    def lifted(self) -> bool:
        """True when some wheel left the rail (after a first contact) or landed late."""
        return bool(np.any(self.flight_time_s > 0))

    def to_dict(self) -> dict:
        """Return a JSON-ready summary.

        Returns
        -------
        dict
            The options, and per wheel the flight time (s), the largest lift (m) and the
            smallest and largest contact force (N).
        """
        from dataclasses import asdict

        return {
            "options": asdict(self.options),
            "flight_time_s": self.flight_time_s.tolist(),
            "max_lift_m": self.max_lift_m.tolist(),
            "min_contact_force_n": self.contact_force_n.min(axis=0).tolist(),
            "max_contact_force_n": self.contact_force_n.max(axis=0).tolist(),
        }


def _system(model: VehicleModel, options: ContactOptions):
    """20-DOF M, C, K (without contact), gravity and the wheel contact rows (8 × 20)."""
    n = model.n_dof
    total = n + 8
    mass = np.zeros((total, total))
    mass[:n, :n] = model.mass
    for axle in range(4):
        mass[n + 2 * axle, n + 2 * axle] = options.wheelset_mass_kg
        mass[n + 2 * axle + 1, n + 2 * axle + 1] = options.wheelset_roll_inertia_kg_m2
    stiffness = np.zeros((total, total))
    damping = np.zeros((total, total))
    contact_rows = np.zeros((8, total))
    dp = model.parameters.geometry.primary_lateral_semi_span_m
    for element in model.connections:
        row = np.zeros(total)
        row[:n] = element.row
        if element.wheel is not None:
            axle, side = divmod(element.wheel, 2)
            y = dp if side == 0 else -dp
            row[n + 2 * axle] -= 1.0
            row[n + 2 * axle + 1] -= y
            contact_rows[element.wheel, n + 2 * axle] = 1.0
            contact_rows[element.wheel, n + 2 * axle + 1] = y
        stiffness += element.stiffness_n_per_m * np.outer(row, row)
        damping += element.damping_n_s_per_m * np.outer(row, row)
    gravity = np.zeros(total)
    gravity[:n] = model.gravity_force
    gravity[n::2] = -options.wheelset_mass_kg * model.parameters.gravity_m_s2
    return mass, damping, stiffness, gravity, contact_rows


def simulate_contact_drop(
    model: VehicleModel,
    condition: DropCondition,
    settings: DropSettings | None = None,
    options: ContactOptions | None = None,
    sensors: list[SensorPoint] | None = None,
) -> ContactDrop:
    """Integrate a drop with wheelsets and unilateral contact (module docstring).

    Parameters
    ----------
    model : VehicleModel
        The vehicle (its 12 DOFs; the contact model adds 4 wheelsets × bounce and roll).
    condition : DropCondition
        Which wheels drop.
    settings : DropSettings, optional
        Height, profile, timing, duration and output step as for the linear drop (the
        integrator setting is ignored: Newmark average acceleration).
    options : ContactOptions, optional
        Wheelset masses (kg, kg·m²) and contact stiffness (N/m); default
        :class:`ContactOptions`.
    sensors : list of SensorPoint, optional
        Sensor positions (m) and directions; default :func:`default_sensors`.

    Returns
    -------
    ContactDrop
        The response (m, m/s, m/s²), the contact forces (N), flight times (s) and lifts (m).
    """
    settings = settings or DropSettings()
    options = options or ContactOptions()
    sensors = sensors if sensors is not None else default_sensors(model)
    wheels = wheel_input(model, condition, settings)
    mass, damping, stiffness, gravity, rows = _system(model, options)
    n, total = model.n_dof, mass.shape[0]
    kc = options.contact_stiffness_n_per_m
    all_rows = kc * rows.T @ rows

    def static(heights: np.ndarray) -> np.ndarray:
        return np.linalg.solve(stiffness + all_rows, gravity + kc * rows.T @ heights)

    before, after = static(wheels.initial_m), static(np.zeros(8))
    sub = max(1, math.ceil(settings.dt_s / options.max_step_s - 1e-9))
    dt = settings.dt_s / sub
    beta, gamma = 0.25, 0.5
    a0, a1, a2 = 1 / (beta * dt**2), gamma / (beta * dt), 1 / (beta * dt)
    a3, a4, a5 = 1 / (2 * beta) - 1, gamma / beta - 1, dt / 2 * (gamma / beta - 2)
    cc = options.contact_damping_n_s_per_m
    powers = 1 << np.arange(8)
    cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}

    def matrices(mask: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        # For a contact set: the effective inverse, the maps from the rail heights and
        # rates to the new state, and the damping matrix with the active contacts.
        if mask not in cache:
            active = ((mask >> np.arange(8)) & 1).astype(float)
            damp = damping + cc * (rows.T * active) @ rows
            inv = np.linalg.inv(stiffness + a0 * mass + a1 * damp + kc * (rows.T * active) @ rows)
            cache[mask] = (inv, inv @ (kc * rows.T * active), inv @ (cc * rows.T * active), damp)
        return cache[mask]

    x, v = before.copy(), np.zeros(total)
    acc = np.linalg.solve(
        mass, gravity + kc * rows.T @ wheels.initial_m - stiffness @ x - kc * rows.T @ (rows @ x)
    )
    n_out = wheels.time_s.size
    out_x = np.empty((n_out, total))
    out_v = np.empty((n_out, total))
    out_a = np.empty((n_out, total))
    forces = np.empty((n_out, 8))
    gaps = np.empty((n_out, 8))
    out_x[0], out_v[0], out_a[0] = x, v, acc
    forces[0] = kc * np.clip(wheels.initial_m - rows @ x, 0, None)
    gaps[0] = 0.0
    mask = 0xFF
    u, du = wheels.displacement_m, wheels.velocity_m_s
    mass_terms = (a0 * mass, a2 * mass, a3 * mass)
    for k in range(1, n_out):
        for j in range(1, sub + 1):
            frac = j / sub
            r = u[k - 1] + (u[k] - u[k - 1]) * frac
            dr = du[k - 1] + (du[k] - du[k - 1]) * frac
            inertia = mass_terms[0] @ x + mass_terms[1] @ v + mass_terms[2] @ acc
            state = a1 * x + a4 * v + a5 * acc
            for _ in range(12):
                inv, from_r, from_dr, damp = matrices(mask)
                x_new = inv @ (gravity + inertia + damp @ state) + from_r @ r + from_dr @ dr
                new_mask = int(powers @ (r - rows @ x_new > 0))
                if new_mask == mask:
                    break
                mask = new_mask
            acc_new = a0 * (x_new - x) - a2 * v - a3 * acc
            v = v + dt * ((1 - gamma) * acc + gamma * acc_new)
            x, acc = x_new, acc_new
        out_x[k], out_v[k], out_a[k] = x, v, acc
        penetration = u[k] - rows @ x
        rate = du[k] - rows @ v
        forces[k] = np.where(penetration > 0, np.clip(kc * penetration + cc * rate, 0, None), 0.0)
        gaps[k] = np.clip(-penetration, 0, None)

    step = settings.dt_s
    flight = np.zeros(8)
    lift = np.zeros(8)
    for w in range(8):
        start = 0.0 if not np.isfinite(wheels.drop_times_s[w]) else wheels.drop_times_s[w]
        after_drop = wheels.time_s > start
        off = (gaps[:, w] > 0) & after_drop
        # a dropping wheel's free fall before its first landing is part of the drop
        if np.isfinite(wheels.drop_times_s[w]):
            landed = np.flatnonzero((forces[:, w] > 0) & after_drop)
            if landed.size:
                off &= wheels.time_s > wheels.time_s[landed[0]]
        flight[w] = off.sum() * step
        lift[w] = float(gaps[off, w].max()) if off.any() else 0.0

    body = slice(0, n)
    sensor_rows = sensor_matrix(model, sensors)
    displacement = out_x[:, body] - after[body]
    response = DropResponse(
        condition=condition,
        settings=settings,
        time_s=wheels.time_s,
        displacement=displacement,
        velocity=out_v[:, body],
        acceleration=out_a[:, body],
        static_before=before[body],
        static_after=after[body],
        sensors=tuple(sensors),
        sensor_acceleration_m_s2=out_a[:, body] @ sensor_rows.T,
        sensor_displacement_m=displacement @ sensor_rows.T,
        wheels=wheels,
    )
    return ContactDrop(
        response=response,
        contact_force_n=forces,
        wheelset_displacement=out_x[:, n:] - after[n:],
        flight_time_s=flight,
        max_lift_m=lift,
        options=options,
    )


@dataclass(frozen=True)
class FrequencyShift:
    """Identified frequency of one motion type, linear model against contact model.

    Attributes
    ----------
    motion_type : str
    condition : str or None
    linear_fft_hz, contact_fft_hz : float or None
        Per-motion FFT damped-frequency estimates (Hz).
    fft_shift_percent : float or None
        ``100 (contact − linear) / linear``.
    linear_era_hz, contact_era_hz : float or None
        ERA damped frequencies (Hz).
    era_shift_percent : float or None
    """

    motion_type: str
    condition: str | None
    linear_fft_hz: float | None
    contact_fft_hz: float | None
    fft_shift_percent: float | None
    linear_era_hz: float | None
    contact_era_hz: float | None
    era_shift_percent: float | None


def frequency_shifts(linear_rows, contact_rows) -> list[FrequencyShift]:
    """Pair the per-motion rows of the linear and the contact study by motion type.

    Parameters
    ----------
    linear_rows : sequence of MotionRow
        Per-motion results of the linear drop study.
    contact_rows : sequence of MotionRow
        Per-motion results of the contact study.

    Returns
    -------
    list of FrequencyShift
        One per linear row: both FFT and ERA frequencies (Hz) and their shifts (%).
    """

    def shift(a: float | None, b: float | None) -> float | None:
        return None if a is None or b is None or a == 0 else 100 * (b - a) / a

    contact = {r.motion_type: r for r in contact_rows}
    out = []
    for row in linear_rows:
        other = contact.get(row.motion_type)
        c_fft = other.damped_frequency_hz if other else None
        c_era = other.era_frequency_hz if other else None
        out.append(
            FrequencyShift(
                row.motion_type,
                row.condition,
                row.damped_frequency_hz,
                c_fft,
                shift(row.damped_frequency_hz, c_fft),
                row.era_frequency_hz,
                c_era,
                shift(row.era_frequency_hz, c_era),
            )
        )
    return out
