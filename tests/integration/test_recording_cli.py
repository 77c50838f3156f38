"""``railmodal data info | convert | segment`` end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from railmodal.io.readers import read_recording
from railmodal.io.writers import write_recording
from railmodal.recording import Channel, Recording
from tests._helpers import run_cli

FS = 256.0


@pytest.fixture()
def uff_file(tmp_path):
    rng = np.random.default_rng(3)
    n = int(80 * FS)
    data = rng.standard_normal((3, n))
    data[:, : int(20 * FS)] *= 6.0
    data[2, 5000:5100] = data[2, 4999]
    rec = Recording(
        data=data,
        sample_rate_hz=FS,
        channels=(
            Channel("A1Z", "1", "+z", "g"),
            Channel("A1Y", "1", "+y", "g"),
            Channel("A2Z", "2", "+z", "m/s^2"),
        ),
    )
    path = tmp_path / "run.uff"
    write_recording(rec, path)
    return path, rec


def test_info_lists_channels_and_checks(uff_file):
    path, _ = uff_file
    code, out, err = run_cli(["data", "info", str(path), "--json"])
    assert code == 0, err
    summary = json.loads(out)
    assert summary["n_channels"] == 3 and summary["sample_rate_hz"] == FS
    assert [c["name"] for c in summary["channels"]] == ["A1Z", "A1Y", "A2Z"]
    assert [(c["kind"], c["channel"]) for c in summary["checks"]] == [("dropout", "A2Z")]


def test_info_exits_2_on_nan(tmp_path):
    data = np.ones((2, 100)) * np.arange(100)
    data[1, 7] = np.nan
    write_recording(Recording(data, FS), tmp_path / "n.npz")
    code, out, err = run_cli(["data", "info", str(tmp_path / "n.npz")])
    assert code == 2
    assert "non_finite" in out  # the table is printed first
    assert err.strip().count("\n") == 0 and "channel ch2" in err


def test_convert_segment_channels_and_unit(uff_file, tmp_path):
    path, rec = uff_file
    target = tmp_path / "part.h5"
    code, _, err = run_cli(
        [
            "data",
            "convert",
            str(path),
            str(target),
            "--channels",
            "A1Z,2",
            "--segment",
            "30:40",
            "--unit",
            "m/s^2",
        ]
    )
    assert code == 0, err
    back = read_recording(target)
    assert back.channel_names == ["A1Z", "A2Z"]
    assert back.start_time_s == pytest.approx(30.0)
    assert back.n_samples == int(10 * FS)
    np.testing.assert_allclose(
        back.data[0], rec.data[0, int(30 * FS) : int(40 * FS)] * 9.80665, rtol=1e-12
    )
    assert [c.unit for c in back.channels] == ["m/s^2", "m/s^2"]


def test_segment_auto_and_override(uff_file, tmp_path):
    path, _ = uff_file
    code, out, err = run_cli(
        [
            "data",
            "segment",
            str(path),
            "--auto",
            "--min-length",
            "30",
            "--out",
            str(tmp_path / "s.npz"),
        ]
    )
    assert code == 0, err
    assert "stationary segment 20–80 s (60 s)" in out
    assert "--time 20:80" in out
    assert read_recording(tmp_path / "s.npz").duration_s == pytest.approx(60.0)
    code, out, _ = run_cli(["data", "segment", str(path), "--time", "25:55"])
    assert code == 0 and "(30 s, given)" in out


@pytest.mark.parametrize(
    "args",
    [
        ["data", "info", "missing.uff"],
        ["data", "segment", "{path}"],  # neither --auto nor --time
        ["data", "convert", "{path}", "{tmp}/x.xyz"],
        ["data", "convert", "{path}", "{tmp}/x.npz", "--segment", "40:30"],
        ["data", "convert", "{path}", "{tmp}/x.npz", "--channels", "nope"],
        ["data", "segment", "{path}", "--auto", "--min-length", "79"],
    ],
)
def test_bad_input_exit_2_one_line(uff_file, tmp_path, args):
    path, _ = uff_file
    args = [a.format(path=path, tmp=tmp_path) for a in args]
    code, _, err = run_cli(args)
    assert code == 2
    assert err.startswith("railmodal: error:") and err.count("\n") == 1
