"""Issue 3 done-when: identification from simulated drops against the eigen solution."""

from __future__ import annotations

import json

import numpy as np
import pytest

from railmodal.cli import main
from railmodal.vehicle.drop_analysis import drop_study
from railmodal.vehicle.droptest import CONDITIONS, DropSettings, simulate_drop
from railmodal.vehicle.model import build_vehicle_model
from railmodal.vehicle.modes import vehicle_modes
from railmodal.vehicle.presets import load_preset


@pytest.fixture(scope="module", params=["metro", "manchester-1"])
def study(request):
    model = build_vehicle_model(load_preset(request.param))
    return drop_study(model, list(CONDITIONS.values()))


def test_era_meets_the_bars_on_every_excited_mode(study):
    """≥ 5 % of the energy in either window → damped frequency within 0.5 % and damping
    within 10 % of the state-space eigen solution."""
    checked = 0
    for analysis in study.conditions:
        rows = {(r.label, r.method): r for r in analysis.identified}
        for label in analysis.excited:
            row = rows[(label, "era")]
            assert row.identified_damped_frequency_hz is not None, (analysis.condition.name, label)
            assert abs(row.error_percent) < 0.5, (analysis.condition.name, label, row)
            assert abs(row.damping_error_percent) < 10.0, (analysis.condition.name, label, row)
            checked += 1
    assert checked >= 10


def test_condition_a_dominated_by_carbody_bounce(study):
    a = study.conditions[0]
    assert a.dominant_decay == "carbody bounce"
    assert "carbody bounce" in a.excited


def test_each_condition_excites_its_target_motion(study):
    by_name = {c.condition.name: c for c in study.conditions}
    assert any("pitch" in label for label in by_name["b"].excited)
    assert any("roll" in label for label in by_name["d"].excited)


def test_study_json_has_the_documented_fields(study):
    doc = json.loads(json.dumps(study.to_dict()))
    row = doc["conditions"][0]["identified_modes"][0]
    assert set(row) >= {"label", "theoretical_damped_frequency_hz",
                        "identified_damped_frequency_hz", "error_percent", "method",
                        "damping_ratio"}


def test_identify_decay_cli_on_a_recorded_drop(tmp_path, capsys):
    """The measured-data path: a drop written as an NPZ recording and identified by the
    `identify decay` command agrees with the eigen solution."""
    model = build_vehicle_model(load_preset("manchester-1"))
    response = simulate_drop(model, CONDITIONS["a"], DropSettings(duration_s=10, dt_s=1e-3))
    path = tmp_path / "drop.npz"
    np.savez(path, data=response.sensor_acceleration_m_s2.T, fs=1000.0,
             channels=np.array(response.sensor_names))
    out = tmp_path / "id.json"
    with pytest.raises(SystemExit) as exit_info:
        main(["--quiet", "identify", "decay", str(path), "--json", str(out)])
    assert exit_info.value.code == 0
    doc = json.loads(out.read_text())
    text = json.dumps(doc)
    assert "era" in text.lower()
    theory = {m.label: m for m in vehicle_modes(model).damped}
    target = theory["carbody bounce"].damped_frequency_hz

    def frequencies(node):
        if isinstance(node, dict):
            for key, value in node.items():
                if key == "damped_frequency_hz" and isinstance(value, float):
                    yield value
                else:
                    yield from frequencies(value)
        elif isinstance(node, list):
            for item in node:
                yield from frequencies(item)

    found = list(frequencies(doc))
    assert min(abs(f / target - 1) for f in found) < 0.005


def test_droptest_cli_writes_json_and_plots(tmp_path, capsys):
    out, plots = tmp_path / "drop.json", tmp_path / "plots"
    with pytest.raises(SystemExit) as exit_info:
        main(["vehicle", "droptest", "--condition", "a", "--duration", "6", "--json",
              str(out), "--plots", str(plots)])
    assert exit_info.value.code == 0
    doc = json.loads(out.read_text())
    assert doc["conditions"][0]["dominant_mode_after_initial_window"] == "carbody bounce"
    assert sorted(p.name for p in plots.iterdir()) == [
        "drop_a_energy.png", "drop_a_spectrum.png", "drop_a_time.png"]
    with pytest.raises(SystemExit) as exit_info:
        main(["vehicle", "droptest", "--condition", "z"])
    assert exit_info.value.code == 2
    assert "condition" in capsys.readouterr().err
