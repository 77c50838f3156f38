"""The `railmodal vehicle` commands: outputs, templates and one-line errors (exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from railmodal.io.vehicle import load_vehicle_file
from railmodal.vehicle.model import build_vehicle_model
from railmodal.vehicle.modes import vehicle_modes
from railmodal.vehicle.presets import load_preset
from tests._helpers import run_cli


def test_modes_writes_json_and_csv(tmp_path):
    json_path, csv_path = tmp_path / "m.json", tmp_path / "out" / "m.csv"
    code, out, _ = run_cli(["vehicle", "modes", "--json", str(json_path), "--csv", str(csv_path)])
    assert code == 0
    assert "carbody bounce" in out
    doc = json.loads(json_path.read_text())
    assert doc["schema_version"] and doc["vehicle"] == "metro"
    assert len(doc["modes"]) == 12
    first = doc["modes"][0]
    assert set(first) >= {
        "label",
        "frequency_hz",
        "damped_frequency_hz",
        "damping_ratio",
        "overdamped",
        "shape",
    }
    assert set(first["shape"]) == set(doc["dof_order"])
    expected = vehicle_modes(build_vehicle_model(load_preset("metro"))).damped
    assert [m["frequency_hz"] for m in doc["modes"]] == pytest.approx(
        list(expected.frequencies_hz), rel=1e-12
    )
    assert csv_path.read_text().count("\n") == 13


def test_template_round_trips_to_the_preset(tmp_path):
    code, out, _ = run_cli(["vehicle", "template", "--preset", "manchester-1"])
    assert code == 0
    path = tmp_path / "v.yaml"
    path.write_text(out)
    assert load_vehicle_file(path) == load_preset("manchester-1")


def test_presets_listed():
    code, out, _ = run_cli(["vehicle", "presets"])
    assert code == 0 and "manchester-1" in out and "metro" in out


@pytest.mark.parametrize(
    ("content", "suffix", "message"),
    [
        ("extends: metro\ncarbody: {mass_kg: -1.0}\n", ".yaml", "carbody.mass_kg"),
        ("extends: metro\nbogie: {roll_inertia_kg_m2: 0}\n", ".yaml", "bogie.roll_inertia_kg_m2"),
        (
            "extends: metro\nsuspension: {primary_stiffness_n_per_m: -5}\n",
            ".yaml",
            "suspension.primary_stiffness_n_per_m",
        ),
        ("extends: metro\ncarbody: {mass_kgs: 1}\n", ".yaml", "carbody.mass_kgs"),
        (
            "extends: metro\nsuspension: {primary_damping_n_s_per_m: .nan}\n",
            ".yaml",
            "primary_damping_n_s_per_m",
        ),
        ("name: x\n", ".yaml", "carbody"),
        ("carbody: [1, 2\n", ".yaml", "not valid YAML"),
        ("extends = 'metro'\n[carbody]\nmass_kg = 'heavy'\n", ".toml", "carbody.mass_kg"),
        ("", ".yaml", "empty"),
        ("extends: tram\n", ".yaml", "extends"),
        ("a: 1\n", ".ini", "unknown configuration format"),
    ],
)
def test_bad_parameter_files_give_one_line_and_exit_2(tmp_path, content, suffix, message):
    path = tmp_path / f"vehicle{suffix}"
    path.write_text(content)
    out_json = tmp_path / "never.json"
    code, _, err = run_cli(["vehicle", "modes", "--vehicle", str(path), "--json", str(out_json)])
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert str(path) in lines[0] and message in lines[0]
    assert "Traceback" not in err
    assert not out_json.exists()


def test_missing_file_and_unknown_preset(tmp_path):
    code, _, err = run_cli(["vehicle", "modes", "--vehicle", str(tmp_path / "nope.yaml")])
    assert code == 2 and "does not exist" in err
    code, _, err = run_cli(["vehicle", "modes", "--preset", "tram"])
    assert code == 2 and "unknown preset" in err


def test_console_script_help_and_version():
    result = subprocess.run(
        [sys.executable, "-m", "railmodal", "--version"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0 and "railmodal" in result.stdout
    result = subprocess.run(
        [sys.executable, "-m", "railmodal", "vehicle", "modes", "--help"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0 and "--vehicle" in result.stdout
