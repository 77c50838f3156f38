"""Results store: catalogue idempotency, one-transaction blocks, shapes, SQLite and PostgreSQL.

The PostgreSQL cases run against the server named by RAILMODAL_TEST_POSTGRES_URL (CI starts
one with .ci/services/postgres.sh) and skip without it.
"""

from __future__ import annotations

import os
import sqlite3

import numpy as np
import pytest
import sqlalchemy as sa

from railmodal.batch.manifest import ManifestEntry
from railmodal.batch.shapes import read_shapes, write_shapes
from railmodal.batch.store import (
    ResultStore,
    WindowResult,
    metadata,
    modes_table,
    store_url,
    windows_table,
)
from railmodal.errors import InputError

POSTGRES_URL = os.environ.get("RAILMODAL_TEST_POSTGRES_URL")


@pytest.fixture(params=["sqlite", "postgresql"])
def store(request, tmp_path):
    if request.param == "sqlite":
        result = ResultStore(tmp_path / "s.db")
    else:
        if not POSTGRES_URL:
            pytest.skip("RAILMODAL_TEST_POSTGRES_URL is not set")
        engine = sa.create_engine(store_url(POSTGRES_URL))
        metadata.drop_all(engine)
        engine.dispose()
        result = ResultStore(POSTGRES_URL, shapes_dir=tmp_path / "pg_shapes")
    yield result
    result.dispose()


def _plan(store, n_windows=6, config_hash="h" * 64):
    entry = ManifestEntry("/data/r1.npz", vehicle="V1", condition="AW0", speed_kmh=80.0,
                          timestamp="2026-01-01T08:00:00")
    ids = store.add_recordings([(entry, 400.0, 400 * n_windows, ["a", "b", "c"])])
    windows = [(ids[entry.path], k, 400 * k, 400 * (k + 1)) for k in range(n_windows)]
    store.add_windows(config_hash, windows)
    return ids[entry.path], config_hash


def _result(job, rng, n_modes=2):
    f = np.sort(rng.uniform(10, 100, n_modes))
    shapes = rng.standard_normal((3, n_modes)) + 1j * rng.standard_normal((3, n_modes))
    return WindowResult(job.window_id, "done", f, rng.uniform(0.01, 0.05, n_modes),
                        {"mpc": rng.uniform(0.9, 1, n_modes)}, shapes, ("a", "b", "c"), 0.1)


def test_planning_twice_creates_nothing_twice(store):
    rid, h = _plan(store)
    assert store.add_windows(h, [(rid, k, 400 * k, 400 * (k + 1)) for k in range(6)]) == 6
    entry = ManifestEntry("/data/r1.npz")
    assert store.add_recordings([(entry, 400.0, 2400, ["a"])]) == {"/data/r1.npz": rid}
    assert len(store.pending_jobs(h)) == 6


def test_block_commit_round_trip_and_idempotent_rewrite(store):
    rid, h = _plan(store)
    rng = np.random.default_rng(3)
    jobs = store.pending_jobs(h)
    block = jobs[:3]
    results = [_result(job, rng) for job in block]
    indices = {j.window_id: j.window_index for j in block}
    store.commit_block(h, "0.test", rid, indices, results)
    store.commit_block(h, "0.test", rid, indices, results)  # a re-run of the same block
    assert [j.window_index for j in store.pending_jobs(h)] == [3, 4, 5]
    modes = store.mode_rows(h)
    assert len(modes) == 6  # 3 windows × 2 modes, not duplicated
    stored = store.window_modes(h)
    assert [w.window_index for w in stored] == [0, 1, 2]
    for window, result in zip(stored, results, strict=True):
        np.testing.assert_array_equal(window.frequencies_hz, result.frequencies_hz)
        np.testing.assert_array_equal(window.shapes, result.shapes)
        assert window.channels == ("a", "b", "c")
    with store.engine.connect() as conn:
        dup = sa.insert(windows_table).values(recording_id=rid, config_hash=h, window_index=0,
                                              start_sample=0, stop_sample=1, status="pending")
        with pytest.raises(sa.exc.IntegrityError):
            conn.execute(dup)


