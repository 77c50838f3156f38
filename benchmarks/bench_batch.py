"""Batch OMA throughput: 2 000 synthetic windows with known drifting modes, 1 vs 2 workers.

Run from the repository root::

    python benchmarks/bench_batch.py            # 2 000 windows (a few minutes)
    python benchmarks/bench_batch.py --windows 400

It prints, measured in one run:

* the in-process time of one window's OMA (BLAS pinned to one thread, the same settings and
  windows as the batch), mean over a sample of windows;
* the batch wall time, throughput and per-window overhead with 1 and 2 workers:
  ``overhead = workers · wall / n_windows / t_window − 1`` where ``t_window`` is the mean
  OMA wall time per window that the workers measured in the same run (so that other load
  on the machine affects both alike); it includes pool start-up, reading, result transfer
  and the store's transactions. The overhead against the in-process window is printed too;
  the overhead from CPU times (driver CPU and worker-side CPU outside the OMA, against the
  OMA CPU) does not depend on other load at all;
* the speed-up 2 workers vs 1 and the identity of the two stores;
* the drift of mode 1 recovered by the tracking against the known truth.

The targets of the issue are ≥ 1.8× speed-up with 2 workers and < 10 % overhead. The
machine's load average is printed before and after: other processes on a shared machine
take cores away from the 2-worker run.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _plain_windows(args) -> float:
    """Ceiling probe: OMA of the same windows with no batch machinery (one process)."""
    data, rate, names, settings, repeats = args
    from threadpoolctl import threadpool_limits

    from railmodal.oma.analysis import operational_modal_analysis

    with threadpool_limits(1):
        start = time.perf_counter()
        for _ in range(repeats):
            operational_modal_analysis(data, rate, settings, channel_names=names)
    return time.perf_counter() - start


def machine_ceiling(data, rate, names, settings, repeats: int = 150) -> float:
    """Speed-up of 2 plain processes over 1 on the same OMA windows (no store, no queue):
    what two cores of this machine give for this work, independent of railmodal.batch."""
    import multiprocessing

    task = (data, rate, names, settings, repeats)
    start = time.perf_counter()
    _plain_windows(task)
    _plain_windows(task)
    serial = time.perf_counter() - start
    with multiprocessing.get_context("forkserver").Pool(2) as pool:
        pool.map(_plain_windows, [(data, rate, names, settings, 2)] * 2)  # warm up
        start = time.perf_counter()
        pool.map(_plain_windows, [task, task])
        parallel = time.perf_counter() - start
    return serial / parallel


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", type=int, default=2000, help="windows in the fleet")
    parser.add_argument("--sample", type=int, default=40, help="windows timed in-process")
    parser.add_argument("--folder", type=Path, help="work folder (default: a temporary one)")
    args = parser.parse_args()

    import sqlalchemy as sa
    from threadpoolctl import threadpool_limits

    from railmodal.batch.config import load_batch_config
    from railmodal.batch.manifest import read_manifest
    from railmodal.batch.runner import run_batch
    from railmodal.batch.store import ResultStore, windows_table
    from railmodal.batch.synthetic import FleetSpec, fast_config_text, write_fleet
    from railmodal.batch.tracking import slope_hz_per_day, track_modes
    from railmodal.batch.windows import load_recording
    from railmodal.oma.analysis import operational_modal_analysis

    vehicles = ("V1", "V2", "V3", "V4")
    conditions = ("AW0", "AW3")
    days = 5
    per_recording = max(1, round(args.windows / (len(vehicles) * len(conditions) * days)))
    spec = FleetSpec(
        vehicles=vehicles,
        conditions=conditions,
        days=days,
        windows_per_recording=per_recording,
        drift_per_day={"V2": (-0.004, 0.0, 0.0), "V4": (0.0, -0.003, 0.0)},
    )
    folder = args.folder or Path(tempfile.mkdtemp(prefix="bench_batch_"))
    print(
        f"railmodal batch benchmark: {spec.n_windows} windows of {spec.window_length_s:g} s, "
        f"{spec.n_channels} channels at {spec.sample_rate_hz:g} Hz, "
        f"{len(vehicles) * len(conditions) * days} recordings; CPUs: {os.cpu_count()}; "
        f"load average {os.getloadavg()[0]:.2f} (shared machine)"
    )
    start = time.perf_counter()
    manifest = write_fleet(spec, folder / "fleet")
    print(f"fleet written in {time.perf_counter() - start:.1f} s to {folder}")
    config_path = folder / "oma.yaml"
    config_path.write_text(fast_config_text(length_s=spec.window_length_s))
    config = load_batch_config(config_path)
    entries = read_manifest(manifest)

    # -- one window in-process -----------------------------------------------------------
    settings = config.oma.to_settings()
    rng = np.random.default_rng(0)
    times, cpu_times = [], []
    with threadpool_limits(limits=1):
        cache = {}
        for _ in range(args.sample):
            entry = entries[rng.integers(len(entries))]
            recording = cache.setdefault(entry.path, load_recording(entry.path))
            k = int(rng.integers(per_recording))
            n = round(spec.window_length_s * spec.sample_rate_hz)
            segment = recording.data[:, k * n : (k + 1) * n]
            t0, c0 = time.perf_counter(), time.process_time()
            operational_modal_analysis(
                segment, recording.sample_rate_hz, settings, channel_names=recording.channel_names
            )
            times.append(time.perf_counter() - t0)
            cpu_times.append(time.process_time() - c0)
    t_single = float(np.mean(times))
    ceiling = machine_ceiling(segment, recording.sample_rate_hz, recording.channel_names, settings)
    print(
        f"single window in-process: mean {1e3 * t_single:.1f} ms wall "
        f"({1e3 * np.mean(cpu_times):.1f} ms CPU), median {1e3 * np.median(times):.1f} ms "
        f"over {len(times)} windows"
    )

    # -- worker-side overhead of one block, in-process (CPU time) ------------------------
    from railmodal.batch.runner import process_block
    from railmodal.batch.store import WindowJob

    n = round(spec.window_length_s * spec.sample_rate_hz)
    jobs = [
        WindowJob(k, 1, entries[0].path, k, k * n, (k + 1) * n)
        for k in range(min(16, per_recording))
    ]
    document = config.analysis_document()
    process_block(jobs[:1], document)  # warm the settings and recording caches
    from railmodal.batch import runner as runner_module

    runner_module._WORKER_STATE.pop("recording", None)  # count the read of the recording
    c0 = time.process_time()
    block = process_block(jobs, document)
    block_cpu = time.process_time() - c0
    block_oma = sum(r.cpu_s for r in block)
    worker_overhead = block_cpu / block_oma - 1
    print(
        f"worker side, one block of {len(jobs)} windows in-process: "
        f"{1e3 * block_cpu / len(jobs):.1f} ms CPU per window, of which OMA "
        f"{1e3 * block_oma / len(jobs):.1f} ms (read, slice, pack: "
        f"{100 * worker_overhead:.1f} %)"
    )

    # -- batches -----------------------------------------------------------------------------
    results, cpu_use, oma_cpu, oma_wall = {}, {}, {}, {}
    for workers in (1, 2):
        store = ResultStore(folder / f"w{workers}.db")
        driver_cpu = time.process_time()
        summary = run_batch(entries, config, store, workers=workers)
        driver_cpu = time.process_time() - driver_cpu
        if summary.n_done + summary.n_failed != spec.n_windows:
            print(
                f"ERROR: {workers} worker(s) processed {summary.n_done + summary.n_failed} "
                f"of {spec.n_windows} windows",
                file=sys.stderr,
            )
            return 1
        results[workers] = (summary, store)
        cpu_use[workers] = driver_cpu
        per_window = summary.elapsed_s / spec.n_windows
        with store.engine.connect() as conn:
            busy, cpu = conn.execute(
                sa.select(
                    sa.func.sum(windows_table.c.elapsed_s), sa.func.sum(windows_table.c.cpu_s)
                )
            ).one()
        oma_cpu[workers] = cpu
        oma_wall[workers] = busy
        print(
            f"{workers} worker(s): {summary.elapsed_s:.1f} s wall, "
            f"{summary.throughput_per_s:.2f} windows/s, {1e3 * per_window:.1f} ms/window "
            f"(× workers: {1e3 * per_window * workers:.1f} ms), "
            f"{summary.n_failed} failed; load average {os.getloadavg()[0]:.2f}"
        )
        print(
            f"    on the workers: OMA {1e3 * busy / spec.n_windows:.1f} ms wall and "
            f"{1e3 * cpu / spec.n_windows:.1f} ms CPU per window; each worker got "
            f"{100 * cpu / (summary.elapsed_s * workers):.0f} % of a core"
        )
    s1, s2 = results[1][0], results[2][0]
    overhead = s1.elapsed_s / spec.n_windows / t_single - 1
    # the same comparison against the OMA wall time the workers measured during the run,
    # i.e. under the same load from other processes
    same_run = {w: w * results[w][0].elapsed_s / oma_wall[w] - 1 for w in (1, 2)}
    speedup = s1.elapsed_s / s2.elapsed_s
    overhead2 = 2 * s2.elapsed_s / spec.n_windows / t_single - 1
    # contention-independent figures from CPU times: the driver's share of the work and
    # the speed-up 2 cores would give if nobody else used them (driver on the same cores)
    work = oma_cpu[2] * (1 + worker_overhead)
    driver_share = cpu_use[2] / oma_cpu[2]
    cpu_overhead = (cpu_use[1] + oma_cpu[1] * worker_overhead) / oma_cpu[1]
    bound = 2 * work / (work + cpu_use[2])

    # -- same results, known drift --------------------------------------------------------
    a = results[1][1].mode_rows(s1.config_hash)
    b = results[2][1].mode_rows(s2.config_hash)
    identical = len(a) == len(b) and all(
        x["frequency_hz"] == y["frequency_hz"] and x["damping_ratio"] == y["damping_ratio"]
        for x, y in zip(a, b, strict=True)
    )
    windows = results[2][1].window_modes(s2.config_hash)
    groups = track_modes(windows, config.tracking)
    print("\ntracked drift (Hz/day), least squares over all windows, vs truth:")
    print(f"{'vehicle':8} {'cond':5} {'mode':>4} {'measured':>9} {'truth':>9}")
    for (vehicle, _, condition), tracks in groups.items():
        for track in tracks[:2]:
            truth = (
                spec.true_frequencies_hz(vehicle, condition, 1)
                - spec.true_frequencies_hz(vehicle, condition, 0)
            )[track.number - 1]
            print(
                f"{vehicle:8} {condition:5} {track.number:4d} {slope_hz_per_day(track):9.4f} "
                f"{truth:9.4f}"
            )
    for _, store in results.values():
        store.dispose()

    print("\n                          measured     target")
    print(
        f"speed-up 2 vs 1 workers   {speedup:8.2f}×   ≥ 1.80×  "
        f"{'met' if speedup >= 1.8 else 'NOT met'}"
    )
    print(
        f"per-window overhead (1 w) {100 * same_run[1]:8.1f} %   < 10 %   "
        f"{'met' if same_run[1] < 0.10 else 'NOT met'}  (wall / n vs the workers' OMA wall)"
    )
    print(
        f"per-window overhead (2 w) {100 * same_run[2]:8.1f} %   < 10 %   "
        f"{'met' if same_run[2] < 0.10 else 'NOT met'}  (2·wall / n vs the workers' OMA wall)"
    )
    print(
        f"  vs the in-process window: {100 * overhead:.1f} % (1 w), {100 * overhead2:.1f} % "
        "(2 w) — measured at another moment, so other load on the machine enters"
    )
    print("from CPU times (independent of other load on the machine):")
    print(
        f"driver CPU per window     {1e3 * cpu_use[2] / spec.n_windows:8.2f} ms  "
        f"({100 * driver_share:.1f} % of the OMA CPU)"
    )
    print(
        f"per-window overhead (CPU) {100 * cpu_overhead:8.1f} %   < 10 %   "
        f"{'met' if cpu_overhead < 0.10 else 'NOT met'}  (driver + worker-side vs OMA)"
    )
    print(f"speed-up on 2 free cores  {bound:8.2f}×   (2·W / (W + driver), W = worker CPU)")
    print(
        f"machine ceiling           {ceiling:8.2f}×   (the same OMA windows in 2 plain "
        f"processes vs 1, no batch machinery); batch reaches "
        f"{100 * speedup / ceiling:.0f} % of it"
    )
    print(f"stores of both runs identical: {identical}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
