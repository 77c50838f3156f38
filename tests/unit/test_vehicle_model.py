"""The 12-DOF vehicle model against hand calculations and independent eigen solutions."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.vehicle.model import build_vehicle_model
from railmodal.vehicle.modes import state_matrix, vehicle_modes
from railmodal.vehicle.params import VehicleParameters
from railmodal.vehicle.presets import load_preset, preset_data, preset_names

G = 9.81


def params_from(data: dict) -> VehicleParameters:
    return VehicleParameters.model_validate(data)


def no_equipment(name: str = "metro") -> dict:
    data = preset_data(name)
    data["equipment"] = None
    return data


def test_dof_order_and_sizes():
    model = build_vehicle_model(load_preset("metro"))
    assert model.dof_names[:3] == ("carbody.bounce", "carbody.pitch", "carbody.roll")
    assert model.dof_names[9:] == ("equipment.bounce", "equipment.pitch", "equipment.roll")
    assert model.mass.shape == model.stiffness.shape == model.damping.shape == (12, 12)
    assert model.wheel_stiffness.shape == model.wheel_damping.shape == (12, 8)
    assert build_vehicle_model(params_from(no_equipment())).n_dof == 9


@pytest.mark.parametrize("name", preset_names())
def test_matrices_symmetric_and_definite(name):
    model = build_vehicle_model(load_preset(name))
    for matrix in (model.mass, model.stiffness, model.damping):
        np.testing.assert_allclose(matrix, matrix.T, rtol=0, atol=1e-9 * np.abs(matrix).max())
    assert np.linalg.eigvalsh(model.mass).min() > 0
    assert np.linalg.eigvalsh(model.stiffness).min() > 0
    assert np.linalg.eigvalsh(model.damping).min() > -1e-6 * np.abs(model.damping).max()


def test_sign_conventions_from_wheel_inputs():
    """Raising only the front wheels pitches the carbody nose up (negative θ) statically;
    raising only the left wheels rolls it left-up (positive φ)."""
    model = build_vehicle_model(load_preset("metro"))
    base = model.static_equilibrium()
    front = model.static_equilibrium(np.array([0.01] * 4 + [0.0] * 4)) - base
    left = model.static_equilibrium(np.array([0.01, 0.0] * 4)) - base
    assert front[model.dof_index("carbody.pitch")] < 0
    assert left[model.dof_index("carbody.roll")] > 0
    # Raising all wheels by h lifts every body rigidly by h.
    lift = model.static_equilibrium(np.full(8, 0.01)) - base
    np.testing.assert_allclose(lift[[0, 3, 6, 9]], 0.01, rtol=1e-10)
    np.testing.assert_allclose(lift[[1, 2, 4, 5, 7, 8, 10, 11]], 0.0, atol=1e-12)


def _bounce_2dof(data: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Carbody + in-phase bogie bounce of a vehicle without equipment: the symmetric
    subsystem  [mc, 2mb] with the springs 4ks between them and 8kp to the ground."""
    mc = data["carbody"]["mass_kg"]
    mb = data["bogie"]["mass_kg"]
    s = data["suspension"]
    ks, kp = s["secondary_stiffness_n_per_m"], s["primary_stiffness_n_per_m"]
    cs, cp = s["secondary_damping_n_s_per_m"], s["primary_damping_n_s_per_m"]
    mass = np.diag([mc, 2 * mb])
    stiff = np.array([[4 * ks, -4 * ks], [-4 * ks, 4 * ks + 8 * kp]])
    damp = np.array([[4 * cs, -4 * cs], [-4 * cs, 4 * cs + 8 * cp]])
    return mass, damp, stiff


def test_bounce_decouples_into_closed_form_two_dof():
    data = no_equipment("manchester-1")
    mass, _, stiff = _bounce_2dof(data)
    # Closed form of det(K - ω² M) = 0 for the 2-DOF chain.
    a = mass[0, 0] * mass[1, 1]
    b = -(mass[0, 0] * stiff[1, 1] + mass[1, 1] * stiff[0, 0])
    c = stiff[0, 0] * stiff[1, 1] - stiff[0, 1] ** 2
    root = np.sqrt(b * b - 4 * a * c)
    omega2 = np.array([(-b - root) / (2 * a), (-b + root) / (2 * a)])
    expected = np.sqrt(omega2) / (2 * np.pi)

    result = vehicle_modes(build_vehicle_model(params_from(data)))
    undamped = {m.label: m.frequency_hz for m in result.undamped}
    assert undamped["carbody bounce"] == pytest.approx(expected[0], rel=1e-10)
    assert undamped["bogies bounce, in-phase"] == pytest.approx(expected[1], rel=1e-10)


