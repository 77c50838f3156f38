"""ERA free-decay identification against known poles: synthetic damped-sinusoid sums and
the simulated free decay of a damped multi-body system (exact discrete-time response,
truth from the eigenvalues of its state matrix)."""

from __future__ import annotations

import itertools
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from railmodal.dynamics import exact_response
from railmodal.errors import InputError
from railmodal.identify import compare_with_reference, era_free_decay, identify_free_decay
from railmodal.modal import Mode, ModeSet, mac_matrix


def damped_sinusoids(modes, n_channels=10, rate=1000.0, duration=10.0, noise=0.0, seed=0):
    """Channels × samples sum of ``Re(shape · e^{s t})`` and the true complex shapes."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(duration * rate)) / rate
    data = np.zeros((n_channels, t.size))
    shapes = []
    for damped_hz, zeta, amplitude in modes:
        wd = 2 * math.pi * damped_hz
        pole = complex(-zeta * wd / math.sqrt(1 - zeta**2), wd)
        shape = amplitude * rng.standard_normal(n_channels) * np.exp(
            1j * (rng.uniform(0, 2 * math.pi) + 0.05 * rng.standard_normal(n_channels))
        )
        data += np.real(np.outer(shape, np.exp(pole * t)))
        shapes.append(shape)
    rms = np.sqrt(np.mean(data**2, axis=1, keepdims=True))
    data += noise * rms * rng.standard_normal(data.shape)
    return data, rate, np.column_stack(shapes)


def assert_identified(result_modes, modes, f_tol=0.005, zeta_tol=0.10):
    found = result_modes.damped_frequencies_hz
    for damped_hz, zeta, _ in modes:
        assert found.size, "no mode identified"
        index = int(np.argmin(np.abs(found - damped_hz)))
        mode = result_modes[index]
        assert abs(mode.damped_frequency_hz / damped_hz - 1) < f_tol, (damped_hz, mode)
        assert abs(mode.damping_ratio / zeta - 1) < zeta_tol, (zeta, mode)


MAX_EXAMPLES = int(os.environ.get("RAILMODAL_HYPOTHESIS_EXAMPLES", "12"))
VEHICLE_LIKE = [(0.9, 0.25, 0.1), (1.2, 0.1, 0.1), (1.4, 0.2, 0.1), (7.0, 0.08, 1.0),
                (9.0, 0.1, 1.0), (11.0, 0.05, 0.5), (13.0, 0.06, 0.5)]


@pytest.mark.parametrize("noise", [0.0, 0.01, 0.05])
def test_vehicle_like_modes_with_heavy_damping_are_identified(noise):
    data, rate, _ = damped_sinusoids(VEHICLE_LIKE, n_channels=13, noise=noise, seed=2)
    result = era_free_decay(data, rate, fmax_hz=20.0)
    assert len(result.modes) == len(VEHICLE_LIKE)
    assert_identified(result.modes, VEHICLE_LIKE)


def test_weak_low_frequency_modes_next_to_strong_bogie_modes():
    # 1 Hz carbody modes 20× weaker than the 8–12 Hz modes in acceleration
    modes = [(1.0, 0.2, 0.05), (1.3, 0.15, 0.05), (8.0, 0.05, 1.0), (10.0, 0.1, 1.0),
             (12.5, 0.03, 0.5)]
    for seed in range(3):
        data, rate, _ = damped_sinusoids(modes, n_channels=13, noise=0.01, seed=seed)
        result = era_free_decay(data, rate, fmax_hz=20.0)
        assert_identified(result.modes, modes)
    # a single band (no cascade) may miss them; the default sub-bands do not
    assert result.settings["bands_hz"][0][1] < 3.0


def test_close_heavily_damped_modes_and_shapes():
    modes = [(1.0, 0.2, 1.0), (1.05, 0.2, 1.0), (10.0, 0.05, 1.0), (10.3, 0.05, 1.0)]
    data, rate, shapes = damped_sinusoids(modes, noise=0.0, seed=1)
    result = era_free_decay(data, rate, fmax_hz=20.0)
    assert_identified(result.modes, modes, f_tol=1e-4, zeta_tol=1e-3)
    mac = mac_matrix(result.modes.shapes, shapes)
    assert np.all(mac.diagonal() > 0.999)
    # the shape is the residue: same scale and phase as the synthetic one
    np.testing.assert_allclose(result.modes.shapes, shapes, rtol=1e-3, atol=1e-6)


@st.composite
def mode_sets(draw):
    count = draw(st.integers(1, 4))
    frequencies = sorted(draw(st.lists(st.floats(0.8, 14.0), min_size=count, max_size=count)))
    for a, b in itertools.pairwise(frequencies):
        if b / a < 1.15:
            frequencies = [frequencies[0]]
            break
    return [
        (f, draw(st.floats(0.01, 0.3)), draw(st.floats(0.3, 1.0)))
        for f in frequencies
    ], draw(st.integers(0, 1000))


@given(mode_sets())
@settings(max_examples=MAX_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_random_mode_sets_are_recovered_within_the_issue_bar(case):
    modes, seed = case
    data, rate, _ = damped_sinusoids(modes, n_channels=8, noise=0.01, seed=seed)
    result = era_free_decay(data, rate, fmax_hz=20.0)
    assert_identified(result.modes, modes)
    assert len(result.modes) == len(modes)  # and nothing spurious


def _vehicle_bounce_model():
    """Carbody, two bogie frames and an equipment box in bounce (kg, N/m, N·s/m)."""
    mass = np.diag([32000.0, 2615.0, 2615.0, 2000.0])
    k2, c2 = 2 * 0.43e6, 2 * 20e3  # secondary per bogie
    k1, c1 = 4 * 1.22e6, 4 * 4e3  # primary per bogie
    ke, ce = 7.9e6, 12.5e3  # equipment mounts (about 10 Hz)
    stiffness = np.array([
        [2 * k2 + ke, -k2, -k2, -ke],
        [-k2, k1 + k2, 0, 0],
        [-k2, 0, k1 + k2, 0],
        [-ke, 0, 0, ke],
    ])
    damping = np.array([
        [2 * c2 + ce, -c2, -c2, -ce],
        [-c2, c1 + c2, 0, 0],
        [-c2, 0, c1 + c2, 0],
        [-ce, 0, 0, ce],
    ])
    return mass, damping, stiffness


def _eigen_modes(mass, damping, stiffness):
    n = mass.shape[0]
    state = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]])
    poles = np.linalg.eigvals(state)
    poles = poles[poles.imag > 0]
    return sorted(poles, key=lambda p: p.imag)


def test_simulated_free_decay_of_a_damped_vehicle_bounce_model():
    mass, damping, stiffness = _vehicle_bounce_model()
    rate, duration = 1000.0, 10.0
    n_steps = round(rate * duration)
    # released from the static deflection under a 20 mm drop of the front bogie's wheels
    u0 = np.linalg.solve(stiffness, np.array([0.0, 4 * 1.22e6 * 0.02, 0.0, 0.0]))
    response = exact_response(mass, damping, stiffness, None, 1 / rate, u0=-u0,
                              n_steps=n_steps)
    channels = ["carbody", "bogie1", "bogie2", "equipment"]
    result = identify_free_decay(response.acceleration.T, rate, fmax_hz=20.0)
    reference = ModeSet(
        [Mode(frequency_hz=abs(p) / (2 * math.pi), damping_ratio=-p.real / abs(p),
              shape=np.ones(4), label=f"mode {i + 1}")
         for i, p in enumerate(_eigen_modes(mass, damping, stiffness))],
        coordinates=channels,
    )
    rows = compare_with_reference(result, reference)
    assert len(rows) == 4
    for row in rows:
        assert row.parametric_error_percent is not None, row
        assert abs(row.parametric_error_percent) < 0.5, row
        assert abs(row.damping_error_percent) < 10.0, row
    # the carbody mode is heavily damped; its FFT peak error is reported, and larger
    carbody = rows[0]
    assert carbody.theoretical_damping_ratio > 0.1
    assert abs(carbody.parametric_error_percent) < 0.05


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_overdamped_components_are_fitted_but_not_reported(seed):
    # two real decays (an overdamped bogie mode: s = −20 and −60 1/s) beside three modes
    modes = [(1.0, 0.2, 1.0), (8.0, 0.05, 1.0), (11.0, 0.1, 0.5)]
    data, rate, _ = damped_sinusoids(modes, n_channels=10, noise=0.01, seed=seed)
    t = np.arange(data.shape[1]) / rate
    rng = np.random.default_rng(seed)
    data += np.outer(rng.standard_normal(10), 0.5 * np.exp(-20 * t) - 0.3 * np.exp(-60 * t))
    result = era_free_decay(data, rate, fmax_hz=20.0)
    assert len(result.modes) == 3
    assert_identified(result.modes, modes)
    assert result.stabilization.real.any()
    assert all(m.extra["refined"] for m in result.modes)


def test_channels_at_round_off_level_are_ignored():
    modes = [(1.0, 0.2, 1.0), (8.0, 0.05, 1.0)]
    data, rate, _ = damped_sinusoids(modes, n_channels=6, noise=0.0, seed=3)
    quiet = 1e-14 * np.random.default_rng(0).standard_normal(data.shape[1])
    data = np.vstack([data, quiet, np.zeros(data.shape[1])])
    result = era_free_decay(data, rate, fmax_hz=20.0)
    assert len(result.modes) == 2
    assert_identified(result.modes, modes, f_tol=1e-4, zeta_tol=1e-3)
    assert np.all(result.modes.shapes[-2:] == 0)


def test_start_time_skips_a_transient_before_the_free_decay():
    modes = [(1.1, 0.15, 1.0), (9.0, 0.04, 1.0)]
    decay, rate, _ = damped_sinusoids(modes, n_channels=6, noise=0.0, seed=4, duration=8.0)
    rng = np.random.default_rng(5)
    burst = 5 * rng.standard_normal((6, 500))  # 0.5 s of impact noise
    data = np.hstack([burst, decay])
    result = identify_free_decay(data, rate, start_s=0.5, fmax_hz=20.0)
    assert_identified(result.parametric, modes, f_tol=1e-3, zeta_tol=0.01)
    assert result.start_s == 0.5


def test_bad_inputs():
    data, rate, _ = damped_sinusoids([(2.0, 0.05, 1.0)], n_channels=2, duration=2.0)
    with pytest.raises(InputError, match="fmax_hz"):
        era_free_decay(data, rate, fmax_hz=600.0)
    with pytest.raises(InputError, match="start_s"):
        era_free_decay(data, rate, start_s=1.999)
    with pytest.raises(InputError, match="channels"):
        era_free_decay(data, rate, channel_names=["a"])
    with pytest.raises(InputError, match="sample_rate_hz"):
        identify_free_decay(data)
    with pytest.raises(InputError, match="bands_hz"):
        era_free_decay(data, rate, bands_hz=[(5.0, 1.0)])


def test_era_settings_validate_and_match_the_keyword_form():
    from railmodal.identify import EraSettings

    with pytest.raises(InputError, match="max_order"):
        EraSettings(max_order=1)
    with pytest.raises(InputError, match="min_stable_fraction"):
        EraSettings(min_stable_fraction=0.0)
    with pytest.raises(TypeError, match="unknown settings"):
        era_free_decay(np.zeros((1, 100)), 100.0, fmax=10.0)
    data, rate, _ = damped_sinusoids([(3.0, 0.02, 1.0)], n_channels=2, rate=200.0)
    by_object = era_free_decay(data, rate, EraSettings(fmax_hz=20.0, max_order=12))
    by_keyword = era_free_decay(data, rate, fmax_hz=20.0, max_order=12)
    assert by_object.settings == by_keyword.settings
    assert by_object.modes[0].frequency_hz == by_keyword.modes[0].frequency_hz


def test_era_stabilization_is_the_common_diagram(tmp_path):
    """ERA returns the OMA stabilization type: the poles assigned to the mode sit at the
    analytic damped frequency, and the one plot_stabilization draws it."""
    from railmodal.oma.stabilization import PoleStatus, StabilizationDiagram
    from railmodal.plots.stabilization import plot_stabilization

    damped_hz, zeta = 4.0, 0.03
    data, rate, _ = damped_sinusoids([(damped_hz, zeta, 1.0)], n_channels=3, rate=200.0)
    result = era_free_decay(data, rate, fmin_hz=1.0, fmax_hz=20.0)
    diagram = result.stabilization
    assert isinstance(diagram, StabilizationDiagram) and diagram.poles.method == "era"
    assert set(np.unique(diagram.status)) <= {PoleStatus.NEW, PoleStatus.DAMPING}
    members = diagram.mode_index == 0
    assert members.sum() >= 3
    assert np.all(np.abs(diagram.damped_frequencies_hz[members] / damped_hz - 1) < 1e-3)
    assert np.all(np.abs(diagram.poles.damping_ratios[members] / zeta - 1) < 0.05)
    out = plot_stabilization(diagram, tmp_path / "era.png")
    assert out.read_bytes()[:4] == b"\x89PNG"
