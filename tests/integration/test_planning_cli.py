"""``railmodal plan``: plan files, the template, the quick form, outputs and bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from railmodal.io.plan import load_plan_file, template_text
from railmodal.modal import Mode, ModeSet
from railmodal.planning.schema import parse_orders, parse_range
from tests._helpers import run_cli


def _modeset(path: Path, freqs, labels=None):
    modes = tuple(
        Mode(f, 0.01, np.array([1.0, 0.5]), label=(labels or [""] * len(freqs))[i])
        for i, f in enumerate(freqs)
    )
    path.write_text(json.dumps(ModeSet(modes, ("a", "b"), source="test").to_dict()))
    return path


PLAN = """
speed_kmh: {start: 100, stop: 120, step: 5}
diameter_m: [0.80, 0.84]
excitations:
  - {kind: wheel_polygon, orders: "1-5"}
  - {kind: gear_mesh, gear_ratio: 6.3, pinion_teeth: 16, orders: [1]}
components:
  - name: bogie frame
    criteria: [eq11]
    conditions:
      - {name: AW0, modes_file: aw0.json, max_modes: 2}
      - {name: AW3, modes: [46.158, {frequency_hz: 84.0, label: bending}]}
"""


def test_template_prints_a_valid_plan(tmp_path):
    code, out, _ = run_cli(["plan", "template"])
    assert code == 0
    assert out == template_text()
    path = tmp_path / "plan.yaml"
    path.write_text(out)
    plan = load_plan_file(path)
    assert plan.evaluate().n_checks > 0


def test_plan_file_with_all_outputs(tmp_path):
    _modeset(tmp_path / "aw0.json", [0.5e-3 + 43.829, 61.0, 82.8], ["torsion", "b", "c"])
    plan = tmp_path / "plan.yaml"
    plan.write_text(PLAN)
    out_json, out_csv, out_png = tmp_path / "o.json", tmp_path / "o.csv", tmp_path / "o.png"
    code, out, err = run_cli(
        ["plan", str(plan), "--json", str(out_json), "--csv", str(out_csv), "--chart", str(out_png)]
    )
    assert code == 0, err
    doc = json.loads(out_json.read_text())
    n = 6 * 5 * 2 * 2  # lines × speeds × diameters × modes, one criterion, per condition
    assert len(doc["checks"]) == 2 * n
    with out_csv.open() as handle:
        assert len(list(csv.DictReader(handle))) == 2 * n
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert {c["condition"] for c in doc["components"]} == {"AW0", "AW3"}
    assert doc["components"][0]["modes"][0]["label"] == "torsion"
    assert "AW0" in out and "AW3" in out


def test_toml_plan_file(tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text("""title = "frame"
speed_kmh = [100.0]
diameter_m = 0.84
[[excitations]]
kind = "wheel_polygon"
orders = "3-5"
[[components]]
name = "bogie frame"
criteria = ["eq11"]
modes = [43.829, 61.0]
""")
    out_json = tmp_path / "t.json"
    code, out, err = run_cli(["plan", str(plan), "--json", str(out_json)])
    assert code == 0, err
    doc = json.loads(out_json.read_text())
    assert doc["title"] == "frame" and out.startswith("frame")
    failed = {(r["order"], r["mode_frequency_hz"]) for r in doc["checks"] if not r["passed"]}
    assert failed == {(4, 43.829), (5, 61.0)}


def test_fail_on_conflict_exit_code():
    code, _, _ = run_cli(
        ["plan", "--mode", "43.829", "--speed", "100", "--orders", "4", "--fail-on-conflict"]
    )
    assert code == 1
    code, _, _ = run_cli(
        ["plan", "--mode", "43.829", "--speed", "100", "--orders", "1", "--fail-on-conflict"]
    )
    assert code == 0


def test_quick_form_with_mode_files_and_diameter_range(tmp_path):
    f0 = _modeset(tmp_path / "AW0.json", [43.829, 61.0])
    f3 = _modeset(tmp_path / "AW3.json", [46.158])
    out_json = tmp_path / "q.json"
    code, _, err = run_cli(
        [
            "plan",
            "--modes",
            str(f0),
            "--modes",
            str(f3),
            "--speed",
            "100:120:10",
            "--diameter",
            "0.77:0.84:0.035",
            "--orders",
            "3-5",
            "--criterion",
            "eq11",
            "--json",
            str(out_json),
        ]
    )
    assert code == 0, err
    doc = json.loads(out_json.read_text())
    assert doc["diameters_m"] == pytest.approx([0.77, 0.805, 0.84])
    assert len(doc["checks"]) == 3 * 3 * 3 * (2 + 1)


BAD_PLANS = {
    "unknown criterion": (
        "speed_kmh: 100\nexcitations: [{kind: wheel_polygon}]\n"
        "components: [{name: f, criteria: [eq12], modes: [43.8]}]\n",
        "components.0.criteria.0",
        "unknown criterion 'eq12'",
    ),
    "negative speed": (
        "speed_kmh: {start: -10, stop: 120, step: 1}\nexcitations: [{kind: wheel_polygon}]\n"
        "components: [{name: f, modes: [43.8]}]\n",
        "speed_kmh",
        "start must be a number within 0–600 km/h",
    ),
    "missing mode file": (
        "speed_kmh: 100\nexcitations: [{kind: wheel_polygon}]\n"
        "components: [{name: f, modes_file: nowhere.json}]\n",
        "components.0.modes_file",
        "does not exist",
    ),
    "unknown key": (
        "speed_kmh: 100\nspeeds: 3\nexcitations: [{kind: wheel_polygon}]\n"
        "components: [{name: f, modes: [43.8]}]\n",
        "speeds",
        "unknown key",
    ),
    "unknown excitation": (
        "speed_kmh: 100\nexcitations: [{kind: magnet}]\ncomponents: [{name: f, modes: [4]}]\n",
        "excitations",
        "(item 1)",
    ),
    "bad orders": (
        "speed_kmh: 100\nexcitations: [{kind: wheel_polygon, orders: '5-1'}]\n"
        "components: [{name: f, modes: [43.8]}]\n",
        "excitations.0.orders",
        "backwards",
    ),
    "zero diameter": (
        "speed_kmh: 100\ndiameter_m: 0\nexcitations: [{kind: wheel_polygon}]\n"
        "components: [{name: f, modes: [43.8]}]\n",
        "diameter_m",
        "expected numbers within 0.3–1.5 m",
    ),
    "bad yaml": ("speed_kmh: [100\n", "", "not valid YAML"),
    "84 m wheel": (
        "speed_kmh: 100\ndiameter_m: 84\nexcitations: [{kind: wheel_polygon}]\n"
        "components: [{name: f, modes: [43.8]}]\n",
        "diameter_m",
        "within 0.3–1.5 m",
    ),
    "duplicate key": (
        "speed_kmh: 100\nspeed_kmh: 120\nexcitations: [{kind: wheel_polygon}]\n"
        "components: [{name: f, modes: [43.8]}]\n",
        "",
        "key 'speed_kmh' given twice (lines 1 and 2)",
    ),
    "boolean speed": (
        "speed_kmh: true\nexcitations: [{kind: wheel_polygon}]\n"
        "components: [{name: f, modes: [43.8]}]\n",
        "speed_kmh",
        "expected a number, got a boolean",
    ),
    "no modes left": (
        "speed_kmh: 100\nexcitations: [{kind: wheel_polygon}]\n"
        "components: [{name: f, modes: [43.8], frequency_range_hz: [50, 60]}]\n",
        "components.0",
        "no mode left",
    ),
}


@pytest.mark.parametrize("name", sorted(BAD_PLANS))
def test_bad_plan_files_give_one_line_and_exit_2(name, tmp_path):
    text, field, message = BAD_PLANS[name]
    plan = tmp_path / "bad.yaml"
    plan.write_text(text)
    out_json = tmp_path / "never.json"
    code, _, err = run_cli(["plan", str(plan), "--json", str(out_json)])
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "bad.yaml" in lines[0] and message in lines[0]
    if field:
        assert f"'{field}" in lines[0]
    assert "Traceback" not in err
    assert not out_json.exists()


def test_bad_mode_file_content(tmp_path):
    (tmp_path / "aw0.json").write_text("{not json")
    plan = tmp_path / "plan.yaml"
    plan.write_text(
        "speed_kmh: 100\nexcitations: [{kind: wheel_polygon}]\n"
        "components: [{name: f, modes_file: aw0.json}]\n"
    )
    code, _, err = run_cli(["plan", str(plan)])
    assert code == 2 and "aw0.json" in err and "not valid JSON" in err


@pytest.mark.parametrize(
    "args, message",
    [
        (["plan"], "give a plan file"),
        (["plan", "--mode", "43.8"], "--speed"),
        (["plan", "--mode", "43.8", "--speed", "120:100"], "below start"),
        (["plan", "--mode", "43.8", "--speed", "-5"], "≥ 0"),
        (["plan", "--mode", "43.8", "--speed", "100", "--orders", "x"], "orders"),
        (["plan", "--mode", "43.8", "--speed", "100", "--criterion", "eq99"], "unknown criterion"),
        (["plan", "--mode", "-43.8", "--speed", "100"], "> 0 Hz"),
        (["plan", "--modes", "missing.json", "--speed", "100"], "does not exist"),
        (["plan", "nowhere.yaml"], "does not exist"),
    ],
)
def test_bad_quick_form(args, message):
    code, _, err = run_cli(args)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1


def test_plan_file_and_mode_are_exclusive(tmp_path):
    plan = tmp_path / "p.yaml"
    plan.write_text(template_text())
    code, _, err = run_cli(["plan", str(plan), "--mode", "43.8"])
    assert code == 2 and "not both" in err


def test_grid_parsers():
    np.testing.assert_allclose(parse_range("100:120", "s", 1.0, 0.0), np.arange(100, 121))
    np.testing.assert_allclose(
        parse_range("0.77:0.84:0.03", "d", 0.01, 0.0), [0.77, 0.80, 0.83, 0.84]
    )
    assert parse_orders("1-3,7") == (1, 2, 3, 7)
    assert parse_orders([2, 4]) == (2, 4)
