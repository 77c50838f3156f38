"""Drop tests and the motion-mode energy method against exact and analytic truths."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.dynamics import exact_response
from railmodal.errors import InputError
from railmodal.vehicle.droptest import (
    CONDITIONS,
    DropSettings,
    default_sensors,
    resolve_conditions,
    simulate_drop,
    wheel_input,
)
from railmodal.vehicle.energy import modal_contributions, motion_mode_energy
from railmodal.vehicle.model import build_vehicle_model
from railmodal.vehicle.modes import vehicle_modes
from railmodal.vehicle.params import VehicleParameters
from railmodal.vehicle.presets import load_preset, preset_data


@pytest.fixture(scope="module")
def metro():
    model = build_vehicle_model(load_preset("metro"))
    return model, vehicle_modes(model)


def test_conditions_wheel_sets():
    assert CONDITIONS["a"].wheels == tuple(range(8))
    assert CONDITIONS["b"].wheels == (0, 1)
    assert CONDITIONS["c"].wheels == (0, 1, 2, 3)
    assert CONDITIONS["d"].wheels == (1, 3, 5, 7)
    assert [c.name for c in resolve_conditions("all")] == ["a", "b", "c", "d"]
    assert resolve_conditions("axle1.left,axle3.left")[0].wheels == (0, 4)
    with pytest.raises(InputError, match="condition"):
        resolve_conditions("e")


def test_profiles_and_timing(metro):
    model, _ = metro
    h, g = 0.02, model.parameters.gravity_m_s2
    free = wheel_input(model, CONDITIONS["a"],
                       DropSettings(profile="freefall", duration_s=1, dt_s=1e-3))
    landed = np.flatnonzero(free.displacement_m[:, 0] == 0)[0] * 1e-3
    assert landed == pytest.approx(np.sqrt(2 * h / g), abs=1.01e-3)
    i = 30  # 30 ms into the fall
    assert free.displacement_m[i, 0] == pytest.approx(h - 0.5 * g * 0.03**2)
    assert free.velocity_m_s[i, 0] == pytest.approx(-g * 0.03)
    seq = wheel_input(model, CONDITIONS["c"],
                      DropSettings(timing="sequential", speed_kmh=3.6, duration_s=5))
    wheelbase = 2 * model.parameters.geometry.semi_wheelbase_m
    assert seq.drop_times_s[2] - seq.drop_times_s[0] == pytest.approx(wheelbase / 1.0)
    assert np.isnan(seq.drop_times_s[4])
    ramp = wheel_input(model, CONDITIONS["b"],
                       DropSettings(profile="ramp", speed_kmh=3.6, dt_s=1e-3))
    assert ramp.velocity_m_s[10, 0] == pytest.approx(-1.0 / 20)


def test_drop_response_starts_at_static_state_and_decays(metro):
    model, _ = metro
    response = simulate_drop(model, CONDITIONS["a"], DropSettings(duration_s=12))
    before = model.static_equilibrium(np.full(8, 0.02))
    np.testing.assert_allclose(response.static_before, before)
    np.testing.assert_allclose(response.displacement[0], before - model.static_equilibrium())
    # Everything rises by the 20 mm step at first: the drop lowers the vehicle by h.
    assert response.displacement[0, 0] == pytest.approx(0.02, rel=1e-9)
    assert np.abs(response.displacement[-1]).max() < 1e-4 * 0.02
    # Initial acceleration from the equation of motion, not zero: bogies accelerate down.
    assert response.acceleration[0, model.dof_index("front_bogie.bounce")] < -1.0
    # Symmetric vehicle minus equipment offset: no roll in condition (a).
    roll = [model.dof_index(n) for n in ("carbody.roll", "front_bogie.roll", "equipment.roll")]
    assert np.abs(response.displacement[:, roll]).max() < 1e-12
    # default layout: 10 carbody, 4 per bogie frame, 4 on the equipment
    assert response.sensor_acceleration_m_s2.shape == (response.time_s.size, 22)


def test_wilson_theta_drop_agrees_with_exact_reference(metro):
    model, _ = metro
    cfg = DropSettings(duration_s=3.0, dt_s=1e-3)
    wilson = simulate_drop(model, CONDITIONS["d"], cfg)
    exact = simulate_drop(model, CONDITIONS["d"], DropSettings(duration_s=3.0, dt_s=1e-3,
                                                               integrator="exact"))
    # Δt/T ≤ 0.014 for the 13.5 Hz equipment mode: period error ≲ 0.1 %, so the
    # displacement histories agree to a small fraction of the drop height.
    error = np.abs(wilson.displacement - exact.displacement).max()
    assert error < 0.005 * 0.02
    # The exact reference itself against an independent call of the same discretization
    force = exact.wheels.displacement_m @ model.wheel_stiffness.T
    again = exact_response(model.mass, model.damping, model.stiffness, force, 1e-3,
                           u0=exact.displacement[0], input_hold="zero-order")
    np.testing.assert_allclose(again.displacement, exact.displacement, atol=1e-12)


@pytest.mark.parametrize("name", ["a", "b", "c", "d"])
def test_mem_reconstructs_state_and_energies_of_the_contributions(metro, name):
    model, modes = metro
    response = simulate_drop(model, CONDITIONS[name], DropSettings(duration_s=4.0))
    state = np.concatenate([response.displacement.T, response.velocity.T])
    parts = modal_contributions(modes, state)
    np.testing.assert_allclose(parts.sum(axis=0), state, atol=1e-12 * np.abs(state).max() + 1e-15)
    energy = motion_mode_energy(
        model, modes, response.time_s, response.displacement, response.velocity
    )
    # E_i = ½ x_iᵀ blkdiag(K, M) x_i of each contribution x_i, formed here directly; the module
    # evaluates it in closed form from the modal coordinates without forming x_i.
    n = model.n_dof
    direct = 0.5 * (
        np.einsum("mit,ij,mjt->mt", parts[:, :n], model.stiffness, parts[:, :n])
        + np.einsum("mit,ij,mjt->mt", parts[:, n:], model.mass, parts[:, n:])
    )
    np.testing.assert_allclose(energy.energy_j, direct, rtol=1e-7, atol=1e-9 * direct.max())
    t = response.time_s
    for lo, hi in ((None, 0.5), (0.5, None), (None, None)):
        inside = (t >= (-np.inf if lo is None else lo)) & (t <= (np.inf if hi is None else hi))
        integral = np.trapezoid(direct[:, inside], t[inside], axis=1)
        np.testing.assert_allclose(
            energy.window_shares(lo, hi), integral / integral.sum(), rtol=1e-7, atol=1e-12
        )


def test_mem_single_mode_free_vibration_is_all_in_that_mode(metro):
    """Start the model in one eigenvector: all energy stays in that mode, and equals the
    exact mechanical energy 2·Re(...) of the conjugate pair."""
    model, modes = metro
    n = model.n_dof
    k = modes.state_indices[2][0]
    x0 = 2 * np.real(modes.eigenvectors[:, k] * 1e-3)
    response = exact_response(model.mass, model.damping, model.stiffness, None, 1e-3,
                              u0=x0[:n], v0=x0[n:], n_steps=2000)
    energy = motion_mode_energy(model, modes, response.time_s, response.displacement,
                                response.velocity)
    np.testing.assert_allclose(energy.ratio[2], 1.0, atol=1e-9)
    np.testing.assert_allclose(energy.energy_j[2], energy.total_energy_j, rtol=1e-8)


def test_condition_a_is_carbody_bounce_dominated(metro):
    model, modes = metro
    response = simulate_drop(model, CONDITIONS["a"])
    energy = motion_mode_energy(model, modes, response.time_s, response.displacement,
                                response.velocity)
    after = energy.window_shares(0.5, None)
    assert energy.labels[int(np.argmax(after))] == "carbody bounce"
    assert after[energy.labels.index("carbody bounce")] > 0.9


def test_mem_without_static_offset_removal_would_leak(metro):
    """The static offset must be removed: feeding q (not q - q_st) changes the shares."""
    model, modes = metro
    response = simulate_drop(model, CONDITIONS["b"], DropSettings(duration_s=3))
    raw = response.displacement + response.static_after
    good = motion_mode_energy(model, modes, response.time_s, response.displacement,
                              response.velocity).window_shares(1.0, None)
    bad = motion_mode_energy(model, modes, response.time_s, raw,
                             response.velocity).window_shares(1.0, None)
    assert np.abs(good - bad).max() > 0.05


@settings(max_examples=10, deadline=None)
@given(height=st.floats(0.001, 0.05), xe=st.floats(-3, 3))
def test_response_is_linear_in_drop_height(height, xe):
    data = preset_data("manchester-1")
    data["equipment"]["position_x_m"] = xe
    model = build_vehicle_model(VehicleParameters.model_validate(data))
    base = simulate_drop(model, CONDITIONS["b"], DropSettings(height_m=0.01, duration_s=1))
    scaled = simulate_drop(model, CONDITIONS["b"], DropSettings(height_m=height, duration_s=1))
    np.testing.assert_allclose(scaled.displacement, base.displacement * height / 0.01,
                               rtol=1e-9, atol=1e-15)


def test_default_sensors_layout(metro):
    model, _ = metro
    sensors = default_sensors(model)
    assert sum(s.body == "carbody" for s in sensors) == 10
    assert {s.body for s in sensors} == {"carbody", "front_bogie", "rear_bogie", "equipment"}


def test_bad_settings_rejected():
    with pytest.raises(InputError, match="height_m"):
        DropSettings(height_m=-0.01)
    with pytest.raises(InputError, match="dt_s"):
        DropSettings(dt_s=0)
    with pytest.raises(InputError, match="profile"):
        DropSettings(profile="bump")  # type: ignore[arg-type]
