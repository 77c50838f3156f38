"""Issue 13: the nonlinear drop with wheelsets and unilateral contact (--contact)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from railmodal.cli import main
from railmodal.errors import InputError
from railmodal.vehicle.contact import ContactOptions, simulate_contact_drop
from railmodal.vehicle.droptest import CONDITIONS, DropSettings, simulate_drop
from railmodal.vehicle.model import build_vehicle_model
from railmodal.vehicle.presets import load_preset


@pytest.fixture(scope="module")
def model():
    return build_vehicle_model(load_preset("metro"))


def test_static_contact_forces_carry_the_whole_weight(model):
    """Force balance: the eight contact forces sum to the weight of bodies and wheelsets;
    by symmetry the left and right wheels of an axle share alike."""
    options = ContactOptions()
    result = simulate_contact_drop(model, CONDITIONS["b"], DropSettings(duration_s=0.01),
                                   options)
    p = model.parameters
    weight = p.gravity_m_s2 * (p.carbody.mass_kg + 2 * p.bogie.mass_kg + p.equipment.mass_kg
                               + 4 * options.wheelset_mass_kg)
    assert result.contact_force_n[0].sum() == pytest.approx(weight, rel=1e-9)
    np.testing.assert_allclose(result.contact_force_n[0, ::2], result.contact_force_n[0, 1::2],
                               rtol=1e-9)


def test_light_wheelsets_on_stiff_contact_tend_to_the_linear_model(model):
    """With (almost) massless wheelsets on a (almost) rigid contact that never lifts (a slow
    ramp), the contact model is the linear 12-DOF model with prescribed wheels."""
    settings = DropSettings(profile="ramp", duration_s=3.0, dt_s=5e-4)
    options = ContactOptions(wheelset_mass_kg=1.0, wheelset_roll_inertia_kg_m2=0.5,
                             contact_stiffness_n_per_m=1e10, contact_damping_n_s_per_m=1e3)
    contact = simulate_contact_drop(model, CONDITIONS["b"], settings, options)
    linear = simulate_drop(model, CONDITIONS["b"], settings)
    assert not contact.lifted
    for dof in ("carbody.bounce", "carbody.pitch", "front_bogie.bounce"):
        i = model.dof_index(dof)
        scale = np.abs(linear.displacement[:, i]).max()
        np.testing.assert_allclose(contact.response.displacement[:, i],
                                   linear.displacement[:, i], atol=0.01 * scale)


def test_200_mm_drop_lifts_the_wheels_and_cli_shows_the_shifts(model, tmp_path, capsys):
    result = simulate_contact_drop(model, CONDITIONS["a"],
                                   DropSettings(height_m=0.2, duration_s=1.0))
    assert result.lifted and result.max_lift_m.max() > 0.005
    assert result.contact_force_n.min() >= 0.0
    out, html = tmp_path / "c.json", tmp_path / "c.html"
    with pytest.raises(SystemExit) as exit_info:
        main(["vehicle", "droptest", "--condition", "a", "--height", "0.2", "--duration",
              "4", "--contact", "--json", str(out), "--report", str(html)])
    assert exit_info.value.code == 0
    assert "nonlinear drop with unilateral contact" in html.read_text("utf-8")
    captured = capsys.readouterr()
    assert "Nonlinear drop (unilateral contact) against the linear model" in captured.out
    doc = json.loads(out.read_text())
    shifts = {s["motion_type"]: s for s in doc["contact"]["frequency_shifts"]}
    bounce = shifts["carbody bounce"]
    assert bounce["fft_shift_percent"] == pytest.approx(
        100 * (bounce["contact_fft_hz"] / bounce["linear_fft_hz"] - 1))
    assert max(doc["contact"]["conditions"][0]["flight_time_s"]) > 0


def test_bad_contact_options():
    with pytest.raises(InputError, match="contact_stiffness_n_per_m"):
        ContactOptions(contact_stiffness_n_per_m=0.0)
