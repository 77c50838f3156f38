"""`railmodal oma` never reports a mode from garbage, and says why in one line.

Constant, white-noise and too-short records give no mode with every method; the CLI
refuses (exit 2, one line) and prints the recording's own check findings; bad options blame
the right field; the JSON never holds a bare NaN.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from railmodal.errors import InputError
from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
from railmodal.oma.synthetic import AmbientSettings, ModalModel, ambient_accelerations

METHODS = ("polymax", "ssi", "fdd")


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "railmodal", "oma", *args],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def _one_line_error(done: subprocess.CompletedProcess) -> str:
    assert done.returncode == 2, (done.stdout, done.stderr)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, done.stderr
    return lines[0]


def _two_mode_record(duration_s: float, seed: int = 0):
    model = ModalModel(
        np.array([20.0, 35.0]),
        np.array([0.01, 0.015]),
        np.array([[1.0, 0.6], [0.7, -1.0], [0.3, 0.8], [-0.5, 0.4]]),
    )
    return ambient_accelerations(
        model, AmbientSettings(sample_rate_hz=256.0, duration_s=duration_s), rng=seed
    )


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("garbage")
    rng = np.random.default_rng(3)
    out = {
        "constant": (np.full((4, 20_000), 0.25), 200.0),
        "white": (rng.standard_normal((6, 60_000)), 200.0),
    }
    short = _two_mode_record(1.0)
    out["short"] = (short.data, short.sample_rate_hz)
    good = _two_mode_record(120.0, seed=4)
    dead = good.data.copy()
    dead[2] = 0.0
    out["dead"] = (dead, good.sample_rate_hz)
    paths = {}
    for name, (data, fs) in out.items():
        paths[name] = root / f"{name}.npz"
        np.savez(paths[name], data=data, fs=fs)
    return paths


@pytest.mark.parametrize("method", METHODS)
def test_constant_record_is_refused(method):
    with pytest.raises(InputError, match="constant"):
        operational_modal_analysis(np.ones((4, 20_000)), 200.0, OmaSettings(method=method))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("band", [(None, None), (5.0, 50.0)])
def test_white_noise_gives_no_mode(method, band):
    data = np.random.default_rng(7).standard_normal((6, 60_000))
    result = operational_modal_analysis(
        data, 200.0, OmaSettings(method=method, fmin_hz=band[0], fmax_hz=band[1])
    )
    assert len(result.modes) == 0


@pytest.mark.parametrize("method", METHODS)
def test_one_second_of_a_20_35_hz_system_is_refused(method):
    record = _two_mode_record(1.0)
    for band in ((None, None), (10.0, 50.0)):
        with pytest.raises(InputError, match="too short"):
            operational_modal_analysis(
                record, settings=OmaSettings(method=method, fmin_hz=band[0], fmax_hz=band[1])
            )


@pytest.mark.parametrize("method", METHODS)
def test_the_same_system_recorded_long_enough_is_identified(method):
    # the control: refusing the 1 s record is not refusing the system
    record = _two_mode_record(120.0, seed=4)
    result = operational_modal_analysis(
        record, settings=OmaSettings(method=method, fmin_hz=10.0, fmax_hz=50.0)
    )
    found = result.modes.frequencies_hz
    assert found.size == 2, found
    np.testing.assert_allclose(found, [20.0, 35.0], rtol=0.005)
    assert all(
        m.extra["significance_db"] > result.modes.metadata["noise_edge_db"] + 6
        for m in result.modes
    )


def test_cli_refusals_are_one_line(files):
    line = _one_line_error(_cli(str(files["constant"]), "--method", "fdd"))
    assert "constant" in line
    for method in METHODS:
        line = _one_line_error(_cli(str(files["white"]), "--method", method))
        assert "no identifiable mode" in line
    line = _one_line_error(_cli(str(files["short"]), "--fmin", "10", "--fmax", "50"))
    assert "too short" in line
    line = _one_line_error(_cli(str(files["white"]), "--n-refs", "9"))
    assert "n_references" in line and "6 channels" in line
    line = _one_line_error(_cli(str(files["white"]), "--fmin", "-5"))
    assert "fmin" in line and "fmax" not in line.split(":")[-2]
    line = _one_line_error(_cli(str(files["white"]), "--n-lags", "3"))
    assert "n-lags" in line


def test_cli_prints_check_findings_and_writes_strict_json(files, tmp_path):
    out = tmp_path / "dead.json"
    done = _cli(
        str(files["dead"]), "--fmin", "10", "--fmax", "50", "--method", "fdd", "--json", str(out)
    )
    assert done.returncode == 0, done.stderr
    assert "zero_variance" in done.stdout  # the reader's check of the dead channel
    text = out.read_text()

    def refuse(token: str) -> float:
        raise AssertionError(f"bare {token} in the JSON")

    doc = json.loads(text, parse_constant=refuse)
    assert len(doc["modes"]) == 2
    assert doc["modes"][0]["frequency_std_hz"] is None  # FDD has no spread: null, not NaN
    assert doc["metadata"]["constant_channels"] == ["ch3"]
    # the dead channel is left out of the fit: its shape entry is exactly zero
    assert doc["modes"][0]["shape"][2] == [0.0, 0.0]


def test_cli_n_lags_sets_the_lags(files, tmp_path):
    out = tmp_path / "lags.json"
    done = _cli(
        str(files["dead"]), "--fmin", "10", "--fmax", "50", "--n-lags", "300", "--json", str(out)
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(out.read_text())["metadata"]["n_lags"] == 300


@pytest.mark.parametrize("method", METHODS)
def test_records_just_long_enough_are_analysed_or_refused_in_words(method):
    # 1.5 s at 40–130 Hz: 60 periods of fmin, the shortest record the lag rule accepts.
    # PolyMAX/SSI analyse it (lags and model order adapted); FDD cannot resolve a bell in
    # 12 segments and says so. No internal message ("n_lags must be within …", "not
    # positive definite") may reach the user.
    model = ModalModel(
        np.array([60.0, 95.0]),
        np.array([0.01, 0.015]),
        np.array([[1.0, 0.6], [0.7, -1.0], [0.3, 0.8], [-0.5, 0.4]]),
    )
    record = ambient_accelerations(model, AmbientSettings(duration_s=1.5), rng=1)
    settings = OmaSettings(method=method, fmin_hz=40.0, fmax_hz=130.0)
    if method == "fdd":
        with pytest.raises(InputError, match="too short for FDD"):
            operational_modal_analysis(record, settings=settings)
        return
    result = operational_modal_analysis(record, settings=settings)
    for f in result.modes.frequencies_hz:  # whatever is reported is a true mode
        assert min(abs(f - 60.0) / 60.0, abs(f - 95.0) / 95.0) <= 0.005, f
