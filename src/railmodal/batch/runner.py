"""Running the OMA over every window of a batch: planning, execution, storing.

Execution engines
-----------------
* default: a local process pool (:class:`concurrent.futures.ProcessPoolExecutor`, spawned
  processes) with ``workers`` processes. A worker killed mid-task breaks the pool: the pool
  is restarted and the unfinished blocks are submitted again.
* ``scheduler="local"``: a local ``dask.distributed`` cluster (``workers`` processes with
  one thread each on 127.0.0.1).
* ``scheduler="tcp://host:port"``: an existing ``dask.distributed`` cluster. Its workers
  must see the recordings at the same paths (shared file system) and have railmodal
  installed. Dask re-runs the tasks of a lost worker.

Every worker limits BLAS/OpenMP to one thread (``threadpoolctl``, once per process), so N
workers use N cores. Work is cut into *blocks* of consecutive windows of one recording; a
worker reads the recording once per block (and keeps the last one in memory). The driver
alone writes to the store, one transaction per finished block (see
:mod:`railmodal.batch.store`), so a run killed at any point resumes with the windows that
are not ``done``.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from railmodal._optional import require
from railmodal._version import __version__
from railmodal.batch.config import BatchConfig
from railmodal.batch.manifest import ManifestEntry
from railmodal.batch.store import ResultStore, WindowJob, WindowResult, fingerprint, owner_token
from railmodal.batch.windows import load_recording, plan_windows, probe_recording
from railmodal.errors import InputError, RailmodalError
from railmodal.progress import ProgressCallback, report

logger = logging.getLogger(__name__)

CODE_VERSION = __version__
"""Version recorded with every window result."""

# ---------------------------------------------------------------------------------------
# worker side
# ---------------------------------------------------------------------------------------
_WORKER_STATE: dict[str, Any] = {}


def pin_blas_threads() -> None:
    """Limit BLAS/OpenMP thread pools of this process to one thread (once per process)."""
    if _WORKER_STATE.get("pinned"):
        return
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)
    _WORKER_STATE["pinned"] = True


def _settings(document: dict[str, Any]) -> Any:
    key = repr(sorted(document.items()))
    cached = _WORKER_STATE.get("settings")
    if cached is None or cached[0] != key:
        config = BatchConfig.model_validate(document)
        cached = (key, config.oma.to_settings(), config.channels)
        _WORKER_STATE["settings"] = cached
    return cached[1], cached[2]


def _recording(path: str, channels: Sequence[str] | None) -> Any:
    stat = os.stat(path)
    key = (path, tuple(channels or ()), stat.st_mtime_ns, stat.st_size)
    cached = _WORKER_STATE.get("recording")
    if cached is None or cached[0] != key:
        _WORKER_STATE.pop("recording", None)
        cached = (key, load_recording(path, channels))
        _WORKER_STATE["recording"] = cached
    return cached[1]


def _usable(recording: Any, path: str) -> tuple[Any, tuple[str, ...]]:
    """The recording restricted to the channels the quality gate accepts, and the gate's
    findings as lines prefixed by ``path`` (cached per recording)."""
    from railmodal.quality import gate_channels

    key = (path, id(recording))
    cached = _WORKER_STATE.get("gated")
    if cached is None or cached[0] != key:
        gate = gate_channels(recording, source=path)
        usable = (
            recording
            if len(gate.usable) == recording.n_channels
            else recording.select(list(gate.usable))
        )
        findings = tuple(f"{path}: {finding.line()}" for finding in gate.findings)
        cached = (key, usable, findings)
        _WORKER_STATE["gated"] = cached
    return cached[1], cached[2]


def _failed(job: WindowJob, message: str) -> WindowResult:
    empty = np.zeros(0)
    return WindowResult(job.window_id, "failed", empty, empty, error=message)


def process_block(jobs: Sequence[WindowJob], document: dict[str, Any]) -> list[WindowResult]:
    """Identify the modes of consecutive windows of one recording (runs on a worker).

    Parameters
    ----------
    jobs : sequence of WindowJob
        Windows of one recording.
    document : dict
        :meth:`BatchConfig.analysis_document` of the run.

    Returns
    -------
    list of WindowResult
        One per job; a window whose identification raises an input or numerical error is
        ``failed`` with the message.
    """
    from railmodal.oma.analysis import operational_modal_analysis

    pin_blas_threads()
    settings, channels = _settings(document)
    try:
        recording = _recording(jobs[0].path, channels)
    except (RailmodalError, OSError) as exc:
        return [_failed(job, f"cannot read the recording: {exc}") for job in jobs]
    try:  # dead, NaN, clipped and duplicated channels are left out (railmodal.quality)
        recording, findings = _usable(recording, jobs[0].path)
    except InputError as exc:
        return [_failed(job, str(exc)) for job in jobs]
    names = tuple(recording.channel_names)
    results = []
    for job in jobs:
        start, cpu = time.perf_counter(), time.process_time()
        try:
            segment = recording.data[:, job.start_sample : job.stop_sample]
            oma = operational_modal_analysis(
                segment, recording.sample_rate_hz, settings, channel_names=names
            )
        except (RailmodalError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            results.append(_failed(job, f"{type(exc).__name__}: {exc}"))
            continue
        modes = oma.modes.sorted()
        quality = {}
        for name in ("frequency_std_hz", "damping_std", "mpc", "mpd", "complexity", "n_orders"):
            if modes.modes and all(name in m.extra for m in modes):
                quality[name] = np.array([float(m.extra[name]) for m in modes])
        shapes = modes.shapes if len(modes) else np.zeros((len(names), 0), complex)
        results.append(
            WindowResult(
                job.window_id,
                "done",
                modes.frequencies_hz,
                modes.damping_ratios,
                quality,
                np.asarray(shapes, dtype=complex),
                tuple(modes.coordinates),
                time.perf_counter() - start,
                time.process_time() - cpu,
            )
        )
    if results and findings:  # once per block; the driver prints each distinct line once
        results[0] = replace(results[0], findings=findings)
    return results


# ---------------------------------------------------------------------------------------
# engines
# ---------------------------------------------------------------------------------------
Block = list[WindowJob]


class _PoolEngine:
    """Local process pool that survives killed workers."""

    def __init__(self, workers: int, max_fruitless_restarts: int = 3) -> None:
        self.workers = workers
        self.max_fruitless_restarts = max_fruitless_restarts
        self.fruitless = 0
        self.description = f"local process pool, {workers} worker(s)"
        self._executor: Any = None

    def _pool(self) -> Any:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor
        from multiprocessing.context import BaseContext

        if "forkserver" in multiprocessing.get_all_start_methods():
            # Workers fork from a server that has imported the OMA once: a pool restarted
            # after a killed worker starts in milliseconds, and no worker inherits the
            # driver's database connections.
            forkserver = multiprocessing.get_context("forkserver")
            # The preload also makes the server die with the driver (see batch.lifeline).
            forkserver.set_forkserver_preload(["railmodal.batch.forkserver_preload"])
            context: BaseContext = forkserver
        else:
            context = multiprocessing.get_context("spawn")
        from railmodal.batch.lifeline import worker_initializer

        return ProcessPoolExecutor(
            self.workers,
            mp_context=context,
            initializer=worker_initializer,
            initargs=(os.getpid(),),
        )

    def run(
        self,
        blocks: list[Block],
        document: dict[str, Any],
        refill: Callable[[], list[Block]] | None = None,
    ) -> Iterator[tuple[Block, list[WindowResult] | BaseException]]:
        """Yield ``(block, results or exception)`` as blocks finish.

        ``refill`` is called whenever fewer blocks than workers are in flight; the blocks
        it returns are processed too (the driver leases windows as it goes).
        """
        from concurrent.futures import FIRST_COMPLETED, wait

        blocks = list(blocks)
        from concurrent.futures.process import BrokenProcessPool

        remaining = list(range(len(blocks)))
        while remaining:
            before = len(remaining)
            if self._executor is None:
                self._executor = self._pool()
            pool = self._executor
            broken = False
            try:
                futures = {pool.submit(process_block, blocks[i], document): i for i in remaining}
                pending = set(futures)
                while pending and not broken:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for future in finished:
                        index = futures[future]
                        try:
                            outcome: Any = future.result()
                        except BrokenProcessPool:
                            broken = True
                            continue
                        except Exception as exc:  # a bug in a task: report, keep going
                            outcome = exc
                        remaining.remove(index)
                        yield blocks[index], outcome
                    if refill is not None and not broken and len(pending) < self.workers:
                        for block in refill():
                            blocks.append(block)
                            remaining.append(len(blocks) - 1)
                            future = pool.submit(process_block, block, document)
                            futures[future] = len(blocks) - 1
                            pending.add(future)
                # results that arrived before the pool broke are kept, not recomputed
                for future in pending:
                    if future.done() and not future.cancelled() and future.exception() is None:
                        remaining.remove(futures[future])
                        yield blocks[futures[future]], future.result()
            finally:
                if broken or remaining:  # broken, or the consumer stopped early
                    pool.shutdown(wait=False, cancel_futures=True)
                    self._executor = None
            if remaining:
                self.fruitless = 0 if len(remaining) < before else self.fruitless + 1
                logger.warning(
                    "a worker died; restarting the pool (%d blocks left)", len(remaining)
                )
                if self.fruitless >= self.max_fruitless_restarts:
                    raise RailmodalError(
                        f"the worker pool broke {self.fruitless} times in a row without "
                        f"finishing a block; {len(remaining)} blocks left pending"
                    )

    def close(self) -> None:
        """Shut the pool down."""
        if self._executor is not None:
            self._executor.shutdown(wait=False, cancel_futures=True)
            self._executor = None


class _DaskEngine:
    """A dask.distributed cluster: an existing one by address, or a local one."""

    def __init__(self, scheduler: str, workers: int) -> None:
        distributed = require("distributed", "batch", "a Dask scheduler (--scheduler)")
        Client, LocalCluster = distributed.Client, distributed.LocalCluster
        self.cluster = None
        if scheduler == "local":
            self.cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
            )
            address = self.cluster.scheduler_address
        else:
            address = scheduler
        try:
            self.client = Client(address, timeout="20s")
        except (OSError, TimeoutError) as exc:
            if self.cluster is not None:
                self.cluster.close()
            raise InputError(
                f"cannot reach the Dask scheduler: {exc}", source=scheduler, field="scheduler"
            ) from None
        self.client.run(pin_blas_threads)
        n = len(self.client.scheduler_info().get("workers", {}))
        self.description = f"dask.distributed at {address}, {n} worker(s)"

    def run(
        self,
        blocks: list[Block],
        document: dict[str, Any],
        refill: Callable[[], list[Block]] | None = None,
    ) -> Iterator[tuple[Block, list[WindowResult] | BaseException]]:
        """Yield ``(block, results or exception)`` as blocks finish (``refill`` unused: the
        driver leases the next round when this one is done)."""
        from distributed import as_completed

        futures = {}
        for i, block in enumerate(blocks):
            future = self.client.submit(
                process_block,
                block,
                document,
                pure=False,
                retries=2,
                key=f"railmodal-block-{i}-{os.getpid()}-{time.time_ns()}",
            )
            futures[future] = i
        for future in as_completed(list(futures)):
            try:
                outcome: Any = future.result()
            except Exception as exc:
                outcome = exc
            yield blocks[futures[future]], outcome
            future.release()

    def close(self) -> None:
        """Disconnect (and stop the local cluster if this engine started one)."""
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


# ---------------------------------------------------------------------------------------
# driver
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSummary:
    """Outcome of :func:`run_batch`.

    Attributes
    ----------
    config_hash : str
        Hash of the analysis configuration.
    n_windows : int
        Windows in the catalogue for this configuration and these recordings.
    n_skipped : int
        Windows already done before this run (resumed).
    n_done, n_failed : int
        Windows finished by this run, successfully or with an error.
    n_left : int
        Windows still pending after the run (a task raised; run again), not counting
        ``n_elsewhere``.
    elapsed_s : float
        Wall time of the processing phase in s.
    engine : str
        Description of the execution engine.
    errors : tuple of str
        Messages of blocks that raised unexpectedly (their windows stay pending).
    n_elsewhere : int
        Pending windows leased by another driver that is still running.
    changed : tuple of str
        Recordings processed again because their content changed.
    findings : tuple of str
        Distinct quality-gate findings on the processed recordings (channels left out,
        spikes, dropouts), one line each, prefixed by the recording's path.
    """

    config_hash: str
    n_windows: int
    n_skipped: int
    n_done: int
    n_failed: int
    n_left: int
    elapsed_s: float
    engine: str
    errors: tuple[str, ...] = ()
    n_elsewhere: int = 0
    changed: tuple[str, ...] = ()
    findings: tuple[str, ...] = ()

    @property
    def throughput_per_s(self) -> float:
        """Windows processed per second of wall time."""
        n = self.n_done + self.n_failed
        return n / self.elapsed_s if self.elapsed_s > 0 else math.nan


@dataclass(frozen=True)
class BatchPlan:
    """Outcome of :func:`plan_batch`.

    Attributes
    ----------
    config_hash : str
        Hash of the analysis configuration.
    recording_ids : list of int
        Catalogue ids of the entries.
    changed : tuple of str
        Recordings whose content (size or hash) differs from the stored one: their old
        results were dropped and their windows planned again.
    """

    config_hash: str
    recording_ids: list[int]
    changed: tuple[str, ...] = ()


def plan_batch(
    entries: Sequence[ManifestEntry], config: BatchConfig, store: ResultStore
) -> BatchPlan:
    """Register recordings and their windows in the catalogue (idempotent).

    A recording is identified by its path, size and content hash (see
    :func:`~railmodal.batch.store.fingerprint`): a file replaced by other data is processed
    again.

    Parameters
    ----------
    entries : sequence of ManifestEntry
        Recordings.
    config : BatchConfig
        Configuration (its windows and the configuration hash).
    store : ResultStore
        The catalogue.

    Returns
    -------
    BatchPlan
        The configuration hash, the recordings' catalogue ids and the recordings whose
        content changed.
    """
    config_hash = config.config_hash()
    store.register_config(config_hash, config.hash_document())
    known = store.known_recordings()
    new_rows = []
    fingerprints = {}
    changed = []
    for entry in entries:
        row = known.get(entry.path)
        fp = fingerprint(entry.path, row)
        fingerprints[entry.path] = fp
        if row is not None:
            if row.get("content_hash") is None:  # a store of an older version
                store.set_fingerprint(int(row["id"]), fp)
            elif row["content_hash"] != fp.content_hash or row["size_bytes"] != fp.size_bytes:
                info = _probe(entry, config)
                store.replace_recording(
                    int(row["id"]),
                    entry,
                    info.sample_rate_hz,
                    info.n_samples,
                    info.channel_names,
                    fp,
                )
                changed.append(entry.path)
                logger.warning(
                    "%s: the file changed since its results were stored; processing it again",
                    entry.path,
                )
            elif row.get("mtime_ns") != fp.mtime_ns:
                store.set_fingerprint(int(row["id"]), fp)
            continue
        info = _probe(entry, config)
        new_rows.append((entry, info.sample_rate_hz, info.n_samples, info.channel_names))
    ids = store.add_recordings(new_rows, fingerprints)
    known = store.known_recordings()
    windows = []
    for entry in entries:
        row = known[entry.path]
        for window in plan_windows(
            int(row["n_samples"]), float(row["sample_rate_hz"]), config.windows
        ):
            windows.append((ids[entry.path], window.index, window.start_sample, window.stop_sample))
    store.add_windows(config_hash, windows)
    return BatchPlan(config_hash, [ids[e.path] for e in entries], tuple(changed))


def _probe(entry: ManifestEntry, config: BatchConfig) -> Any:
    info = probe_recording(entry.path)
    if config.channels:
        missing = [c for c in config.channels if c not in info.channel_names]
        if missing:
            raise InputError(
                f"channels {missing} not in the recording", source=entry.path, field="channels"
            )
    return info


def make_blocks(jobs: Sequence[WindowJob], block_size: int) -> list[Block]:
    """Group consecutive jobs of one recording into blocks of at most ``block_size``.

    Parameters
    ----------
    jobs : sequence of WindowJob
        Jobs, grouped by recording.
    block_size : int
        Largest number of windows per block.

    Returns
    -------
    list of list of WindowJob
        The blocks, in job order.
    """
    blocks: list[Block] = []
    for job in jobs:
        if (
            blocks
            and blocks[-1][0].recording_id == job.recording_id
            and len(blocks[-1]) < block_size
        ):
            blocks[-1].append(job)
        else:
            blocks.append([job])
    return blocks


def default_block_size(n_jobs: int, workers: int) -> int:
    """Choose blocks small enough for ≥ 8 per worker (load balance), at most 16 windows.

    Parameters
    ----------
    n_jobs : int
        Number of windows to process.
    workers : int
        Number of workers.

    Returns
    -------
    int
        Windows per block (1–16).
    """
    return max(1, min(16, math.ceil(n_jobs / max(1, 8 * workers))))


def run_batch(
    entries: Sequence[ManifestEntry],
    config: BatchConfig,
    store: ResultStore,
    workers: int | None = None,
    scheduler: str | None = None,
    block_size: int | None = None,
    retry_failed: bool = False,
    progress: ProgressCallback | None = None,
    on_block: Callable[[int], None] | None = None,
) -> RunSummary:
    """Process every window of the recordings that is not done yet.

    Parameters
    ----------
    entries : sequence of ManifestEntry
        Recordings.
    config : BatchConfig
        Configuration (OMA, windows).
    store : ResultStore
        Where the catalogue and results go.
    workers : int, optional
        Worker processes (local pool or local Dask cluster; default: CPU count).
    scheduler : str, optional
        ``None`` (local process pool), ``"local"`` (local Dask cluster) or a Dask scheduler
        address ``tcp://host:port``.
    block_size : int, optional
        Windows per task (default :func:`default_block_size`).
    retry_failed : bool
        Process ``failed`` windows again.
    progress : ProgressCallback, optional
        Called as ``progress("windows", done, total)``.
    on_block : callable, optional
        Called with the number of windows stored after each committed block.

    Returns
    -------
    RunSummary
        Window counts (done, failed, skipped, left) and the elapsed time (s).
    """
    workers = workers or os.cpu_count() or 1
    if workers < 1:
        raise InputError("must be at least 1", field="workers")
    plan = plan_batch(entries, config, store)
    config_hash, recording_ids = plan.config_hash, plan.recording_ids
    document = config.analysis_document()
    n_pending = len(store.pending_jobs(config_hash, recording_ids, retry_failed=retry_failed))
    total = store.count_windows(config_hash, recording_ids)
    skipped = total - n_pending
    run_id = store.start_run(
        config_hash,
        CODE_VERSION,
        ",".join(e.path for e in entries[:3]) + (" …" if len(entries) > 3 else ""),
        total,
    )
    n_done = n_failed = 0
    errors: list[str] = []
    findings: dict[str, None] = {}  # distinct lines, in order of arrival
    raised: set[int] = set()
    start = time.perf_counter()
    engine_name = "nothing to do"
    report(progress, "windows", skipped, total)
    owner = owner_token()
    size = block_size or default_block_size(n_pending, workers)
    engine: Any = None
    in_flight: set[int] = set()

    def lease() -> list[Block]:
        """Lease the next windows (two blocks per worker) to this driver."""
        jobs = store.claim_jobs(
            config_hash,
            recording_ids,
            owner,
            limit=size * 2 * workers,
            retry_failed=retry_failed,
            exclude=raised | in_flight,
        )
        in_flight.update(job.window_id for job in jobs)
        return make_blocks(jobs, size)

    try:
        # Concurrent drivers on one store each lease different windows; a driver leases
        # more as its blocks finish, and rounds end when nothing is left to lease.
        blocks = lease()
        while blocks:
            if engine is None:
                # imported before the first result, so that a missing pyarrow stops the run
                require("pyarrow.parquet", "batch", "the per-window shape files (Parquet)")

                engine = (
                    _PoolEngine(workers) if scheduler is None else _DaskEngine(scheduler, workers)
                )
                engine_name = engine.description
            for block, outcome in engine.run(blocks, document, refill=lease):
                in_flight.difference_update(job.window_id for job in block)
                if isinstance(outcome, BaseException):
                    errors.append(
                        f"{block[0].path} windows {block[0].window_index}–"
                        f"{block[-1].window_index}: {type(outcome).__name__}: "
                        f"{outcome}"
                    )
                    raised.update(job.window_id for job in block)
                    continue
                indices = {job.window_id: job.window_index for job in block}
                store.commit_block(
                    config_hash, CODE_VERSION, block[0].recording_id, indices, outcome
                )
                store.renew_leases(owner)
                n_done += sum(r.status == "done" for r in outcome)
                n_failed += sum(r.status == "failed" for r in outcome)
                for result in outcome:
                    findings.update(dict.fromkeys(result.findings))
                report(progress, "windows", skipped + n_done + n_failed, total)
                if on_block is not None:
                    on_block(len(outcome))
            in_flight.clear()
            blocks = lease()
    finally:
        if engine is not None:
            engine.close()
        store.release_leases(owner)
    elapsed = time.perf_counter() - start
    store.finish_run(run_id, n_done + n_failed)
    left, elsewhere = store.count_pending(config_hash, recording_ids, owner)
    return RunSummary(
        config_hash,
        total,
        skipped,
        n_done,
        n_failed,
        left,
        elapsed,
        engine_name,
        tuple(errors),
        elsewhere,
        plan.changed,
        tuple(findings),
    )
