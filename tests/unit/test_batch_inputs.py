"""Batch inputs: window planning, manifests/globs, NPZ reading and the oma.yaml schema."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.batch.config import BatchConfig, WindowConfig, load_batch_config
from railmodal.batch.manifest import expand_glob, read_manifest, resolve_recordings
from railmodal.batch.windows import load_recording, plan_windows, probe_recording
from railmodal.errors import InputError


@settings(max_examples=200, deadline=None)
@given(n=st.integers(0, 20000), fs=st.sampled_from([100.0, 256.0, 400.0, 1024.0]),
       length_s=st.floats(0.2, 5.0), overlap=st.floats(0.0, 0.9))
def test_full_windows_tile_the_record(n, fs, length_s, overlap):
    """Full windows: count = floor((n − L)/hop) + 1, each of length L, starts k·hop."""
    length = round(length_s * fs)
    if length < 16:
        return
    hop = max(1, round(length * (1 - overlap)))
    windows = plan_windows(n, fs, WindowConfig(length_s=length_s, overlap=overlap))
    expected = 0 if n < length else (n - length) // hop + 1
    assert len(windows) == expected
    for k, window in enumerate(windows):
        assert window.index == k
        assert window.start_sample == k * hop
        assert window.n_samples == length
        assert window.stop_sample <= n


def test_trailing_partial_window_kept_above_fraction():
    config = WindowConfig(length_s=1.0, min_length_fraction=0.5)
    windows = plan_windows(2600, 1000.0, config)
    assert [(w.start_sample, w.stop_sample) for w in windows] == [
        (0, 1000), (1000, 2000), (2000, 2600)]
    assert len(plan_windows(2400, 1000.0, config)) == 2


def test_too_short_window_is_an_input_error():
    with pytest.raises(InputError, match=r"windows\.length_s"):
        plan_windows(1000, 10.0, WindowConfig(length_s=1.0))


def _npz(path, n_ch=3, n=800, fs=200.0, **meta):
    data = np.arange(n_ch * n, dtype=float).reshape(n_ch, n)
    np.savez(path, data=data, fs=fs, channels=np.array([f"c{i}" for i in range(n_ch)]), **meta)
    return data


def test_npz_probe_reads_header_and_metadata(tmp_path):
    data = _npz(tmp_path / "a.npz", vehicle="V7", condition="AW2", speed_kmh=95.0,
                timestamp="2026-03-01T10:00:00")
    info = probe_recording(tmp_path / "a.npz")
    assert (info.sample_rate_hz, info.n_samples) == (200.0, 800)
    assert info.channel_names == ("c0", "c1", "c2")
    assert info.metadata == {"vehicle": "V7", "condition": "AW2", "speed_kmh": 95.0,
                             "timestamp": "2026-03-01T10:00:00"}
    recording = load_recording(tmp_path / "a.npz", channels=["c2", "c0"])
    np.testing.assert_array_equal(recording.data, data[[2, 0]])
    assert recording.metadata["vehicle"] == "V7"


def test_npz_without_rate_or_unknown_channel(tmp_path):
    np.savez(tmp_path / "b.npz", data=np.zeros((2, 100)))
    with pytest.raises(InputError, match="fs"):
        probe_recording(tmp_path / "b.npz")
    _npz(tmp_path / "c.npz")
    with pytest.raises(InputError, match="channels"):
        load_recording(tmp_path / "c.npz", channels=["nope"])


def test_csv_manifest_resolves_paths_and_validates(tmp_path):
    (tmp_path / "m.csv").write_text(
        "path,vehicle,bogie,condition,speed_kmh,timestamp,wheel_state\n"
        "r1.npz,V1,B1,AW0,80,2026-01-01T08:00:00,new\n"
        "sub/r2.npz,V1,B2,AW3,,2026-01-02T08:00:00,worn\n")
    entries = read_manifest(tmp_path / "m.csv")
    assert [e.path for e in entries] == [str(tmp_path / "r1.npz"),
                                         str(tmp_path / "sub" / "r2.npz")]
    assert entries[0].speed_kmh == 80.0 and entries[1].speed_kmh is None
    assert entries[1].condition == "AW3" and entries[1].wheel_state == "worn"


@pytest.mark.parametrize(("text", "match"), [
    ("path,vehicle,load\nr.npz,V1,x\n", "row 1.*load.*unknown column"),
    ("path,condition\nr.npz,AW5\n", "row 1.*condition"),
    ("path,timestamp\nr.npz,yesterday\n", "ISO 8601"),
    ("path,speed_kmh\nr.npz,-3\n", "speed_kmh"),
    ("path\nr.npz\nr.npz\n", "listed twice"),
    ("vehicle\nV1\n", "'path' column"),
])
def test_bad_manifest_rows_name_the_row_and_field(tmp_path, text, match):
    (tmp_path / "m.csv").write_text(text)
    with pytest.raises(InputError, match=match):
        read_manifest(tmp_path / "m.csv")


def test_yaml_manifest_and_glob(tmp_path):
    _npz(tmp_path / "x1.npz", vehicle="V1", condition="AW1")
    _npz(tmp_path / "x2.npz", vehicle="V2")
    (tmp_path / "m.yaml").write_text(
        "recordings:\n  - {path: x1.npz, vehicle: V9, condition: AW1, speed_kmh: 60}\n")
    assert read_manifest(tmp_path / "m.yaml")[0].vehicle == "V9"
    entries = resolve_recordings(str(tmp_path / "x*.npz"))
    assert [(e.vehicle, e.condition) for e in entries] == [("V1", "AW1"), ("V2", "")]
    with pytest.raises(InputError, match="no recording matches"):
        expand_glob(str(tmp_path / "none*.npz"))


def test_config_schema_and_hash(tmp_path):
    path = tmp_path / "oma.yaml"
    path.write_text("oma: {max_order: 12, fmin_hz: 30, fmax_hz: 120, "
                    "stabilization: {frequency_tolerance: 0.02}}\nwindows: {length_s: 8}\n")
    config = load_batch_config(path)
    settings_ = config.oma.to_settings()
    assert settings_.max_order == 12 and settings_.criteria.frequency_tolerance == 0.02
    # tracking and alarm settings do not change the analysis hash; OMA settings do
    other = config.model_copy(update={"tracking": config.tracking.model_copy(
        update={"min_mac": 0.5})})
    assert other.config_hash() == config.config_hash()
    changed = BatchConfig.model_validate({"oma": {"max_order": 13, "fmin_hz": 30,
                                                  "fmax_hz": 120}, "windows": {"length_s": 8}})
    assert changed.config_hash() != config.config_hash()
    assert len(config.config_hash()) == 64


@pytest.mark.parametrize(("text", "match"), [
    ("oma: {max_ordr: 3}\n", "oma.max_ordr.*unknown key"),
    ("windows: {overlap: 1.5}\n", "windows.overlap"),
    ("oma: {stabilization: {bogus: 1}}\n", "oma.stabilization"),
    ("alarms: {avoid_bands_hz: [[50, 40]]}\n", "alarms.avoid_bands_hz"),
    ("oma: {fmin_hz: 50, fmax_hz: 40}\n", "fmin_hz"),
])
def test_bad_config_is_one_line_error(tmp_path, text, match):
    path = tmp_path / "oma.yaml"
    path.write_text(text)
    with pytest.raises(InputError, match=match) as info:
        load_batch_config(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)


def test_default_config_is_valid():
    settings_ = BatchConfig().oma.to_settings()
    assert settings_.method == "polymax" and not math.isnan(settings_.window_end)
