"""Load-dependent suspension stiffness from physics: air springs, progressive rubber springs.

The bogie frame's boundary conditions change with the passenger load: the air springs
carry the carbody, so their pressure — and with it their stiffness — rises with load;
the primary rubber springs carry the carbody share plus the bogie's sprung mass and
stiffen progressively under that preload. This module turns a load condition (passengers
on board) into the stiffness (N/m) of each element at the frame's frequencies.

Conventions: SI units; x longitudinal, y lateral, z vertical (the springs' load axis);
pressures are gauge pressures (Pa) unless called absolute; a stiffness is the real part
of the dynamic stiffness at the evaluation frequency (the FE modal analysis is
undamped); the loss factor (imaginary / real part) is reported beside it.

Air spring (linearised polytropic gas, levelling valve holding the design height)
-------------------------------------------------------------------------------------
Gauge pressure ``p = F / A_e`` for the static load F (N) on effective area ``A_e`` (m²);
absolute ``p_a = p + p_atm``. Bag of volume ``V_b`` joined to an auxiliary reservoir
``V_r`` through an orifice/pipe, linearised as a first-order flow resistance with time
constant τ. For a vertical displacement x at circular frequency ω:

``k_z(ω) = n p_a A_e² / V_b · [1 - V_r / (V_b + V_r) / (1 + jωτ)] + p · dA_e/dz``

— the static limit ``n p_a A_e² / (V_b + V_r)`` (reservoir in play) and, above the
orifice's corner frequency ``1 / (2π τ)``, the bag alone ``n p_a A_e² / V_b``. The
effective-area term ``p · dA_e/dz`` (dA_e/dz in m²/m, positive when the area grows as the
spring is compressed) adds the stiffness of the changing piston area. The lateral
stiffness of the rolling lobe is proportional to the pressure: ``k_y = k_x = c_p · p +
k_0`` (c_p in N/m per Pa = m). The carbody share above the spring moves with it only at
low frequency: the spring works in series with that mass, ``k_eff = k (-m ω²) /
(k - m ω²)``, so at frame frequencies (m ω² ≫ k) the carbody is an inertial ground.

Progressive rubber spring
-------------------------
Axial force–deflection ``F = k_0 δ / (1 - δ / δ_max)`` (hardening as the rubber
approaches block), so the tangent stiffness at preload F is ``k_z(F) = (k_0 + F /
δ_max)² / k_0``. The shear (x, y) stiffness of a rubber joint rises less with its
preload: ``k_xy(F) = k_xy,0 · h^(2γ)``, ``h = 1 + F / (k_0 δ_max)`` (γ = 1 would be the
axial law). A dynamic-to-static stiffness ratio (filled rubber at tens of Hz) scales all
three.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "ATMOSPHERIC_PRESSURE_PA",
    "GRAVITY_M_S2",
    "AirSpring",
    "LoadCase",
    "RubberSpring",
    "SpringState",
]

#: Standard atmosphere (Pa).
ATMOSPHERIC_PRESSURE_PA = 101_325.0
#: Standard gravity (m/s²).
GRAVITY_M_S2 = 9.80665


@dataclass(frozen=True)
class LoadCase:
    """One passenger load condition of the car.

    Attributes
    ----------
    name : str
        ``AW0`` (tare) … ``AW3`` (crush).
    passengers : int
        Passengers on board.
    passenger_mass_kg : float
        Mass per passenger (kg).
    """

    name: str
    passengers: int
    passenger_mass_kg: float

    @property
    def payload_kg(self) -> float:
        """Passenger mass on board (kg)."""
        return self.passengers * self.passenger_mass_kg


@dataclass(frozen=True)
class SpringState:
    """Stiffness of one suspension element in one load condition.

    Attributes
    ----------
    stiffness_n_per_m : 3-tuple
        Real part of the dynamic stiffness in x, y, z (N/m) at the evaluation frequency.
    loss_factor : 3-tuple
        Imaginary / real part per direction (-).
    preload_n : float
        Static load carried (N).
    pressure_pa : float or None
        Gauge pressure (air springs, Pa).
    static_stiffness_n_per_m : 3-tuple
        Stiffness at 0 Hz (N/m), for comparison.
    """

    stiffness_n_per_m: tuple[float, float, float]
    loss_factor: tuple[float, float, float]
    preload_n: float
    pressure_pa: float | None
    static_stiffness_n_per_m: tuple[float, float, float]


@dataclass(frozen=True)
class AirSpring:
    """A secondary air spring with auxiliary reservoir.

    Attributes
    ----------
    effective_area_m2 : float
        Effective area A_e at the design height (m²).
    effective_area_slope_m : float
        dA_e/dz (m²/m), positive when A_e grows on compression.
    bag_volume_m3, reservoir_volume_m3 : float
        Volume of the bellows and of the auxiliary reservoir (m³).
    polytropic_exponent : float
        n: 1.4 adiabatic (fast), 1.0 isothermal (slow).
    orifice_time_constant_s : float
        τ of the linearised orifice/pipe between bag and reservoir (s).
    lateral_stiffness_per_pa_m : float
        c_p: lateral (and longitudinal) stiffness per Pa of gauge pressure (N/m/Pa = m).
    lateral_stiffness_at_zero_n_per_m : float
        k_0: lateral stiffness of the unpressurised spring (N/m).
    """

    effective_area_m2: float
    effective_area_slope_m: float
    bag_volume_m3: float
    reservoir_volume_m3: float
    polytropic_exponent: float
    orifice_time_constant_s: float
    lateral_stiffness_per_pa_m: float
    lateral_stiffness_at_zero_n_per_m: float

    def pressure_pa(self, load_n: float) -> float:
        """Return the gauge pressure that carries a load on the effective area.

        Parameters
        ----------
        load_n : float
            Vertical load on the spring (N, compression positive).

        Returns
        -------
        float
            Gauge pressure (Pa).
        """
        return load_n / self.effective_area_m2

    def vertical_stiffness(self, load_n: float, frequency_hz: float) -> complex:
        """Return the complex vertical stiffness at a frequency under a load.

        Parameters
        ----------
        load_n : float
            Vertical load (N, compression positive).
        frequency_hz : float
            Frequency (Hz); 0 gives the static stiffness.

        Returns
        -------
        complex
            Stiffness (N/m): real part the storage, imaginary part the loss stiffness.
        """
        p = self.pressure_pa(load_n)
        pa = p + ATMOSPHERIC_PRESSURE_PA
        vb, vr = self.bag_volume_m3, self.reservoir_volume_m3
        gas = self.polytropic_exponent * pa * self.effective_area_m2**2 / vb
        jwt = 1j * 2 * np.pi * frequency_hz * self.orifice_time_constant_s
        return gas * (1 - vr / (vb + vr) / (1 + jwt)) + p * self.effective_area_slope_m

    def lateral_stiffness(self, load_n: float) -> float:
        """Return the lateral (= longitudinal) stiffness under a load.

        Parameters
        ----------
        load_n : float
            Vertical load (N, compression positive).

        Returns
        -------
        float
            Stiffness (N/m).
        """
        return (
            self.lateral_stiffness_per_pa_m * self.pressure_pa(load_n)
            + self.lateral_stiffness_at_zero_n_per_m
        )

    def state(self, load_n: float, frequency_hz: float, carried_mass_kg: float) -> SpringState:
        """Return the spring's state at a frequency, in series with the mass it carries.

        Parameters
        ----------
        load_n : float
            Vertical load (N, compression positive).
        frequency_hz : float
            Frequency (Hz) of the evaluation.
        carried_mass_kg : float
            The mass above the spring (kg; the carbody share); 0 grounds it rigidly.

        Returns
        -------
        SpringState
            Stiffness x, y, z (N/m; z vertical), loss factors, preload (N) and pressure (Pa).
        """
        kz = self.vertical_stiffness(load_n, frequency_hz)
        kz0 = self.vertical_stiffness(load_n, 0.0).real
        ky = self.lateral_stiffness(load_n)
        k = np.array([ky, ky, kz], dtype=complex)
        k = _in_series_with_mass(k, carried_mass_kg, frequency_hz)
        return SpringState(
            stiffness_n_per_m=_triple(k.real),
            loss_factor=_triple(k.imag / k.real),
            preload_n=float(load_n),
            pressure_pa=float(self.pressure_pa(load_n)),
            static_stiffness_n_per_m=(float(ky), float(ky), float(kz0)),
        )


@dataclass(frozen=True)
class RubberSpring:
    """A progressive rubber spring (primary spring, rubber joint).

    Attributes
    ----------
    initial_stiffness_n_per_m : 3-tuple
        Static stiffness in x, y, z at zero preload (N/m); z is the load axis.
    limit_deflection_m : float
        δ_max of the hardening law (m).
    shear_exponent : float
        γ of the shear law ``k_xy = k_xy,0 h^(2γ)`` (-).
    dynamic_ratio : float
        Dynamic-to-static stiffness ratio at the frame's frequencies (-).
    loss_factor : float
        Loss factor of the rubber (-), reported only.
    """

    initial_stiffness_n_per_m: tuple[float, float, float]
    limit_deflection_m: float
    shear_exponent: float
    dynamic_ratio: float
    loss_factor: float = 0.1

    def hardening(self, load_n: float) -> float:
        """Return the hardening factor h = 1 + F / (k_0 δ_max); the axial stiffness grows as h².

        Parameters
        ----------
        load_n : float
            Axial load F (N, compression positive).

        Returns
        -------
        float
            The factor h (-).
        """
        return 1.0 + load_n / (self.initial_stiffness_n_per_m[2] * self.limit_deflection_m)

    def static_stiffness(self, load_n: float) -> tuple[float, float, float]:
        """Return the tangent static stiffness in x, y, z under a load.

        Parameters
        ----------
        load_n : float
            Axial (z) load (N, compression positive).

        Returns
        -------
        tuple of 3 float
            Stiffness x, y, z (N/m).
        """
        h = self.hardening(load_n)
        kx0, ky0, kz0 = self.initial_stiffness_n_per_m
        shear = h ** (2 * self.shear_exponent)
        return (kx0 * shear, ky0 * shear, kz0 * h * h)

    def deflection_m(self, load_n: float) -> float:
        """Return the static deflection under a load, δ = F / (k_0 + F / δ_max).

        Parameters
        ----------
        load_n : float
            Axial load F (N, compression positive).

        Returns
        -------
        float
            Deflection δ (m, compression positive).
        """
        kz0 = self.initial_stiffness_n_per_m[2]
        return load_n / (kz0 + load_n / self.limit_deflection_m)

    def state(self, load_n: float) -> SpringState:
        """Return the dynamic stiffness at the frame's frequencies under a load.

        Parameters
        ----------
        load_n : float
            Axial (z) load (N, compression positive).

        Returns
        -------
        SpringState
            Dynamic stiffness x, y, z (N/m), loss factor, preload (N); no pressure.
        """
        ks = self.static_stiffness(load_n)
        return SpringState(
            stiffness_n_per_m=_triple([self.dynamic_ratio * k for k in ks]),
            loss_factor=(self.loss_factor,) * 3,
            preload_n=float(load_n),
            pressure_pa=None,
            static_stiffness_n_per_m=_triple(ks),
        )


def _triple(values: Iterable[float]) -> tuple[float, float, float]:
    """Return three values (x, y, z) as a tuple of floats."""
    x, y, z = (float(v) for v in values)
    return (x, y, z)


def _in_series_with_mass(k: np.ndarray, mass_kg: float, frequency_hz: float) -> np.ndarray:
    """Stiffness (N/m) of a spring whose far end carries ``mass_kg`` (kg), seen from the
    near end at ``frequency_hz``: ``k (-m ω²) / (k - m ω²)``; ``k`` unchanged for no mass
    or 0 Hz (then the spring is grounded through a rigid support)."""
    if mass_kg <= 0 or frequency_hz <= 0:
        return k
    d = -mass_kg * (2 * np.pi * frequency_hz) ** 2
    return k * d / (k + d)
