"""Inputs that used to be accepted silently or refused wrongly (issue 16): bounds and
strict types in parameter files, duplicate YAML keys, option values, tolerant readers,
correlation without common coordinates, NaN-free JSON, messages without internals."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from scipy.io import wavfile

from railmodal.errors import InputError
from railmodal.io.config import load_config_file, validate_model
from railmodal.io.readers import read_recording
from railmodal.io.readers._common import printed_resolution, time_rate
from railmodal.io.results import write_json
from tests._helpers import run_cli


def _one_line(code, err, *words):
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and lines[0].startswith("railmodal: error:"), err
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert "function-after" not in lines[0] and "field 'None'" not in lines[0]
    return lines[0]


# --- parameter files -------------------------------------------------------------------
@pytest.fixture(scope="module")
def vehicle_text():
    from railmodal.vehicle.params import parameter_template
    from railmodal.vehicle.presets import preset_data

    return parameter_template(preset_data("metro"))


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("  mass_kg: 22000.0", "  mass_kg: true", ("carbody.mass_kg", "got a boolean")),
        (
            "  mass_kg: 22000.0",
            "  mass_kg: 1.0e308",
            ("carbody.mass_kg", "between 0.001 and 1e+06 kg"),
        ),
        (
            "  primary_stiffness_n_per_m: 1700000.0",
            "  primary_stiffness_n_per_m: 1.0e308",
            ("suspension.primary_stiffness_n_per_m", "1e+12 N/m"),
        ),
        (
            "  primary_stiffness_n_per_m: 1700000.0",
            "  primary_stiffness_n_per_m: -5.0",
            ("primary_stiffness_n_per_m", "got -5"),
        ),
        # denormal values passed the old open "> 0" bounds and reached the eigen solver
        # (exit 1: "the model has a mechanism", or a LAPACK failure)
        (
            "  primary_stiffness_n_per_m: 1700000.0",
            "  primary_stiffness_n_per_m: 1.0e-320",
            ("suspension.primary_stiffness_n_per_m", "between 1 and 1e+12 N/m"),
        ),
        (
            "  roll_inertia_kg_m2: 29300.0",
            "  roll_inertia_kg_m2: 1.0e-320",
            ("carbody.roll_inertia_kg_m2", "between 0.001 and 1e+08"),
        ),
        (
            "  bogie_semi_distance_m: 6.3",
            "  bogie_semi_distance_m: 1.0e-320",
            ("geometry.bogie_semi_distance_m", "between 0.001 and 100 m"),
        ),
    ],
)
def test_vehicle_parameter_bounds_and_types(tmp_path, vehicle_text, old, new, words):
    assert old in vehicle_text
    path = tmp_path / "v.yaml"
    path.write_text(vehicle_text.replace(old, new, 1))
    code, _, err = run_cli(["vehicle", "modes", "--vehicle", path])
    _one_line(code, err, "v.yaml", *words)


def test_duplicate_yaml_keys_name_both_lines(tmp_path, vehicle_text):
    path = tmp_path / "v.yaml"
    path.write_text(vehicle_text + "name: second\n")
    first = next(
        i for i, line in enumerate(vehicle_text.splitlines(), 1) if line.startswith("name:")
    )
    last = len(vehicle_text.splitlines()) + 1
    code, _, err = run_cli(["vehicle", "modes", "--vehicle", path])
    _one_line(code, err, f"key 'name' given twice (lines {first} and {last})")
    nested = tmp_path / "n.yaml"
    nested.write_text("a:\n  b: 1\n  b: 2\n")
    with pytest.raises(InputError, match=r"key 'b' given twice \(lines 2 and 3\)"):
        load_config_file(nested)


def test_fe_material_bounds_and_booleans(tmp_path):
    from railmodal.fem.config import FEConfig

    base = {
        "mesh": "frame.inp",
        "material": {"youngs_modulus_pa": 2.1e11, "poisson_ratio": 0.3, "density_kg_m3": 7850},
    }
    validate_model(FEConfig, base, "fe.yaml")
    for key, value, word in (
        ("youngs_modulus_pa", 1e300, "Young's modulus"),
        ("density_kg_m3", True, "boolean"),
        ("density_kg_m3", 1e9, "density"),
    ):
        bad = json.loads(json.dumps(base))
        bad["material"][key] = value
        with pytest.raises(InputError, match=word) as info:
            validate_model(FEConfig, bad, "fe.yaml")
        assert f"field 'material.{key}'" in str(info.value)


def test_batch_config_refuses_booleans(tmp_path):
    from railmodal.batch.config import load_batch_config

    path = tmp_path / "oma.yaml"
    path.write_text("windows:\n  length_s: true\n")
    with pytest.raises(InputError, match=r"field 'windows.length_s': expected a number"):
        load_batch_config(path)


def test_manifest_errors_name_their_row(tmp_path):
    from railmodal.batch.manifest import read_manifest

    for name in ("a.npz", "b.npz"):
        np.savez(tmp_path / name, data=np.zeros((1, 10)), fs=100.0)
    manifest = tmp_path / "m.csv"
    manifest.write_text("path,speed_kmh\na.npz,80\nb.npz,9000\n")
    with pytest.raises(InputError, match=r"row 2.*speed_kmh.*0 and 600 km/h") as info:
        read_manifest(manifest)
    assert "m.csv row 2" in str(info.value)
    manifest.write_text("path,wheel_diameter_m\na.npz,0.84\nb.npz,84\n")
    with pytest.raises(InputError, match=r"wheel diameter between 0\.3 and 1\.5 m"):
        read_manifest(manifest)
    manifest.write_text("path\na.npz\nb.npz\na.npz\n")
    with pytest.raises(InputError, match=r"listed twice \(rows 1 and 3\)"):
        read_manifest(manifest)


@pytest.mark.parametrize(
    "args",
    [
        ["--mode", "10", "--speed", "100", "--diameter", "1e9"],
        ["--mode", "10", "--speed", "100", "--diameter", "84"],
        ["--mode", "10", "--speed", "100:2000"],
    ],
)
def test_plan_options_are_bounded(args):
    code, _, err = run_cli(["plan", *args])
    _one_line(code, err, "expected values within")


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--decimate", "0"),
        ("--decimate", "-3"),
        ("--lowpass", "0"),
        ("--highpass", "-1"),
        ("--resample", "nan"),
    ],
)
def test_data_convert_refuses_meaningless_options(tmp_path, option, value):
    source = tmp_path / "r.npz"
    np.savez(source, data=np.random.default_rng(0).standard_normal((1, 500)), fs=100.0)
    target = tmp_path / "out.csv"
    code, _, err = run_cli(["data", "convert", source, target, option, value])
    _one_line(code, err, option)
    assert not target.exists()


# --- readers ------------------------------------------------------------------------------
def test_printed_resolution():
    # the column's most significant digits (6) apply to every value (%g drops zeros)
    np.testing.assert_allclose(
        printed_resolution(["12.3457", "0.3", "0", "1.5e-03"]), [5e-5, 5e-7, 0.0, 5e-9]
    )
    np.testing.assert_allclose(printed_resolution(["3,25", "7"]), [5e-3, 5e-3])


@pytest.mark.slow
def test_spreadsheet_csv_time_column_is_accepted_with_an_estimated_rate(tmp_path):
    rate = 2048.0
    t = np.arange(round(rate * 30)) / rate
    x = np.sin(2 * math.pi * 5 * t)
    path = tmp_path / "sheet.csv"
    path.write_text(
        "time [s],a1 [m/s^2]\n"
        + "".join(f"{ti:.6g},{xi:.6g}\n" for ti, xi in zip(t, x, strict=True))
    )
    recording = read_recording(path)
    assert recording.sample_rate_hz == pytest.approx(rate, rel=1e-9)
    assert recording.metadata["sample_rate_estimated"] is True
    assert "estimated" in recording.metadata["sample_rate_note"]
    # a real gap (0.4 ms at 2048 Hz) is still refused: it is far beyond the rounding
    times = [f"{ti:.6g}" for ti in t]
    times[20000] = f"{t[20000] + 0.0004:.6g}"
    (tmp_path / "gap.csv").write_text(
        "time [s],a1\n" + "".join(f"{ti},{xi:.6g}\n" for ti, xi in zip(times, x, strict=True))
    )
    with pytest.raises(InputError, match="not evenly sampled"):
        read_recording(tmp_path / "gap.csv")


def test_exact_time_column_is_not_estimated():
    t = np.arange(100) / 100.0
    assert time_rate(t, "x", resolution_s=printed_resolution([f"{v:.6g}" for v in t])) == (
        100.0,
        False,
    )


def test_wav_shorter_than_its_header_is_read_with_a_warning(tmp_path):
    x = (np.sin(np.arange(8000) / 5) * 20000).astype(np.int16)
    wavfile.write(tmp_path / "full.wav", 8000, np.stack([x, x], 1))
    raw = (tmp_path / "full.wav").read_bytes()
    (tmp_path / "cut.wav").write_bytes(raw[: 44 + 239 * 4])
    recording = read_recording(tmp_path / "cut.wav")
    assert recording.n_samples == 239
    assert "promises 8000 frames" in recording.metadata["reader_warning"]
    assert "reader_warning" not in read_recording(tmp_path / "full.wav").metadata
    code, _, err = run_cli(["data", "info", tmp_path / "cut.wav"])
    assert code == 0
    assert "warning" in err and "holds 239" in err


def test_uff_text_error_quotes_the_text_as_written(tmp_path):
    from railmodal.io.writers import write_recording
    from railmodal.recording import Recording

    rec = Recording(data=np.random.default_rng(0).standard_normal((1, 64)), sample_rate_hz=100.0)
    write_recording(rec, tmp_path / "ok.uff", binary=False)
    lines = (tmp_path / "ok.uff").read_text().splitlines(keepends=True)
    lines[13] = "  abcdefghijkl\n"
    (tmp_path / "text.uff").write_text("".join(lines))
    with pytest.raises(InputError, match="'abcdefghijkl' is not a number"):
        read_recording(tmp_path / "text.uff")


# --- correlation and JSON ---------------------------------------------------------------
def _modes(path, coords, freqs):
    document = {
        "modes": [
            {
                "frequency_hz": f,
                "damping_ratio": 0.02,
                "shape": {c: [(1.0 + i) * (-1) ** k, 0.0] for k, c in enumerate(coords)},
            }
            for i, f in enumerate(freqs)
        ]
    }
    path.write_text(json.dumps(document))
    return path


def test_correlate_refuses_sets_without_common_coordinates(tmp_path):
    test = _modes(tmp_path / "test.json", ["s1:z", "s2:z", "s3:z"], [10.0, 20.0])
    fe = _modes(tmp_path / "fe.json", ["n7:z", "n8:z", "n9:z"], [1800.0, 21.0])
    code, _, err = run_cli(["correlate", test, fe])
    _one_line(code, err, "share 0 coordinate", "--method frequency")
    code, _, err = run_cli(["correlate", test, fe, "--method", "frequency"])
    assert code == 0, err
    # and oma compare refuses the same input too
    code, _, err = run_cli(["oma", "compare", test, fe])
    assert code == 2


def test_json_writers_never_write_a_bare_nan(tmp_path):
    path = tmp_path / "x.json"
    write_json(
        path, {"a": np.float64("nan"), "b": [np.float32("inf"), 1.0], "c": np.array([np.nan, 2.0])}
    )
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == {"a": None, "b": [None, 1.0], "c": [None, 2.0]}
    record = tmp_path / "r.npz"
    np.savez(record, data=np.ones((2, 100)), fs=100.0)
    _, out, _ = run_cli(["data", "info", record, "--json"])
    assert "NaN" not in out
    json.loads(out)


def test_yaml_loader_is_safe(tmp_path):
    path = tmp_path / "evil.yaml"
    path.write_text("a: !!python/object/apply:os.system ['true']\n")
    with pytest.raises(InputError):
        load_config_file(path)
    assert yaml.__name__ == "yaml"


def test_control_characters_in_a_key_stay_on_one_line(tmp_path):
    from railmodal.batch.config import load_batch_config

    path = tmp_path / "oma.yaml"
    path.write_text('oma:\n  "\\n\\r": null\n')
    with pytest.raises(InputError) as info:
        load_batch_config(path)
    assert "\n" not in str(info.value) and "\r" not in str(info.value)
    assert "field 'oma.\\n\\r'" in str(info.value)