def test_damped_bounce_matches_characteristic_polynomial():
    """The two damped bounce poles equal roots of det(s²M + sC + K) of the 2-DOF chain,
    expanded by hand into a quartic."""
    data = no_equipment("metro")
    m, c, k = _bounce_2dof(data)
    p2 = np.array([m[0, 0], c[0, 0], k[0, 0]])
    q2 = np.array([m[1, 1], c[1, 1], k[1, 1]])
    r2 = np.array([0.0, c[0, 1], k[0, 1]])
    quartic = np.polysub(np.polymul(p2, q2), np.polymul(r2, r2))
    roots = np.roots(quartic)
    roots = roots[roots.imag > 0]
    roots = roots[np.argsort(np.abs(roots))]
    result = vehicle_modes(build_vehicle_model(params_from(data)))
    modes = {mode.label: mode for mode in result.damped}
    for label, root in zip(("carbody bounce", "bogies bounce, in-phase"), roots, strict=True):
        mode = modes[label]
        assert mode.frequency_hz == pytest.approx(abs(root) / (2 * np.pi), rel=1e-9)
        assert mode.damped_frequency_hz == pytest.approx(root.imag / (2 * np.pi), rel=1e-9)
        assert mode.damping_ratio == pytest.approx(-root.real / abs(root), rel=1e-9)


def _hand_static(data: dict) -> dict[str, float]:
    """Static deflections by the lever rule (statically determinate load paths)."""
    mc, mb = data["carbody"]["mass_kg"], data["bogie"]["mass_kg"]
    e = data["equipment"]
    me, xe = e["mass_kg"], e["position_x_m"]
    s, geo = data["suspension"], data["geometry"]
    lb = geo["bogie_semi_distance_m"]
    ks, kp = s["secondary_stiffness_n_per_m"], s["primary_stiffness_n_per_m"]
    front = mc * G / 2 + me * G * (lb + xe) / (2 * lb)  # load on the front air springs, N
    rear = mc * G / 2 + me * G * (lb - xe) / (2 * lb)
    zb1 = -(front + mb * G) / (4 * kp)
    zb2 = -(rear + mb * G) / (4 * kp)
    w_front = zb1 - front / (2 * ks)  # carbody height above the front bogie centre
    w_rear = zb2 - rear / (2 * ks)
    zc = (w_front + w_rear) / 2
    theta = (zc - w_front) / lb  # w = z - x θ
    w_mount = zc - xe * theta  # carbody height at the equipment's centre
    ze = w_mount - me * G / (4 * e["mount_stiffness_n_per_m"])
    return {"zc": zc, "theta": theta, "zb1": zb1, "zb2": zb2, "ze": ze, "theta_e": theta}


@settings(max_examples=25, deadline=None)
@given(xe=st.floats(-5.0, 5.0), me=st.floats(100.0, 8000.0))
def test_static_deflection_equals_hand_calculation(xe, me):
    data = preset_data("metro")
    data["equipment"].update(position_x_m=xe, mass_kg=me)
    model = build_vehicle_model(params_from(data))
    q = model.static_equilibrium()
    hand = _hand_static(data)
    idx = model.dof_index
    assert q[idx("carbody.bounce")] == pytest.approx(hand["zc"], rel=1e-9)
    assert q[idx("carbody.pitch")] == pytest.approx(hand["theta"], rel=1e-7, abs=1e-14)
    assert q[idx("front_bogie.bounce")] == pytest.approx(hand["zb1"], rel=1e-9)
    assert q[idx("rear_bogie.bounce")] == pytest.approx(hand["zb2"], rel=1e-9)
    assert q[idx("equipment.bounce")] == pytest.approx(hand["ze"], rel=1e-9)
    assert q[idx("equipment.pitch")] == pytest.approx(hand["theta_e"], rel=1e-7, abs=1e-14)
    for name in ("carbody.roll", "front_bogie.pitch", "front_bogie.roll", "equipment.roll"):
        assert abs(q[idx(name)]) < 1e-12
    # The spring forces carry the whole weight.
    forces = model.connection_forces_n(q)
    primary = sum(v for k, v in forces.items() if k.startswith("primary"))
    total = (data["carbody"]["mass_kg"] + 2 * data["bogie"]["mass_kg"] + me) * G
    assert primary == pytest.approx(total, rel=1e-9)


@pytest.mark.parametrize("name", preset_names())
def test_damped_eigenvalues_match_symmetric_linearization(name):
    """Compare with the QEP (s²M + sC + K)φ = 0 solved through the symmetric pencil
    [[C, M], [M, 0]] y' + [[K, 0], [0, -M]] y = 0 (another linearization, another solver
    call)."""
    model = build_vehicle_model(load_preset(name))
    m, c, k = model.mass, model.damping, model.stiffness
    n = model.n_dof
    z = np.zeros((n, n))
    a = np.block([[c, m], [m, z]])
    b = np.block([[k, z], [z, -m]])
    values = scipy.linalg.eig(-b, a, right=False)
    expected = np.sort_complex(values[values.imag > 0])
    result = vehicle_modes(model)
    poles = np.sort_complex(
        np.array([complex(md.extra["pole_real_1_per_s"], md.extra["pole_imag_rad_per_s"])
                  for md in result.damped])
    )
    np.testing.assert_allclose(poles, expected, rtol=1e-8)
    for mode in result.damped:
        s = complex(mode.extra["pole_real_1_per_s"], mode.extra["pole_imag_rad_per_s"])
        residual = (s * s * m + s * c + k) @ mode.shape
        assert np.linalg.norm(residual) <= 1e-8 * np.linalg.norm(k) * np.linalg.norm(mode.shape)


