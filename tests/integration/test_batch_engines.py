"""Execution engines: a run killed 5 times (SIGKILL of a worker or of the driver) resumes to
the same store as an uninterrupted run, and a real dask.distributed cluster on loopback
(a `dask scheduler` and two `dask worker` processes) gives the same store too.

The CLI runs as a subprocess (`python -m railmodal batch run …`) in its own process group.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from railmodal.batch.store import ResultStore
from railmodal.batch.synthetic import FleetSpec
from tests._helpers import batch_run_command, done_windows, write_fleet_inputs

SPEC = FleetSpec(
    vehicles=("V1", "V2"), conditions=("AW0",), days=4, windows_per_recording=16, seed=11
)


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    return write_fleet_inputs(SPEC, tmp_path_factory.mktemp("engines"))


def _run(args, timeout=300):
    proc = subprocess.run(
        args, capture_output=True, text=True, timeout=timeout, start_new_session=True
    )
    assert proc.returncode == 0, proc.stderr
    return proc


@pytest.fixture(scope="module")
def reference(fleet):
    folder, manifest, config = fleet
    store = folder / "reference.db"
    _run(batch_run_command(manifest, config, store, "--block-size", "1", "--workers", "2"))
    return _snapshot(store)


def _snapshot(location):
    """Everything a user reads from a store, keyed by (file, window)."""
    store = ResultStore(location, create=False)
    try:
        config_hash = store.latest_config_hash()
        table = store.window_table(config_hash)
        modes = store.mode_rows(config_hash)
        windows = {(Path(w.path).name, w.window_index): w for w in store.window_modes(config_hash)}
        shapes_ok = all(
            (store.shapes_dir / w["shapes_file"]).is_file() for w in table if w["n_modes"]
        )
    finally:
        store.dispose()
    by_window: dict[int, list] = {}
    for row in modes:
        by_window.setdefault(row["window_id"], []).append(row)
    snapshot = {}
    for w in table:
        key = (Path(w["path"]).name, w["window_index"])
        rows = by_window.get(w["window_id"], [])
        snapshot[key] = {
            "status": w["status"],
            "n_modes": w["n_modes"],
            "modes": [
                (r["mode_index"], r["frequency_hz"], r["damping_ratio"], r["mpc"]) for r in rows
            ],
            "shapes": windows[key].shapes if key in windows else None,
        }
    return {
        "windows": snapshot,
        "n_rows": len(table),
        "n_mode_rows": len(modes),
        "shapes_ok": shapes_ok,
    }


def _assert_same(a, b):
    assert a["n_rows"] == b["n_rows"] == SPEC.n_windows
    assert a["n_mode_rows"] == b["n_mode_rows"]
    assert a["shapes_ok"] and b["shapes_ok"]
    assert a["windows"].keys() == b["windows"].keys()
    for key, wa in a["windows"].items():
        wb = b["windows"][key]
        assert wa["status"] == wb["status"] == "done", key
        assert wa["n_modes"] == wb["n_modes"], key
        assert len(wa["modes"]) == len(wb["modes"]) == wa["n_modes"]
        for ma, mb in zip(wa["modes"], wb["modes"], strict=True):
            assert ma[0] == mb[0]
            np.testing.assert_allclose(ma[1:], mb[1:], rtol=1e-10, atol=0)
        np.testing.assert_allclose(wa["shapes"], wb["shapes"], rtol=1e-8, atol=1e-12)


def _processes() -> dict[int, tuple[int, str]]:
    """pid → (parent pid, command line) of every process (from /proc)."""
    table = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            cmdline = (entry / "cmdline").read_bytes().decode(errors="replace")
        except (OSError, ValueError, IndexError):
            continue
        table[int(entry.name)] = (ppid, cmdline)
    return table


def _pool_workers(pid: int) -> list[int]:
    """Process-pool workers of the driver ``pid``: its spawned children, or the children of
    its fork server."""
    table = _processes()
    children = [p for p, (ppid, _) in table.items() if ppid == pid]
    workers = [p for p in children if "spawn_main" in table[p][1]]
    for server in (p for p in children if "forkserver" in table[p][1]):
        workers += [p for p, (ppid, _) in table.items() if ppid == server]
    return workers


def test_killed_run_resumes_to_the_uninterrupted_store(fleet, reference):
    folder, manifest, config = fleet
    store = folder / "killed.db"
    rng = random.Random(20261212)
    kills = ["worker", "driver", "worker", "driver", "driver"]
    rng.shuffle(kills)
    done_log = []
    command = batch_run_command(manifest, config, store, "--block-size", "1", "--workers", "2")
    for _attempt in range(12):
        proc = subprocess.Popen(
            command,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            while kills and proc.poll() is None:
                target = done_windows(store) + rng.randint(2, 6)
                deadline = time.monotonic() + 120
                while (
                    proc.poll() is None
                    and done_windows(store) < target
                    and time.monotonic() < deadline
                ):
                    time.sleep(0.01)
                # short random delay: a fast machine runs ~100 windows/s, and all five
                # kills must land before the 128-window run ends
                time.sleep(rng.uniform(0.0, 0.05))
                if proc.poll() is not None:
                    break
                if kills[0] == "worker":
                    workers = _pool_workers(proc.pid)
                    if not workers:
                        continue
                    os.kill(rng.choice(workers), signal.SIGKILL)
                else:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait(timeout=30)
                done_log.append((kills.pop(0), done_windows(store)))
            proc.communicate(timeout=300)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        if not kills and proc.returncode == 0:
            break
    print("kills (kind, windows done at the kill):", done_log)
    assert not kills, f"the run finished before all kills: {done_log}"
    assert [kind for kind, _ in done_log].count("driver") == 3
    # kills happened at different points of the run, before the end
    assert all(done < SPEC.n_windows for _, done in done_log), done_log
    _assert_same(_snapshot(store), reference)


@pytest.fixture
def dask_cluster(tmp_path):
    """A `dask scheduler` and two `dask worker` processes on 127.0.0.1."""
    bindir = Path(sys.executable).parent
    dask = bindir / "dask"
    if not dask.exists():
        pytest.skip("the dask command is not installed")
    scheduler_file = tmp_path / "scheduler.json"
    procs = [
        subprocess.Popen(
            [
                str(dask),
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(scheduler_file),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
    ]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())["address"]
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [
                        str(dask),
                        "worker",
                        address,
                        "--nthreads",
                        "1",
                        "--nworkers",
                        "1",
                        "--host",
                        "127.0.0.1",
                        "--no-dashboard",
                    ],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                    start_new_session=True,
                )
            )
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=90)
        yield address
    finally:
        for proc in reversed(procs):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


def test_dask_cluster_on_loopback_gives_the_same_store(fleet, reference, dask_cluster):
    folder, manifest, config = fleet
    store = folder / "dask.db"
    proc = subprocess.run(
        batch_run_command(
            manifest, config, store, "--block-size", "4", "--scheduler", dask_cluster
        ),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    _assert_same(_snapshot(store), reference)
