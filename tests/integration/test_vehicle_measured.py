"""Issue 13: measured against simulated drop tests, on "measured" records made from a
perturbed vehicle with sensor noise, offsets, an unknown drop instant and a mis-oriented
sensor. The truth of the frequency shifts is the perturbed model's own eigen analysis."""

from __future__ import annotations

import json

import numpy as np
import pytest

from railmodal.cli import main
from railmodal.io.writers import write_recording
from railmodal.recording import Channel, Recording
from railmodal.vehicle.droptest import CONDITIONS, DropSettings, simulate_drop
from railmodal.vehicle.model import build_vehicle_model
from railmodal.vehicle.modes import vehicle_modes
from railmodal.vehicle.motion_id import motion_type
from railmodal.vehicle.params import VehicleParameters
from railmodal.vehicle.presets import load_preset, preset_data
from railmodal.vehicle.sensors import default_sensors, sensor_layout_yaml

DROP_AT_S = 1.3
FLIPPED = "C3L"


def _perturbed():
    data = preset_data("metro")
    data["suspension"]["secondary_stiffness_n_per_m"] *= 1.10
    data["suspension"]["primary_stiffness_n_per_m"] *= 1.06
    data["equipment"]["mount_stiffness_n_per_m"] *= 0.92
    return build_vehicle_model(VehicleParameters.model_validate(data))


def _record(tmp_path, condition: str, noise: float = 0.005, drop_at_s: float = DROP_AT_S):
    nominal = build_vehicle_model(load_preset("metro"))
    sensors = default_sensors(nominal)
    response = simulate_drop(_perturbed(), CONDITIONS[condition],
                             DropSettings(pre_drop_s=drop_at_s, duration_s=8.0), sensors)
    rng = np.random.default_rng(7)
    acc = response.sensor_acceleration_m_s2[::2].T.copy()  # 2 kHz simulation, 1 kHz record
    acc += noise * np.sqrt(np.mean(acc**2, axis=1, keepdims=True)) * rng.standard_normal(
        acc.shape)
    names = [s.name for s in sensors]
    acc[names.index(FLIPPED)] *= -1  # mounted upside down; its electrical offset is its own
    offsets = rng.uniform(-0.3, 0.3, acc.shape[0])
    acc += offsets[:, None]
    rec = Recording(acc, 1000.0, tuple(Channel(n, unit="m/s^2") for n in names))
    path = write_recording(rec, tmp_path / f"drop_{condition}.npz")
    layout = tmp_path / "layout.yaml"
    layout.write_text(sensor_layout_yaml(sensors, "metro default"))
    return nominal, path, layout, dict(zip(names, offsets, strict=True))


@pytest.mark.parametrize("condition", ["a", "d"])
def test_cli_recovers_the_perturbation_frequency_shifts(tmp_path, capsys, condition):
    nominal, path, layout, offsets = _record(tmp_path, condition)
    out, html = tmp_path / "m.json", tmp_path / "m.html"
    with pytest.raises(SystemExit) as exit_info:
        main(["vehicle", "droptest", "--condition", condition, "--measured", str(path),
              "--sensors", str(layout), "--duration", "6", "--json", str(out),
              "--report", str(html)])
    assert exit_info.value.code == 0
    page = html.read_text("utf-8")
    assert f"Drop test ({condition}): measured vs simulated" in page
    assert "Measured vs simulated agreement" in page and "the paper&#x27;s Table 3" in page
    captured = capsys.readouterr()
    assert "Measured vs simulated" in captured.out
    assert f"sensor {FLIPPED}" in captured.err
    doc = json.loads(out.read_text())["measured_comparison"]
    assert doc["drop_time_s"] == pytest.approx(DROP_AT_S, abs=2e-3)
    assert [f["sensor"] for f in doc["sensor_findings"] if f["action"] == "flipped"] == [
        FLIPPED]
    for name, value in offsets.items():
        assert doc["offsets_m_s2"][name] == pytest.approx(value, abs=0.02)
    truth_nominal = vehicle_modes(nominal).damped
    truth_perturbed = {m.label: m for m in vehicle_modes(_perturbed()).damped}
    rows = doc["motions"]
    kinds = {motion_type(r["motion"]) for r in rows}
    expected = {"carbody bounce", "bogie bounce", "equipment bounce"}
    if condition == "d":
        expected |= {"carbody roll", "bogie roll", "equipment roll"}
    assert expected <= kinds
    for row in rows:
        kind = motion_type(row["motion"])
        # scoring only: the nominal mode of this motion type nearest the simulated ERA pole
        mode = min((m for m in truth_nominal if motion_type(m.label) == kind),
                   key=lambda m: abs(m.damped_frequency_hz - row["simulated_era_hz"]))
        true_shift = 100 * (truth_perturbed[mode.label].damped_frequency_hz
                            / mode.damped_frequency_hz - 1)
        assert row["era_difference_percent"] == pytest.approx(true_shift, abs=0.5), row
        assert row["correlation"] > 0.8


def test_measured_needs_a_layout_and_its_channels(tmp_path, capsys):
    _, path, layout, _ = _record(tmp_path, "a")
    with pytest.raises(SystemExit) as exit_info:
        main(["vehicle", "droptest", "--measured", str(path)])
    assert exit_info.value.code == 2
    assert "--sensors" in capsys.readouterr().err
    layout.write_text(layout.read_text().replace("C1L", "X9"))
    with pytest.raises(SystemExit) as exit_info:
        main(["vehicle", "droptest", "--measured", str(path), "--sensors", str(layout)])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "X9" in err[0]


def test_other_sample_rate_and_resampling_ringing(tmp_path):
    """A record resampled to 512 Hz (Fourier resampling rings before the drop): the drop
    instant is still found and the shifts recovered."""
    from railmodal.io.readers import read_recording
    from railmodal.vehicle.measured import compare_measured
    from railmodal.vehicle.sensors import load_sensor_layout

    nominal, path, layout, _ = _record(tmp_path, "a")
    record = read_recording(path).resampled(512.0)
    result = compare_measured(record, load_sensor_layout(layout), nominal, CONDITIONS["a"])
    assert result.drop_time_s == pytest.approx(DROP_AT_S, abs=2.5 / 512)
    truth_nominal = {m.label: m for m in vehicle_modes(nominal).damped}
    truth_perturbed = {m.label: m for m in vehicle_modes(_perturbed()).damped}
    label = {"carbody.bounce": "carbody bounce", "equipment.bounce": "equipment bounce",
             "front_bogie.bounce": "bogies bounce, in-phase"}
    rows = {r.motion: r for r in result.rows}
    for motion, mode in label.items():
        true_shift = 100 * (truth_perturbed[mode].damped_frequency_hz
                            / truth_nominal[mode].damped_frequency_hz - 1)
        assert rows[motion].era_difference_percent == pytest.approx(true_shift, abs=0.5)


@pytest.mark.parametrize("drop_at_s", [0.5005, 2.8137])
def test_drop_instant_between_samples(tmp_path, drop_at_s):
    """The drop may fall between the record's samples: found within one sample (1 ms)."""
    from railmodal.io.readers import read_recording
    from railmodal.vehicle.measured import compare_measured
    from railmodal.vehicle.sensors import load_sensor_layout

    nominal, path, layout, _ = _record(tmp_path, "b", drop_at_s=drop_at_s)
    result = compare_measured(read_recording(path), load_sensor_layout(layout), nominal,
                              CONDITIONS["b"])
    assert result.drop_time_s == pytest.approx(drop_at_s, abs=1.0e-3)