EXPECTED_LABELS = {
    "carbody bounce", "carbody pitch", "carbody roll",
    "bogies bounce, in-phase", "bogies bounce, anti-phase",
    "front bogie pitch", "rear bogie pitch",
    "bogies roll, in-phase", "bogies roll, anti-phase",
    "equipment bounce", "equipment pitch", "equipment roll",
}


@pytest.mark.parametrize("name", preset_names())
def test_labels_on_presets(name):
    result = vehicle_modes(build_vehicle_model(load_preset(name)))
    labels = result.damped.labels
    assert set(labels) == EXPECTED_LABELS
    assert len(labels) == 12
    by_label = {m.label: m for m in result.damped}
    for label, mode in by_label.items():
        assert mode.dominant_share > 0.85, label
        if label.startswith("carbody"):
            assert 0.5 < mode.frequency_hz < 1.6, label
        elif label.startswith(("bogies", "front", "rear")):
            assert 6.0 < mode.frequency_hz < 13.0, label
        else:
            assert 9.0 < mode.frequency_hz < 15.0, label
    # In-phase bounce of the bogies has both amplitudes of one sign.
    shape = by_label["bogies bounce, in-phase"].shape
    assert np.real(shape[3] * np.conj(shape[6])) > 0
    shape = by_label["bogies bounce, anti-phase"].shape
    assert np.real(shape[3] * np.conj(shape[6])) < 0
    # Localized repeated bogie pitch: all of the energy on one bogie.
    front = by_label["front bogie pitch"].shape
    assert abs(front[7]) < 1e-6 * abs(front[4])


def test_overdamped_modes_reported_not_dropped():
    data = preset_data("metro")
    data["suspension"]["primary_damping_n_s_per_m"] = 150e3
    model = build_vehicle_model(params_from(data))
    result = vehicle_modes(model)
    assert len(result.damped) == 12
    over = [m for m in result.damped if m.overdamped]
    assert over, "heavy primary damping should make bogie modes overdamped"
    real_eigs = np.sort(
        -result.eigenvalues[np.abs(result.eigenvalues.imag) < 1e-9 * abs(result.eigenvalues)].real
    )
    reported = np.sort(np.concatenate([m.extra["decay_rates_1_per_s"] for m in over]))
    np.testing.assert_allclose(reported, real_eigs, rtol=1e-10)
    for mode in over:
        s1, s2 = (-r for r in mode.extra["decay_rates_1_per_s"])
        omega = 2 * np.pi * mode.frequency_hz
        assert mode.damping_ratio >= 1.0
        assert mode.damped_frequency_hz == 0.0
        # (s - s1)(s - s2) = s² + 2ζω s + ω²
        assert s1 * s2 == pytest.approx(omega**2, rel=1e-10)
        assert -(s1 + s2) == pytest.approx(2 * mode.damping_ratio * omega, rel=1e-10)


@settings(max_examples=20, deadline=None)
@given(
    scale_k=st.floats(0.3, 3.0), scale_m=st.floats(0.5, 2.0), scale_c=st.floats(0.0, 4.0),
    xe=st.floats(-4.0, 4.0), ye=st.floats(-0.5, 0.5),
)
def test_state_space_modes_consistent_for_random_vehicles(scale_k, scale_m, scale_c, xe, ye):
    data = preset_data("manchester-1")
    for key in ("primary_stiffness_n_per_m", "secondary_stiffness_n_per_m"):
        data["suspension"][key] *= scale_k
    for key in ("primary_damping_n_s_per_m", "secondary_damping_n_s_per_m"):
        data["suspension"][key] *= scale_c
    data["carbody"]["mass_kg"] *= scale_m
    data["equipment"]["mount_damping_n_s_per_m"] *= scale_c
    data["equipment"].update(position_x_m=xe, position_y_m=ye)
    model = build_vehicle_model(params_from(data))
    result = vehicle_modes(model)
    assert len(result.damped) == 12
    eig = np.linalg.eigvals(state_matrix(model))
    assert np.all(eig.real <= 1e-9 * np.abs(eig))
    # Reported poles are eigenvalues of A.
    for mode in result.damped:
        s = complex(mode.extra["pole_real_1_per_s"], mode.extra["pole_imag_rad_per_s"])
        assert np.min(np.abs(eig - s)) <= 1e-7 * abs(s)
    # With C = 0 the damped frequencies equal the undamped ones.
    if scale_c == 0.0:
        np.testing.assert_allclose(
            np.sort(result.damped.frequencies_hz), np.sort(result.undamped.frequencies_hz),
            rtol=1e-8,
        )
