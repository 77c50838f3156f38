"""``railmodal identify decay`` on an NPZ recording: table, JSON, plots, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from railmodal.cli import cli, main


def _write_decay(path, modes=((1.0, 0.2), (9.0, 0.05)), rate=500.0, duration=8.0):
    rng = np.random.default_rng(0)
    t = np.arange(round(rate * duration)) / rate
    data = np.zeros((4, t.size))
    for damped_hz, zeta in modes:
        wd = 2 * math.pi * damped_hz
        sigma = zeta * wd / math.sqrt(1 - zeta**2)
        shape = rng.standard_normal(4)
        data += np.outer(shape, np.exp(-sigma * t) * np.cos(wd * t + 0.3))
    np.savez(path, data=data, fs=rate, channels=np.array(["a1", "a2", "a3", "a4"]))
    return path


def test_decay_writes_json_with_both_methods_and_plots(tmp_path):
    recording = _write_decay(tmp_path / "drop.npz")
    out = tmp_path / "modes.json"
    plots = tmp_path / "plots"
    result = CliRunner().invoke(
        cli, ["identify", "decay", str(recording), "--json", str(out), "--fmax", "15",
              "--plots", str(plots)],
    )
    assert result.exit_code == 0, result.output
    document = json.loads(out.read_text())
    era = [m for m in document["modes"] if m["method"] == "era"]
    fft = [m for m in document["modes"] if m["method"] == "fft-peak"]
    assert [round(m["damped_frequency_hz"], 3) for m in era] == [1.0, 9.0]
    assert era[0]["damping_ratio"] == pytest.approx(0.2, rel=1e-3)
    assert era[1]["damping_ratio"] == pytest.approx(0.05, rel=1e-3)
    assert len(fft) >= 2
    assert document["channels"] == ["a1", "a2", "a3", "a4"]
    assert sorted(p.name for p in plots.iterdir()) == [
        "decay_spectrum.png", "decay_stabilization.png", "decay_time.png"
    ]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in plots.iterdir())
    assert "era" in result.output and "fft-peak" in result.output


def test_channel_selection_and_start_time(tmp_path):
    recording = _write_decay(tmp_path / "drop.npz")
    out = tmp_path / "modes.json"
    result = CliRunner().invoke(
        cli, ["identify", "decay", str(recording), "--json", str(out), "--channels", "a1,a3",
              "--start", "0.2", "--fmax", "15"],
    )
    assert result.exit_code == 0, result.output
    document = json.loads(out.read_text())
    assert document["channels"] == ["a1", "a3"]
    assert document["start_s"] == 0.2


@pytest.mark.parametrize(
    ("setup", "message"),
    [
        (lambda p: None, "does not exist"),
        (lambda p: p.write_bytes(b"not a zip"), "drop.npz"),
        (lambda p: np.savez(p, data=np.zeros((2, 100))), "drop.npz"),
    ],
)
def test_bad_recordings_exit_2_with_one_line(tmp_path, capsys, setup, message):
    path = tmp_path / "drop.npz"
    setup(path)
    out = tmp_path / "modes.json"
    with pytest.raises(SystemExit) as exc:
        main(["identify", "decay", str(path), "--json", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not out.exists()


def test_unknown_channel_exits_2(tmp_path, capsys):
    recording = _write_decay(tmp_path / "drop.npz")
    with pytest.raises(SystemExit) as exc:
        main(["identify", "decay", str(recording), "--channels", "nope"])
    assert exc.value.code == 2
    assert "nope" in capsys.readouterr().err
