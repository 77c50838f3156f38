"""Suspension physics (railmodal.fem.suspension) against closed-form limits and
numerical derivatives of the force laws."""

from __future__ import annotations

import numpy as np
import pytest

from railmodal.fem.suspension import ATMOSPHERIC_PRESSURE_PA, AirSpring, RubberSpring

AIR = AirSpring(effective_area_m2=0.2, effective_area_slope_m=0.05, bag_volume_m3=0.055,
                reservoir_volume_m3=0.08, polytropic_exponent=1.4,
                orifice_time_constant_s=0.05, lateral_stiffness_per_pa_m=0.4,
                lateral_stiffness_at_zero_n_per_m=0.0)


def test_air_spring_limits_are_the_gas_law_with_and_without_the_reservoir():
    load = 63_765.0
    p = load / 0.2
    pa = p + ATMOSPHERIC_PRESSURE_PA
    static = 1.4 * pa * 0.2**2 / (0.055 + 0.08) + p * 0.05
    bag = 1.4 * pa * 0.2**2 / 0.055 + p * 0.05
    assert AIR.vertical_stiffness(load, 0.0).real == pytest.approx(static, rel=1e-12)
    assert AIR.vertical_stiffness(load, 1e4).real == pytest.approx(bag, rel=1e-6)
    # a finite-difference check of the gas law: compress the bag alone by dx adiabatically
    dx = 1e-7
    v = 0.055
    p2 = pa * (v / (v - 0.2 * dx)) ** 1.4
    k_fd = (p2 - pa) * 0.2 / dx + p * 0.05
    assert k_fd == pytest.approx(bag, rel=1e-5)
    # the orifice's loss modulus peaks at ωτ = 1 and the gas part's loss factor at
    # ωτ = sqrt(V_bag / V_total) (the two-volume model)
    f = np.logspace(-1, 2, 4000)
    k = np.array([AIR.vertical_stiffness(load, fi) for fi in f]) - p * 0.05
    assert f[np.argmax(k.imag)] == pytest.approx(1 / (2 * np.pi * 0.05), rel=0.01)
    assert f[np.argmax(k.imag / k.real)] == pytest.approx(
        np.sqrt(0.055 / 0.135) / (2 * np.pi * 0.05), rel=0.01)


def test_air_spring_stiffens_with_the_carried_load():
    aw0, aw3 = AIR.state(63_765.0, 45.0, 6500.0), AIR.state(116_000.0, 45.0, 11_830.0)
    assert aw3.pressure_pa / aw0.pressure_pa == pytest.approx(116_000 / 63_765)
    assert all(b > a for a, b in zip(aw0.stiffness_n_per_m, aw3.stiffness_n_per_m,
                                     strict=True))
    # at 45 Hz the carbody share is an inertial ground: within 0.2 % of the bare spring
    bare = AIR.vertical_stiffness(63_765.0, 45.0).real
    assert aw0.stiffness_n_per_m[2] == pytest.approx(bare, rel=2e-3)


def test_rubber_tangent_stiffness_is_the_derivative_of_its_force_law():
    r = RubberSpring((5e6, 2.5e6, 0.6e6), limit_deflection_m=0.15, shear_exponent=0.5,
                     dynamic_ratio=1.3)
    load = 38_000.0
    d = r.deflection_m(load)
    k0, dmax = 0.6e6, 0.15
    force = lambda x: k0 * x / (1 - x / dmax)  # noqa: E731
    assert force(d) == pytest.approx(load, rel=1e-12)
    h = 1e-8
    k_fd = (force(d + h) - force(d - h)) / (2 * h)
    assert r.static_stiffness(load)[2] == pytest.approx(k_fd, rel=1e-6)
    assert r.state(load).stiffness_n_per_m[2] == pytest.approx(1.3 * k_fd, rel=1e-6)
    # shear grows as the square root of the axial stiffness for γ = 1/2
    ratio = r.static_stiffness(load)[2] / k0
    assert r.static_stiffness(load)[0] == pytest.approx(5e6 * np.sqrt(ratio), rel=1e-12)
