"""`railmodal oma RECORDING` and `railmodal oma compare` end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from railmodal.cli import cli
from railmodal.oma.synthetic import AmbientSettings, ambient_accelerations, bogie_frame_model


@pytest.fixture(scope="module")
def recording_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("oma") / "bogie.npz"
    record = ambient_accelerations(bogie_frame_model(18, rng=0), AmbientSettings(), rng=21)
    np.savez(path, data=record.data, fs=record.sample_rate_hz,
             channels=np.array([f"acc{i:02d}" for i in range(18)]))
    return path


def _invoke(args):
    return CliRunner().invoke(cli, args, catch_exceptions=False)


def test_oma_run_writes_json_and_diagram(recording_file, tmp_path):
    out, png = tmp_path / "a.json", tmp_path / "a.png"
    result = _invoke(["oma", str(recording_file), "--fmin", "30", "--fmax", "130",
                      "--json", str(out), "--stabilization", str(png)])
    assert result.exit_code == 0, result.output
    doc = json.loads(out.read_text())
    assert doc["channels"] == [f"acc{i:02d}" for i in range(18)]
    assert len(doc["modes"]) == 6
    first = doc["modes"][0]
    for key in ("frequency_hz", "damping_ratio", "frequency_std_hz", "damping_std", "mpc",
                "mpd", "shape"):
        assert key in first
    assert len(first["shape"]) == 18 and len(first["shape"][0]) == 2
    assert doc["settings"]["method"] == "polymax"
    assert doc["settings"]["max_order"] == 64
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert abs(first["frequency_hz"] - 43.8) < 0.3


def test_oma_compare_tabulates_changes(recording_file, tmp_path):
    a = tmp_path / "aw0.json"
    assert _invoke(["oma", str(recording_file), "--method", "ssi", "--fmin", "30", "--fmax",
                    "130", "--json", str(a)]).exit_code == 0
    doc = json.loads(a.read_text())
    for mode in doc["modes"]:  # a stiffer condition: +2 % on every frequency
        mode["frequency_hz"] *= 1.02
    b = tmp_path / "aw3.json"
    b.write_text(json.dumps(doc))
    table = tmp_path / "cmp.json"
    result = _invoke(["oma", "compare", str(a), str(b), "--names", "AW0,AW3",
                      "--json", str(table)])
    assert result.exit_code == 0, result.output
    rows = json.loads(table.read_text())["rows"]
    assert len(rows) == len(doc["modes"])
    changes = [row[4] for row in rows]
    np.testing.assert_allclose(changes, 2.0, atol=1e-9)


def test_group_help_lists_both_forms():
    result = _invoke(["oma", "--help"])
    assert result.exit_code == 0
    assert "compare" in result.output and "RECORDING" in result.output


@pytest.mark.parametrize(
    "args, message",
    [
        (["oma", "missing.npz"], "does not exist"),
        (["oma", "RECFILE", "--refs", "nope"], "nope"),
        (["oma", "compare", "only.json"], "at least two"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, message, recording_file, tmp_path, capfd):
    from railmodal.cli import main

    args = [str(recording_file) if a == "RECFILE" else a for a in args]
    if args[:2] == ["oma", "compare"]:
        (tmp_path / "only.json").write_text("{}")
        args[2] = str(tmp_path / "only.json")
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_npz_without_fs_is_rejected(tmp_path, capfd):
    from railmodal.cli import main

    path = tmp_path / "bad.npz"
    np.savez(path, data=np.zeros((2, 1000)))
    with pytest.raises(SystemExit) as exc:
        main(["oma", str(path)])
    assert exc.value.code == 2
    err = capfd.readouterr().err
    assert "sampling rate" in err or "'fs'" in err
