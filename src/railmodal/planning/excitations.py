"""Service excitations of a railway vehicle whose frequencies sweep with speed.

Every excitation is a family of *orders* (harmonics) ``k`` of a base frequency that is
proportional to the running speed ``v`` (km/h), and for wheel-borne sources inversely
proportional to the wheel diameter ``D`` (m):

==================  ==========================================  ============================
kind                base frequency (order 1), Hz                 paper / physics
==================  ==========================================  ============================
wheel_polygon       v / (3.6 π D)                                Eq. 15: f_i = v r_i/(3.6πD)
wheel_rotation      v / (3.6 π D)                                unbalance, eccentricity
motor_rotation      i_g · v / (3.6 π D)                          motor shaft, gear ratio i_g
gear_mesh           z_p · i_g · v / (3.6 π D)                    pinion teeth z_p
rail_corrugation    v / (3.6 · λ_c)                              wavelength λ_c (m)
sleeper_passing     v / (3.6 · a)                                sleeper spacing a (m)
fixed               f_0                                          speed-independent source
==================  ==========================================  ============================

``v / 3.6`` converts km/h to m/s; ``π D`` is the rolling circumference (m). The gear ratio
``i_g`` is motor speed over wheel speed (> 1 for a reduction gearbox), so the gear-mesh
frequency ``z_p · i_g · f_wheel`` equals the wheel-gear tooth count times the wheel
rotation frequency.

Frequencies are evaluated on a grid as arrays of shape
``(n_orders, n_speeds, n_diameters)`` (orders in the order given, speeds and diameters in
the order given).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from railmodal.errors import InputError

__all__ = [
    "EXCITATION_KINDS",
    "Excitation",
    "fixed_frequency",
    "gear_mesh",
    "motor_rotation",
    "rail_corrugation",
    "sleeper_passing",
    "wheel_polygon",
    "wheel_rotation",
    "wheel_rotation_frequency_hz",
]

ExcitationKind = Literal[
    "wheel_polygon",
    "wheel_rotation",
    "motor_rotation",
    "gear_mesh",
    "rail_corrugation",
    "sleeper_passing",
    "fixed",
]
EXCITATION_KINDS: tuple[str, ...] = (
    "wheel_polygon",
    "wheel_rotation",
    "motor_rotation",
    "gear_mesh",
    "rail_corrugation",
    "sleeper_passing",
    "fixed",
)

_KMH_TO_MS = 1.0 / 3.6


def wheel_rotation_frequency_hz(speed_kmh, diameter_m):
    """Return the wheel rotation frequency ``v / (3.6 π D)`` (Eq. 15 with r = 1).

    Parameters
    ----------
    speed_kmh : array_like
        Running speed (km/h, ≥ 0).
    diameter_m : array_like
        Wheel rolling diameter (m, > 0); broadcast against ``speed_kmh``.

    Returns
    -------
    numpy.ndarray
        Frequency in Hz, the broadcast shape of the two arguments.
    """
    return (
        np.asarray(speed_kmh, dtype=float)
        * _KMH_TO_MS
        / (math.pi * np.asarray(diameter_m, dtype=float))
    )


@dataclass(frozen=True)
class Excitation:
    """One excitation source: orders of a speed-proportional base frequency.

    The base (order-1) frequency is
    ``coefficient_hz · (v / 1 km/h)^speed_power · (1 m / D)^diameter_power`` with the
    powers 0 or 1, as listed in the module table. Build instances with the factory
    functions (:func:`wheel_polygon`, :func:`gear_mesh`, ...).

    Attributes
    ----------
    name : str
        Name shown in tables, e.g. ``"wheel polygon"``.
    kind : str
        One of :data:`EXCITATION_KINDS`.
    orders : tuple of int
        Harmonic numbers (polygon orders r for ``wheel_polygon``), each ≥ 1.
    coefficient_hz : float
        Base-frequency coefficient in Hz per (km/h)^speed_power per (1/m)^diameter_power.
    speed_power : int
        1 if the frequency is proportional to speed, 0 if fixed.
    diameter_power : int
        1 if the frequency is inversely proportional to the wheel diameter, else 0.
    parameters : dict
        The physical parameters that produced ``coefficient_hz`` (names carry units).
    """

    name: str
    kind: str
    orders: tuple[int, ...]
    coefficient_hz: float
    speed_power: int = 1
    diameter_power: int = 1
    parameters: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        orders = tuple(int(k) for k in self.orders)
        if not orders or min(orders) < 1:
            raise InputError(
                f"orders must be integers ≥ 1, got {list(self.orders)!r}",
                field=f"excitations.{self.name}.orders",
            )
        object.__setattr__(self, "orders", orders)
        if not (math.isfinite(self.coefficient_hz) and self.coefficient_hz > 0):
            raise InputError(
                f"base frequency coefficient must be > 0, got {self.coefficient_hz!r}",
                field=f"excitations.{self.name}",
            )

    @property
    def depends_on_diameter(self) -> bool:
        """True if the frequency scales with 1 / wheel diameter."""
        return self.diameter_power == 1

    def frequencies_hz(self, speed_kmh, diameter_m) -> np.ndarray:
        """Excitation frequencies on a grid.

        Parameters
        ----------
        speed_kmh : array_like
            Speeds (km/h), shape ``(n_speeds,)``.
        diameter_m : array_like
            Wheel diameters (m), shape ``(n_diameters,)``.

        Returns
        -------
        numpy.ndarray
            Frequencies (Hz), shape ``(n_orders, n_speeds, n_diameters)``.
        """
        v = np.atleast_1d(np.asarray(speed_kmh, dtype=float))
        d = np.atleast_1d(np.asarray(diameter_m, dtype=float))
        k = np.asarray(self.orders, dtype=float)
        return (
            self.coefficient_hz
            * k[:, None, None]
            * (v[None, :, None] ** self.speed_power)
            / (d[None, None, :] ** self.diameter_power)
        )

    def hz_per_kmh(self, diameter_m) -> np.ndarray:
        """Return the slope df/dv of each order.

        Zero for a fixed-frequency source.

        Parameters
        ----------
        diameter_m : array_like
            Wheel rolling diameters in m.

        Returns
        -------
        numpy.ndarray
            Hz per km/h, shape ``(n_orders, n_diameters)``.
        """
        d = np.atleast_1d(np.asarray(diameter_m, dtype=float))
        if self.speed_power == 0:
            return np.zeros((len(self.orders), d.size))
        k = np.asarray(self.orders, dtype=float)
        return self.coefficient_hz * k[:, None] / d[None, :] ** self.diameter_power

    def to_dict(self) -> dict:
        """Return a JSON-serialisable description.

        Returns
        -------
        dict
            Name, kind, orders and the source's parameters (e.g. gear_ratio).
        """
        return {
            "name": self.name,
            "kind": self.kind,
            "orders": list(self.orders),
            **self.parameters,
        }


def _orders(orders: Sequence[int] | None, default: Sequence[int]) -> tuple[int, ...]:
    return tuple(default if orders is None else orders)


def _positive(value: float, name: str, where: str) -> float:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise InputError(f"must be a number > 0, got {value!r}", field=f"{where}.{name}")
    return float(value)


def wheel_polygon(orders: Sequence[int] | None = None, name: str = "wheel polygon"):
    """Build the wheel out-of-roundness (polygon) source, ``f_r = r·v / (3.6 π D)`` (Eq. 15).

    Parameters
    ----------
    orders : sequence of int, optional
        Polygon orders r (default 1…20).
    name : str
        Display name.

    Returns
    -------
    Excitation
        The source, its base frequency in Hz per the formula above.
    """
    return Excitation(
        name, "wheel_polygon", _orders(orders, range(1, 21)), 1.0 / (3.6 * math.pi), 1, 1, {}
    )


def wheel_rotation(orders: Sequence[int] | None = None, name: str = "wheel rotation"):
    """Build the wheel-rotation source (unbalance, eccentricity), ``k·v/(3.6 π D)``.

    Parameters
    ----------
    orders : sequence of int, optional
        Harmonics (default 1).
    name : str
        Display name.

    Returns
    -------
    Excitation
        The source, its base frequency in Hz per the formula above.
    """
    return Excitation(
        name, "wheel_rotation", _orders(orders, (1,)), 1.0 / (3.6 * math.pi), 1, 1, {}
    )


def motor_rotation(
    gear_ratio: float, orders: Sequence[int] | None = None, name: str = "motor rotation"
):
    """Build the traction-motor shaft-rotation source, ``k · i_g · v / (3.6 π D)``.

    Parameters
    ----------
    gear_ratio : float
        Motor speed over wheel speed, i_g (dimensionless, > 0).
    orders : sequence of int, optional
        Harmonics (default 1, 2).
    name : str
        Display name.

    Returns
    -------
    Excitation
        The source, its base frequency in Hz per the formula above.
    """
    ratio = _positive(gear_ratio, "gear_ratio", name)
    return Excitation(
        name,
        "motor_rotation",
        _orders(orders, (1, 2)),
        ratio / (3.6 * math.pi),
        1,
        1,
        {"gear_ratio": ratio},
    )


def gear_mesh(
    gear_ratio: float,
    pinion_teeth: int,
    orders: Sequence[int] | None = None,
    name: str = "gear mesh",
):
    """Build the gear-mesh source and harmonics, ``k · z_p · i_g · v / (3.6 π D)``.

    Parameters
    ----------
    gear_ratio : float
        Motor (pinion) speed over wheel speed, i_g (dimensionless, > 0).
    pinion_teeth : int
        Tooth count z_p of the pinion on the motor shaft (≥ 1).
    orders : sequence of int, optional
        Mesh harmonics (default 1, 2).
    name : str
        Display name.

    Returns
    -------
    Excitation
        The source, its base frequency in Hz per the formula above.
    """
    ratio = _positive(gear_ratio, "gear_ratio", name)
    if not (isinstance(pinion_teeth, int) and pinion_teeth >= 1):
        raise InputError(
            f"must be an integer ≥ 1, got {pinion_teeth!r}", field=f"{name}.pinion_teeth"
        )
    return Excitation(
        name,
        "gear_mesh",
        _orders(orders, (1, 2)),
        pinion_teeth * ratio / (3.6 * math.pi),
        1,
        1,
        {"gear_ratio": ratio, "pinion_teeth": pinion_teeth},
    )


def rail_corrugation(
    wavelength_m: float, orders: Sequence[int] | None = None, name: str | None = None
):
    """Build the rail-corrugation source of one wavelength, ``k · v / (3.6 λ_c)``.

    Parameters
    ----------
    wavelength_m : float
        Corrugation wavelength λ_c (m, > 0), typically 0.03–0.3 m.
    orders : sequence of int, optional
        Harmonics (default 1).
    name : str, optional
        Display name (default ``"rail corrugation <λ> m"``).

    Returns
    -------
    Excitation
        The source, its base frequency in Hz per the formula above.
    """
    label = name or f"rail corrugation {wavelength_m:g} m"
    wavelength = _positive(wavelength_m, "wavelength_m", label)
    return Excitation(
        label,
        "rail_corrugation",
        _orders(orders, (1,)),
        1.0 / (3.6 * wavelength),
        1,
        0,
        {"wavelength_m": wavelength},
    )


def sleeper_passing(
    spacing_m: float = 0.6, orders: Sequence[int] | None = None, name: str = "sleeper passing"
):
    """Build the sleeper (support) passing source, ``k · v / (3.6 a)``.

    Parameters
    ----------
    spacing_m : float
        Sleeper spacing a (m, > 0), default 0.6 m.
    orders : sequence of int, optional
        Harmonics (default 1, 2).
    name : str
        Display name.

    Returns
    -------
    Excitation
        The source, its base frequency in Hz per the formula above.
    """
    spacing = _positive(spacing_m, "spacing_m", name)
    return Excitation(
        name,
        "sleeper_passing",
        _orders(orders, (1, 2)),
        1.0 / (3.6 * spacing),
        1,
        0,
        {"spacing_m": spacing},
    )


def fixed_frequency(frequency_hz: float, orders: Sequence[int] | None = None, name: str = "fixed"):
    """Build a speed-independent source (converter, compressor, ...) with harmonics.

    Parameters
    ----------
    frequency_hz : float
        Fundamental frequency (Hz, > 0).
    orders : sequence of int, optional
        Harmonics (default 1).
    name : str
        Display name.

    Returns
    -------
    Excitation
        The source, its base frequency in Hz per the formula above.
    """
    f0 = _positive(frequency_hz, "frequency_hz", name)
    return Excitation(name, "fixed", _orders(orders, (1,)), f0, 0, 0, {"frequency_hz": f0})
