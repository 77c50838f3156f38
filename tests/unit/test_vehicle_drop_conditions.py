"""Issue 13: the drop as it happens (wedge sequence), each condition's target motion, the
MEM findings beside the paper's statements, and the validity checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from railmodal.cli import main
from railmodal.vehicle.drop_analysis import analyse_condition, drop_study
from railmodal.vehicle.droptest import CONDITIONS, DropSettings, drop_delays_s, simulate_drop
from railmodal.vehicle.model import build_vehicle_model
from railmodal.vehicle.modes import vehicle_modes
from railmodal.vehicle.presets import load_preset
from railmodal.vehicle.validity import check_drop


@pytest.fixture(scope="module", params=["metro", "manchester-1"])
def study(request):
    model = build_vehicle_model(load_preset(request.param))
    return drop_study(model, list(CONDITIONS.values()), identify=False)


def test_each_condition_excites_its_target_motion(study):
    """(a) carbody bounce dominates the decay; (b) carbody pitch and (d) carbody roll hold
    ≥ 25 % of a window; (c) puts ≥ 30 % of the initial-window energy into bogie pitch."""
    by_name = {a.condition.name: a for a in study.conditions}
    assert by_name["a"].dominant_decay == "carbody bounce"
    for name, kind in (("b", "carbody pitch"), ("d", "carbody roll")):
        a = by_name[name]
        assert max(a.motion_shares_initial[kind], a.motion_shares_decay[kind]) >= 0.25, name
    c = by_name["c"]
    assert c.shares_initial["front bogie pitch"] >= 0.30
    assert c.motion_shares_initial["bogie pitch"] >= 0.30
    for a in study.conditions:
        # the motion type groups the modes named after it (front and rear bogie pitch)
        pitch = [v for k, v in a.shares_initial.items() if k.endswith("bogie pitch")]
        assert len(pitch) == 2
        assert a.motion_shares_initial["bogie pitch"] == pytest.approx(sum(pitch), rel=1e-12)
        assert a.condition.target


def test_condition_c_needs_the_axle_by_axle_drop():
    """Two axles of one bogie dropping together do not pitch it: < 1 % bogie pitch."""
    model = build_vehicle_model(load_preset("metro"))
    modes = vehicle_modes(model)
    together = analyse_condition(model, modes, CONDITIONS["c"],
                                 DropSettings(timing="simultaneous"), identify=False)
    assert together.motion_shares_initial["bogie pitch"] < 0.01


def test_push_off_timing():
    model = build_vehicle_model(load_preset("metro"))
    wheelbase = 2 * model.parameters.geometry.semi_wheelbase_m
    settings = DropSettings(speed_kmh=3.0, duration_s=2.0)
    delays = drop_delays_s(model, CONDITIONS["c"], settings)
    later = wheelbase / (3 / 3.6)
    np.testing.assert_allclose(delays[:4], [0, 0, later, later])
    assert np.isnan(delays[4:]).all()
    assert not np.any(drop_delays_s(model, CONDITIONS["a"], settings))  # together
    seq = drop_delays_s(model, CONDITIONS["d"], DropSettings(timing="sequential"))
    axle_4 = 2 * (model.parameters.geometry.bogie_semi_distance_m
                  + model.parameters.geometry.semi_wheelbase_m)
    assert seq[7] == pytest.approx(axle_4 / (3 / 3.6))
    response = simulate_drop(model, CONDITIONS["c"], settings)
    assert response.time_s[-1] == pytest.approx(delays[2] + 2.0, abs=settings.dt_s)


def test_narrative_sets_the_model_beside_the_paper(study):
    by_name = {a.condition.name: a for a in study.conditions}
    a = by_name["a"].narrative
    assert a.agrees_after and a.paper_after == "carbody bounce"
    assert "equipment bounce" in a.missing_initial
    assert any("equipment modes carry" in line and "why" in line for line in a.findings)
    d = by_name["d"].narrative
    assert d.model_after == "carbody roll" and not d.agrees_after
    (line,) = [f for f in d.findings if f.startswith("after 0.5 s")]
    assert "why:" in line and "σ =" in line
    doc = json.loads(json.dumps(by_name["d"].to_dict()))
    assert doc["paper_comparison"]["paper_after"] == "carbody bounce"


def test_wheel_lift_detected_at_the_papers_200_mm():
    """A step drop stretches each dropping primary spring by h at once: with h = 0.2 m it
    is h − (static deflection) in tension, the analytic value."""
    model = build_vehicle_model(load_preset("metro"))
    modes = vehicle_modes(model)
    h = 0.2
    response = simulate_drop(model, CONDITIONS["a"], DropSettings(height_m=h, duration_s=3))
    report = check_drop(model, modes, response)
    (lift,) = [w for w in report.warnings if w.code == "wheel_lift"]
    k = model.parameters.suspension.primary_stiffness_n_per_m
    static = model.connection_forces_n(response.static_after)[lift.details["element"]]
    assert lift.details["tension_extension_m"] == pytest.approx(h - static / k, rel=1e-9)
    assert "\n" not in lift.message
    # the largest height without lift, checked by simulating just below and above it
    h_max = report.max_height_without_lift_m
    for factor, lifts in ((0.99, False), (1.01, True)):
        r = simulate_drop(model, CONDITIONS["a"], DropSettings(height_m=factor * h_max,
                                                               duration_s=3))
        codes = [w.code for w in check_drop(model, modes, r).warnings]
        assert ("wheel_lift" in codes) is lifts
    ok = check_drop(model, modes, simulate_drop(model, CONDITIONS["a"],
                                                DropSettings(duration_s=3)))
    assert ok.ok and ok.min_primary_force_n > 0


def test_cli_height_02_warns_in_one_line_and_in_json(tmp_path, capsys):
    out = tmp_path / "d.json"
    with pytest.raises(SystemExit) as exit_info:
        main(["--quiet", "vehicle", "droptest", "--condition", "a", "--height", "0.2",
              "--duration", "3", "--json", str(out)])
    assert exit_info.value.code == 0
    text = capsys.readouterr().err
    lines = [line for line in text.splitlines() if line.startswith("warning: wheel lift")]
    assert len(lines) == 1
    doc = json.loads(out.read_text())
    assert any(w.startswith("wheel lift") for w in doc["warnings"])
    codes = [w["code"] for w in doc["conditions"][0]["validity"]["warnings"]]
    assert "wheel_lift" in codes
