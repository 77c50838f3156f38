"""End to end: a synthetic fleet with known drifting modes through `railmodal batch`."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from railmodal.batch.store import ResultStore
from railmodal.batch.synthetic import FleetSpec
from tests._helpers import batch_run_args, run_cli, write_fleet_inputs

SPEC = FleetSpec(
    vehicles=("V1", "V2"),
    conditions=("AW0",),
    days=3,
    windows_per_recording=4,
    drift_per_day={"V2": (-0.01, 0.0, 0.0)},
)


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    return write_fleet_inputs(SPEC, tmp_path_factory.mktemp("fleet"), baseline_windows=4)


@pytest.fixture(scope="module")
def processed(fleet):
    folder, manifest, config = fleet
    store = folder / "fleet.db"
    code, _, err = run_cli(batch_run_args(manifest, config, store, "--workers", "2"))
    assert code == 0, err
    return store


def test_every_window_done_and_frequencies_match_truth(fleet, processed):
    store = ResultStore(processed, create=False)
    try:
        config_hash = store.latest_config_hash()
        windows = store.window_modes(config_hash)
    finally:
        store.dispose()
    assert len(windows) == SPEC.n_windows == 24
    assert len({(w.path, w.window_index) for w in windows}) == 24
    n_found = 0
    for window in windows:
        day = int(window.path.rsplit("day", 1)[1][:2])
        truth = SPEC.true_frequencies_hz(window.vehicle, window.condition, day)
        for f in window.frequencies_hz:
            error = np.min(np.abs(truth - f) / truth)
            assert error < 0.02, (window.path, f, truth)
        n_found += len(window.frequencies_hz)
        assert window.shapes.shape == (SPEC.n_channels, len(window.frequencies_hz))
    assert n_found >= 0.8 * 3 * 24  # most windows find all three modes


def test_rerun_skips_everything(fleet, processed):
    _, manifest, config = fleet
    code, out, _ = run_cli(
        ["batch", "run", str(manifest), "--config", str(config), "--store", str(processed)]
    )
    assert code == 0 and "24 already stored, 0 done" in out


def test_trends_recover_the_known_drift(fleet, processed, tmp_path):
    _, _, config = fleet
    png, table = tmp_path / "v2.png", tmp_path / "v2.csv"
    code, _, _ = run_cli(
        [
            "batch",
            "trends",
            "--store",
            str(processed),
            "--vehicle",
            "V2",
            "--mode",
            "1",
            "--config",
            str(config),
            "--plot",
            str(png),
            "--csv",
            str(table),
        ]
    )
    assert code == 0 and png.stat().st_size > 10_000
    rows = list(csv.DictReader(table.open()))
    assert len(rows) >= 10 and {r["mode"] for r in rows} == {"1"}
    f = np.array([float(r["frequency_hz"]) for r in rows])
    day = np.array([int(r["recording"].rsplit("day", 1)[1][:2]) for r in rows])
    truth = np.array([SPEC.true_frequencies_hz("V2", "AW0", d)[0] for d in day])
    np.testing.assert_allclose(f, truth, rtol=0.01)
    # least-squares slope in Hz/day against the true −1 %/day of 43.8 Hz
    slope = np.polyfit(day, f, 1)[0]
    assert slope == pytest.approx(-0.438, abs=0.15)


def test_alarms_flag_the_drifting_vehicle_only(processed, fleet):
    _, _, config = fleet
    code, out, _ = run_cli(
        ["batch", "alarms", "--store", str(processed), "--config", str(config), "--fail-on-alarm"]
    )
    assert code == 1
    lines = [line for line in out.splitlines() if "alarm" in line and "│" in line]
    assert lines and all("V2" in line for line in lines)
    assert "V1" not in "".join(lines)


def test_status_and_bad_inputs(processed, fleet, tmp_path):
    _, manifest, config = fleet
    code, out, _ = run_cli(["batch", "status", "--store", str(processed)])
    assert code == 0 and "24 done, 0 failed, 0 pending" in out
    code, _, err = run_cli(["batch", "status", "--store", str(tmp_path / "none.db")])
    assert code == 2 and err.count("\n") == 1 and "no store" in err
    code, _, err = run_cli(
        [
            "batch",
            "run",
            str(manifest),
            "--config",
            str(tmp_path / "x.yaml"),
            "--store",
            str(tmp_path / "n.db"),
        ]
    )
    assert code == 2 and err.count("\n") == 1 and "does not exist" in err
    code, _, err = run_cli(["batch", "trends", "--store", str(processed), "--vehicle", "V9"])
    assert code == 2 and "V9" in err
    code, _, err = run_cli(
        batch_run_args(manifest, config, tmp_path / "n.db", "--scheduler", "nowhere")
    )
    assert code == 2 and "--scheduler" in err
