"""Batch robustness: a driver killed with SIGKILL leaves no process behind (5 times), a
replaced recording is processed again, concurrent drivers split the windows, bad stores and
runs without windows or with failed windows give one line and a non-zero exit."""

from __future__ import annotations

import os
import re
import signal
import sqlite3
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from railmodal.batch.store import ResultStore
from railmodal.batch.synthetic import FleetSpec, fast_config_text, write_fleet
from tests._helpers import (
    batch_run_command,
    done_windows,
    run_cli,
    subprocess_env,
    write_fleet_inputs,
)

SPEC = FleetSpec(
    vehicles=("V1", "V2"), conditions=("AW0",), days=2, windows_per_recording=12, seed=5
)


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    return write_fleet_inputs(SPEC, tmp_path_factory.mktemp("robust-fleet"))


def _session_members(sid: int) -> list[tuple[int, str, str]]:
    """(pid, state, command) of every live process of session ``sid`` (zombies excluded)."""
    members = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except (OSError, IndexError):
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            members.append((int(entry.name), fields[0], cmdline[:100]))
    return members


def _helpers_running(sid: int, driver: int) -> bool:
    return any(pid != driver for pid, _, _ in _session_members(sid))


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_killing_the_driver_five_times_leaves_no_process(fleet):
    folder, manifest, config = fleet
    store = folder / "killed.db"
    kills = []
    for _ in range(5):
        before = done_windows(store)
        proc = subprocess.Popen(
            batch_run_command(manifest, config, store, "--workers", "1", "--block-size", "1"),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            env=subprocess_env(),
            start_new_session=True,
        )
        sid = proc.pid
        try:
            deadline = time.monotonic() + 120
            # kill while the pool works: helpers running and at least one new window stored
            while (
                time.monotonic() < deadline
                and proc.poll() is None
                and not (_helpers_running(sid, proc.pid) and done_windows(store) > before)
            ):
                time.sleep(0.02)
            assert proc.poll() is None, "the run ended before it could be killed"
            helpers = [m for m in _session_members(sid) if m[0] != proc.pid]
            assert helpers, "no worker process to orphan"
            os.kill(proc.pid, signal.SIGKILL)  # the driver only, not its process group
            proc.wait(30)
            deadline = time.monotonic() + 15
            while _session_members(sid) and time.monotonic() < deadline:
                time.sleep(0.1)
            left = _session_members(sid)
            kills.append((done_windows(store), len(helpers), left))
            assert not left, f"processes of the killed driver still run: {left}"
        finally:
            if _session_members(sid):
                os.killpg(sid, signal.SIGKILL)
    assert len(kills) == 5
    result = subprocess.run(
        batch_run_command(manifest, config, store, "--workers", "2"),
        capture_output=True,
        text=True,
        env=subprocess_env(),
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert done_windows(store) == SPEC.n_windows


def _summary(text: str) -> dict[str, int]:
    match = re.search(r"(\d+) already stored, (\d+) done, (\d+) failed, (\d+) left", text)
    assert match, text
    return dict(zip(("stored", "done", "failed", "left"), map(int, match.groups()), strict=True))


def test_concurrent_drivers_split_the_windows(fleet):
    folder, manifest, config = fleet
    store = folder / "concurrent.db"
    command = [
        a
        for a in batch_run_command(manifest, config, store, "--workers", "1", "--block-size", "2")
        if a != "-q"
    ]
    procs = [
        subprocess.Popen(
            command,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=subprocess_env(),
            start_new_session=True,
        )
        for _ in range(3)
    ]
    outputs = [p.communicate(timeout=300) for p in procs]
    for proc, (_out, err) in zip(procs, outputs, strict=True):
        assert proc.returncode == 0, err
    summaries = [_summary(out) for out, _ in outputs]
    print("per-driver summaries:", summaries)
    computed = sum(s["done"] + s["failed"] for s in summaries)
    assert computed == SPEC.n_windows, summaries  # no window computed twice
    assert sum(s["done"] > 0 for s in summaries) >= 2, summaries  # the work was shared
    assert done_windows(store) == SPEC.n_windows
    with sqlite3.connect(store) as conn:
        assert (
            conn.execute("SELECT count(*) FROM windows WHERE lease_owner IS NOT NULL").fetchone()[0]
            == 0
        )


def test_replaced_recording_is_processed_again(tmp_path):
    spec = FleetSpec(vehicles=("V1",), conditions=("AW0",), days=1, windows_per_recording=2, seed=1)
    manifest = write_fleet(spec, tmp_path / "data")
    config = tmp_path / "oma.yaml"
    config.write_text(fast_config_text(length_s=spec.window_length_s))
    store = tmp_path / "s.db"
    args = ["batch", "run", manifest, "--config", config, "--store", store, "--workers", "1"]
    code, out, err = run_cli(args)
    assert code == 0, err
    first = _frequencies(store)
    # the same file name now holds another vehicle's data (other seed and drift)
    other = write_fleet(
        FleetSpec(
            vehicles=("V1",),
            conditions=("AW0",),
            days=1,
            windows_per_recording=2,
            seed=99,
            drift_per_day={"V1": (0.2, 0.0, 0.0)},
        ),
        tmp_path / "other",
    )
    recording = next((tmp_path / "data").glob("*.npz"))
    replacement = next(other.parent.glob("*.npz"))
    assert recording.stat().st_size == replacement.stat().st_size  # only the hash tells
    recording.write_bytes(replacement.read_bytes())
    code, out, err = run_cli(args)
    assert code == 0, err
    assert "changed since its results were stored" in err
    assert _summary(out)["done"] == 2
    second = _frequencies(store)
    assert not np.allclose(first, second)
    code, out, err = run_cli(args)  # unchanged now: nothing to do
    assert code == 0 and _summary(out) == {"stored": 2, "done": 0, "failed": 0, "left": 0}


def _frequencies(store) -> np.ndarray:
    s = ResultStore(store, create=False)
    try:
        rows = s.mode_rows(s.latest_config_hash())
    finally:
        s.dispose()
    return np.array(sorted(r["frequency_hz"] for r in rows))


def test_default_config_and_no_window_and_all_failed(tmp_path):
    spec = FleetSpec(
        vehicles=("V1",),
        conditions=("AW0",),
        days=1,
        windows_per_recording=1,
        window_length_s=2.0,
        seed=1,
    )
    manifest = write_fleet(spec, tmp_path / "data")
    store = tmp_path / "s.db"
    # no --config: the defaults' window (longer than the 2 s record) finds no window
    code, out, err = run_cli(["batch", "run", manifest, "--store", store])
    assert code == 1
    assert "no analysis window" in err
    # a recording with NaN samples in every window: every window fails
    data = np.random.default_rng(0).standard_normal((4, 1600))
    data[:, ::7] = np.nan
    (tmp_path / "nan").mkdir()
    np.savez(
        tmp_path / "nan" / "r1.npz", data=data, fs=400.0, channels=np.array(["a", "b", "c", "d"])
    )
    config = tmp_path / "oma.yaml"
    config.write_text(fast_config_text(length_s=2.0))
    code, out, err = run_cli(
        [
            "batch",
            "run",
            f"{tmp_path / 'nan'}/*.npz",
            "--config",
            config,
            "--store",
            tmp_path / "f.db",
            "--workers",
            "1",
        ],
    )
    assert code == 1, (out, err)
    assert "2 of 2 window(s) failed" in err
    assert "railmodal: warning: 2 window(s): " in err and "NaN" in err  # the reason
    assert _summary(out)["failed"] == 2


@pytest.mark.parametrize("content", [b"", b"text, not a database\n", bytes(range(256)) * 40, None])
def test_bad_store_gives_one_line(tmp_path, content):
    spec = FleetSpec(vehicles=("V1",), conditions=("AW0",), days=1, windows_per_recording=1, seed=1)
    manifest = write_fleet(spec, tmp_path / "data")
    store = tmp_path / "s.db"
    if content is None:  # a store whose pages were overwritten
        code, _, err = run_cli(
            [
                "batch",
                "run",
                manifest,
                "--config",
                _config(tmp_path, spec),
                "--store",
                store,
                "--workers",
                "1",
            ],
        )
        assert code == 0, err
        data = bytearray(store.read_bytes())
        data[100:4000] = b"\xff" * 3900
        store.write_bytes(bytes(data))
        for suffix in ("-wal", "-shm"):
            Path(f"{store}{suffix}").unlink(missing_ok=True)
    elif content:
        store.write_bytes(content)
    else:
        os.mkdir(store)
    for args in (
        ["batch", "run", manifest, "--store", store],
        ["batch", "status", "--store", store],
        ["batch", "trends", "--store", store, "--vehicle", "V1"],
        ["batch", "alarms", "--store", store],
    ):
        code, _, err = run_cli(args)
        lines = [line for line in err.splitlines() if line.strip()]
        assert code == 2 and len(lines) == 1 and "railmodal: error:" in lines[0], (args, err)


def _config(tmp_path, spec) -> Path:
    path = tmp_path / "oma.yaml"
    path.write_text(fast_config_text(length_s=spec.window_length_s))
    return path


def test_a_database_of_another_program_is_not_taken_over(tmp_path):
    store = tmp_path / "other.db"
    with sqlite3.connect(store) as conn:
        conn.execute("CREATE TABLE accounts (id INTEGER)")
    spec = FleetSpec(vehicles=("V1",), conditions=("AW0",), days=1, windows_per_recording=1)
    manifest = write_fleet(spec, tmp_path / "data")
    code, _, err = run_cli(["batch", "run", manifest, "--store", store])
    assert code == 2 and "not a railmodal batch store" in err
    with sqlite3.connect(store) as conn:
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master")}
    assert tables == {"accounts"}


def test_unwritable_store_folder_and_shapes_folder(tmp_path):
    spec = FleetSpec(vehicles=("V1",), conditions=("AW0",), days=1, windows_per_recording=1)
    manifest = write_fleet(spec, tmp_path / "data")
    code, _, err = run_cli(["batch", "run", manifest, "--store", "/proc/railmodal/s.db"])
    assert code == 2 and err.count("\n") == 1, err
    code, _, err = run_cli(
        [
            "batch",
            "run",
            manifest,
            "--store",
            tmp_path / "s.db",
            "--shapes-dir",
            "/proc/railmodal-shapes",
        ],
    )
    assert code == 2 and err.count("\n") == 1, err


def test_quality_findings_of_successful_windows_are_printed_once(tmp_path):
    spec = FleetSpec(vehicles=("V1",), conditions=("AW0",), days=1, windows_per_recording=2, seed=3)
    manifest = write_fleet(spec, tmp_path / "data")
    recording = next((tmp_path / "data").glob("*.npz"))
    with np.load(recording) as archive:
        arrays = {key: archive[key] for key in archive.files}
    dead = str(arrays["channels"][1])
    arrays["data"][1] = 0.0  # a dead channel: the gate leaves it out, the windows still succeed
    np.savez(recording, **arrays)
    config = tmp_path / "oma.yaml"
    config.write_text(fast_config_text(length_s=spec.window_length_s))
    args = [
        "batch",
        "run",
        manifest,
        "--config",
        config,
        "--store",
        tmp_path / "s.db",
        "--workers",
        "1",
    ]
    code, out, err = run_cli(args)
    assert code == 0, err
    assert _summary(out)["done"] == 2
    lines = [line for line in err.splitlines() if f": {dead}: " in line]
    assert len(lines) == 1, err  # two windows, one line
    assert lines[0].startswith("railmodal: warning: ") and lines[0].endswith("excluded")
    assert recording.name in lines[0]


def test_a_store_another_driver_is_still_creating_is_completed(tmp_path):
    # What a second driver sees while the first is inside create_all: some of railmodal's own
    # tables and not yet "windows". It must complete the schema, not call the store foreign.
    import sqlalchemy as sa

    from railmodal.batch import store as store_module

    path = tmp_path / "half.db"
    engine = sa.create_engine(f"sqlite:///{path}")
    for name in ("configs", "recordings", "runs", "settings"):
        store_module.metadata.tables[name].create(engine)
    engine.dispose()
    s = ResultStore(path)
    try:
        assert "windows" in set(sa.inspect(s.engine).get_table_names())
    finally:
        s.dispose()