def test_failed_transaction_leaves_block_pending(store, monkeypatch):
    rid, h = _plan(store)
    rng = np.random.default_rng(4)
    block = store.pending_jobs(h)[:2]
    results = [_result(job, rng) for job in block]
    original = modes_table.insert

    def broken_insert(*args, **kwargs):
        raise RuntimeError("simulated crash inside the transaction")

    monkeypatch.setattr(modes_table, "insert", broken_insert)
    with pytest.raises(RuntimeError):
        store.commit_block(h, "0.test", rid, {j.window_id: j.window_index for j in block},
                           results)
    monkeypatch.setattr(modes_table, "insert", original)
    assert len(store.pending_jobs(h)) == 6 and store.mode_rows(h) == []
    # the shapes file written before the transaction is an orphan and is cleaned up
    assert store.remove_orphan_shapes(min_age_s=0) == 1


def test_failed_windows_and_retry(store):
    rid, h = _plan(store, n_windows=2)
    jobs = store.pending_jobs(h)
    failed = WindowResult(jobs[0].window_id, "failed", np.zeros(0), np.zeros(0),
                          error="InputError: too short")
    store.commit_block(h, "0.test", rid, {jobs[0].window_id: 0}, [failed])
    assert [j.window_index for j in store.pending_jobs(h)] == [1]
    assert [j.window_index for j in store.pending_jobs(h, retry_failed=True)] == [0, 1]
    assert store.failures(h)[0]["error"] == "InputError: too short"


def test_shapes_file_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    blocks = [(k, rng.standard_normal((4, n)) + 1j * rng.standard_normal((4, n)),
               ("p", "q", "r", "s")) for k, n in [(0, 3), (5, 1), (7, 0)]]
    write_shapes(tmp_path / "b.parquet", blocks)
    back = read_shapes(tmp_path / "b.parquet")
    assert sorted(back) == [0, 5]  # a window without modes has no rows
    for k, shapes, names in blocks[:2]:
        np.testing.assert_array_equal(back[k][0], shapes)
        assert back[k][1] == names
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_sqlite_store_is_wal_and_missing_store_is_input_error(tmp_path):
    store = ResultStore(tmp_path / "w.db")
    store.dispose()
    with sqlite3.connect(tmp_path / "w.db") as conn:
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert (tmp_path / "w_shapes").name == store.shapes_dir.name
    with pytest.raises(InputError, match="no store"):
        ResultStore(tmp_path / "missing.db", create=False)


def test_cli_run_and_resume_on_postgresql(tmp_path, capsys):
    """The whole `batch run` → `status` → `trends` path against the PostgreSQL server."""
    if not POSTGRES_URL:
        pytest.skip("RAILMODAL_TEST_POSTGRES_URL is not set")
    from railmodal.batch.synthetic import FleetSpec, fast_config_text, write_fleet
    from railmodal.cli import main

    engine = sa.create_engine(store_url(POSTGRES_URL))
    metadata.drop_all(engine)
    engine.dispose()
    spec = FleetSpec(vehicles=("V1",), conditions=("AW0",), days=2, windows_per_recording=3)
    manifest = write_fleet(spec, tmp_path / "data")
    config = tmp_path / "oma.yaml"
    config.write_text(fast_config_text(length_s=spec.window_length_s, baseline_windows=2))
    run = ["batch", "run", str(manifest), "--config", str(config), "--store", POSTGRES_URL,
           "--workers", "1"]
    for args, expected in [([*run, "--shapes-dir", str(tmp_path / "shapes")], "6 done"),
                           (run, "6 already stored, 0 done"),
                           (["batch", "status", "--store", POSTGRES_URL], "6 done, 0 failed")]:
        with pytest.raises(SystemExit) as info:
            main(args)
        assert info.value.code == 0
        assert expected in capsys.readouterr().out
    store = ResultStore(POSTGRES_URL)
    try:
        assert store.shapes_dir == (tmp_path / "shapes").resolve()
        windows = store.window_modes(store.latest_config_hash())
    finally:
        store.dispose()
    assert len(windows) == 6
    for window in windows:
        truth = spec.true_frequencies_hz("V1", "AW0", 0)
        assert all(np.min(np.abs(truth - f) / truth) < 0.02 for f in window.frequencies_hz)
        assert window.shapes.shape == (4, len(window.frequencies_hz))
