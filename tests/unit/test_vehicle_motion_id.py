"""Issue 13: the paper's per-motion FFT identification, the sensor fit and ERA, against
the eigen solution and analytic truths."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.errors import InputError
from railmodal.vehicle.drop_analysis import drop_study
from railmodal.vehicle.droptest import CONDITIONS
from railmodal.vehicle.model import BODIES, build_vehicle_model
from railmodal.vehicle.motion_id import motion_peak, motion_type
from railmodal.vehicle.presets import load_preset
from railmodal.vehicle.sensors import (
    MOTION_TYPES,
    SensorPoint,
    default_sensors,
    load_sensor_layout,
    rigid_body_fit,
    sensor_layout_yaml,
    sensor_matrix,
)


@pytest.fixture(scope="module", params=["metro", "manchester-1"])
def study(request):
    model = build_vehicle_model(load_preset(request.param))
    return drop_study(model, list(CONDITIONS.values()))


def test_per_motion_fft_gives_all_nine_rows_within_bars(study):
    """Done-when: a row for each of the nine motion types; FFT f_d ≤ 3.5 % (paper 6.5 %),
    ERA ≤ 0.1 %, against the state-space eigen solution."""
    rows = {r.motion_type: r for r in study.motion_rows}
    assert list(rows) == list(MOTION_TYPES)
    for kind, row in rows.items():
        assert row.condition is not None, kind
        assert row.error_percent is not None and abs(row.error_percent) <= 3.5, row
        assert row.era_error_percent is not None and abs(row.era_error_percent) <= 0.1, row
        assert motion_type(row.theory_label) == kind
    # the damping the paper does not give: half-power within 10 % on every motion
    for row in rows.values():
        assert row.damping_ratio == pytest.approx(row.theory_damping_ratio, rel=0.10), row


def test_motions_come_from_the_conditions_meant_for_them(study):
    """The paper: bounce from (a); pitch of the bogie from a pitch drop; roll from (d)."""
    rows = {r.motion_type: r for r in study.motion_rows}
    assert rows["carbody bounce"].condition == "a"
    assert rows["bogie pitch"].condition in ("b", "c")
    for kind in ("carbody roll", "bogie roll", "equipment roll"):
        assert rows[kind].condition == "d"


@settings(max_examples=25, deadline=None)
@given(zeta=st.floats(0.03, 0.3), f_n=st.floats(0.8, 14.0), phase=st.floats(0, 1))
def test_acceleration_peak_is_the_undamped_frequency(zeta, f_n, phase):
    """Analytic truth: a displacement-initiated free decay (no initial velocity) has an
    acceleration spectrum peaking at f_n with half-power bandwidth 2ζf_n, so
    f_peak·√(1−ζ²) is f_d."""
    fs, duration = 200.0, max(12.0, 8.0 / (zeta * f_n))
    t = np.arange(round(duration * fs)) / fs
    w_n = 2 * math.pi * f_n
    sigma, w_d = zeta * w_n, w_n * math.sqrt(1 - zeta**2)
    x0 = 0.01 * (1 + phase)
    # x = x0 e^{-σt}(cos ω_d t + σ/ω_d sin ω_d t), hence ẍ as below
    acc = -x0 * w_n**2 * np.exp(-sigma * t) * (np.cos(w_d * t) - sigma / w_d * np.sin(w_d * t))
    peak, _ = motion_peak("x.bounce", acc, fs, fmin_hz=0.3, fmax_hz=40.0)
    assert peak.peak_frequency_hz == pytest.approx(f_n, rel=5e-3)
    assert peak.damping_ratio == pytest.approx(zeta, rel=0.05)
    assert peak.damped_frequency_hz == pytest.approx(w_d / (2 * math.pi), rel=5e-3)


@settings(max_examples=30, deadline=None)
@given(motion=st.lists(st.floats(-1, 1), min_size=12, max_size=12),
       flip=st.integers(0, 21))
def test_rigid_body_fit_recovers_any_rigid_motion(motion, flip):
    model = build_vehicle_model(load_preset("metro"))
    sensors = default_sensors(model)
    sensors[flip] = SensorPoint(sensors[flip].name, sensors[flip].body, sensors[flip].x_m,
                                sensors[flip].y_m, -1.0)
    q = np.array(motion)
    fit = rigid_body_fit(sensors, model.bodies)
    assert fit.motion_names == model.dof_names
    outputs = sensor_matrix(model, sensors) @ q
    np.testing.assert_allclose(fit.motions(outputs[:, None])[:, 0], q, atol=1e-9)
    assert np.abs(fit.residuals(outputs[:, None])).max() < 1e-9
    assert all(1 <= c < 100 for c in fit.condition_number.values())


def test_fit_refuses_collinear_or_too_few_sensors():
    collinear = [SensorPoint(f"s{i}", "carbody", float(i), 0.0) for i in range(4)]
    fit = rigid_body_fit([*collinear, SensorPoint("b", "front_bogie", 0, 0)], BODIES)
    assert fit.motion_names == ()
    assert any("one line" in m for m in fit.missing_bodies)
    assert any("front_bogie: 1 sensor" in m for m in fit.missing_bodies)


def test_layout_file_round_trip_and_errors(tmp_path):
    model = build_vehicle_model(load_preset("manchester-1"))
    sensors = default_sensors(model)
    sensors[3] = SensorPoint(sensors[3].name, "carbody", sensors[3].x_m, sensors[3].y_m, -1.0)
    path = tmp_path / "layout.yaml"
    path.write_text(sensor_layout_yaml(sensors, "test"))
    assert load_sensor_layout(path) == sensors
    path.write_text("sensors:\n  - {name: a, body: wagon, x_m: 0, y_m: 0}\n")
    with pytest.raises(InputError, match=r"sensors\.body.*'wagon' \(item 1\)"):
        load_sensor_layout(path)
    path.write_text("sensors:\n  - {name: a, body: carbody, x_m: 0, y_m: 0}\n"
                    "  - {name: a, body: carbody, x_m: 1, y_m: 0}\n")
    with pytest.raises(InputError, match="duplicate"):
        load_sensor_layout(path)
