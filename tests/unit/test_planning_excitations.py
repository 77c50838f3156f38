"""Excitation catalogue: frequencies from first principles (rolling circumference, gear
train kinematics, spatial wavelength)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from railmodal.errors import InputError
from railmodal.planning import (
    fixed_frequency,
    gear_mesh,
    motor_rotation,
    rail_corrugation,
    sleeper_passing,
    wheel_polygon,
    wheel_rotation,
    wheel_rotation_frequency_hz,
)


@given(st.floats(1.0, 400.0), st.floats(0.6, 1.3), st.integers(1, 40))
def test_polygon_order_is_order_times_revolutions_per_second(v_kmh, d_m, order):
    revolutions_per_s = (v_kmh * 1000 / 3600) / (math.pi * d_m)
    f = wheel_polygon([order]).frequencies_hz([v_kmh], [d_m])[0, 0, 0]
    assert f == pytest.approx(order * revolutions_per_s, rel=1e-12)
    assert wheel_rotation_frequency_hz(v_kmh, d_m) == pytest.approx(revolutions_per_s)


def test_default_orders_and_grid_shape():
    exc = wheel_polygon()
    assert exc.orders == tuple(range(1, 21))
    f = exc.frequencies_hz(np.linspace(0, 120, 7), [0.77, 0.84])
    assert f.shape == (20, 7, 2)
    assert np.all(f[:, :, 0] >= f[:, :, 1])  # a worn (smaller) wheel turns faster
    np.testing.assert_allclose(exc.hz_per_kmh([0.84])[:, 0] * 100, f[:, -1, 1] * 100 / 120)


def test_gear_mesh_equals_wheel_gear_teeth_times_wheel_rotation():
    # pinion 17 teeth, wheel gear 107 teeth: ratio 107/17
    mesh = gear_mesh(107 / 17, 17, orders=[1, 2])
    f_wheel = wheel_rotation_frequency_hz(80.0, 0.84)
    f = mesh.frequencies_hz([80.0], [0.84])[:, 0, 0]
    np.testing.assert_allclose(f, [107 * f_wheel, 214 * f_wheel])
    motor = motor_rotation(107 / 17, orders=[1])
    assert motor.frequencies_hz([80.0], [0.84])[0, 0, 0] == pytest.approx(107 / 17 * f_wheel)


def test_spatial_sources_do_not_depend_on_diameter():
    corr = rail_corrugation(0.05)
    f = corr.frequencies_hz([100.0], [0.77, 0.84])[0, 0]
    np.testing.assert_allclose(f, [100 / 3.6 / 0.05] * 2)
    assert f[0] == pytest.approx(555.5556, rel=1e-6)
    sleeper = sleeper_passing(0.6, orders=[1, 2])
    np.testing.assert_allclose(sleeper.frequencies_hz([90.0], [0.84])[:, 0, 0], [41.6667, 83.3333],
                               rtol=1e-5)
    assert not corr.depends_on_diameter and wheel_rotation().depends_on_diameter


def test_fixed_source_is_flat():
    src = fixed_frequency(300.0, orders=[1, 2])
    f = src.frequencies_hz([0.0, 50.0, 120.0], [0.84])
    np.testing.assert_allclose(f[:, :, 0], [[300.0] * 3, [600.0] * 3])
    np.testing.assert_array_equal(src.hz_per_kmh([0.84]), 0.0)


@pytest.mark.parametrize("make", [
    lambda: wheel_polygon([0, 1]),
    lambda: gear_mesh(-2.0, 17),
    lambda: gear_mesh(6.0, 0),
    lambda: rail_corrugation(0.0),
    lambda: sleeper_passing(-0.6),
    lambda: fixed_frequency(float("nan")),
])
def test_bad_parameters(make):
    with pytest.raises(InputError):
        make()
