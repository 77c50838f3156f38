"""Memory and time of reading + checking a long TDMS recording.

Target (issue 4): reading and checking 600 s × 36 channels × 1024 Hz from TDMS stays
within 2× the memory of the raw samples. Each method runs in a fresh Python process that
reports its peak resident memory above the post-import baseline (``ru_maxrss``) and the
peak of traced numpy allocations (``tracemalloc``), so the runs cannot affect each other.

Methods compared in one run:

- ``railmodal``: ``read_recording(path)`` (lazy ``TdmsFile.open``, rows filled one channel
  at a time) followed by the full checks (run inside ``read_recording``);
- ``nptdms eager``: ``TdmsFile.read(path)`` then ``numpy.vstack`` of the channels, the usual
  way without railmodal (no checks).

A second table times reading UFF files (18 channels × 120 s × 1024 Hz as 58b, and × 30 s as
ASCII 58) with railmodal and with pyuff, the usual Python reader, on the same files.

Usage::

    python benchmarks/bench_recordings.py [--seconds 600] [--channels 36] [--rate 1024]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def write_tdms(path: Path, seconds: float, n_channels: int, rate: float) -> int:
    """Write float64 noise in 60 s segments; return the number of samples per channel."""
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    n_total = int(seconds * rate)
    block = int(60 * rate)
    rng = np.random.default_rng(0)
    with TdmsWriter(path) as writer:
        first = True
        for start in range(0, n_total, block):
            n = min(block, n_total - start)
            objects = []
            if first:
                objects = [RootObject({"title": "benchmark"}), GroupObject("bogie")]
            for ch in range(n_channels):
                properties = (
                    {
                        "wf_increment": 1.0 / rate,
                        "wf_start_offset": 0.0,
                        "unit_string": "m/s^2",
                        "node": str(100 + ch // 2),
                        "direction": "+z" if ch % 2 == 0 else "+y",
                    }
                    if first
                    else {}
                )
                objects.append(
                    ChannelObject(
                        "bogie", f"A{ch:02d}", rng.standard_normal(n), properties=properties
                    )
                )
            writer.write_segment(objects)
            first = False
    return n_total


def _rss_bytes() -> int:
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def child(method: str, path: str) -> None:
    """Run one method and print a JSON line with its figures."""
    import tracemalloc

    from nptdms import TdmsFile

    from railmodal.io.readers import read_recording

    baseline = _rss_bytes()
    tracemalloc.start()
    t0 = time.perf_counter()
    if method == "railmodal":
        recording = read_recording(path)
        shape = recording.data.shape
        n_issues = len(recording.checks.issues)
    else:
        tdms = TdmsFile.read(path)
        data = np.vstack([c[:] for c in tdms.groups()[0].channels()])
        shape = data.shape
        n_issues = -1
    elapsed = time.perf_counter() - t0
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(
        json.dumps(
            {
                "method": method,
                "seconds": elapsed,
                "peak_rss_above_baseline": peak - baseline,
                "traced_peak": traced_peak,
                "shape": list(shape),
                "issues": n_issues,
            }
        )
    )


def uff_comparison(folder: Path) -> list[tuple[str, float, float]]:
    """Seconds to read the same UFF files with railmodal and with pyuff."""
    import pyuff

    from railmodal.io.readers import read_recording
    from railmodal.io.writers import write_recording
    from railmodal.recording import Recording

    rng = np.random.default_rng(1)
    out = []
    for label, seconds, binary in (
        ("UFF 58b, 18 ch × 120 s", 120, True),
        ("UFF 58 ASCII, 18 ch × 30 s", 30, False),
    ):
        rec = Recording(rng.standard_normal((18, int(seconds * 1024))), 1024.0)
        path = folder / f"bench_{int(binary)}.uff"
        write_recording(rec, path, binary=binary)
        t0 = time.perf_counter()
        ours = read_recording(path)
        t_ours = time.perf_counter() - t0
        t0 = time.perf_counter()
        sets = pyuff.UFF(str(path)).read_sets()
        t_pyuff = time.perf_counter() - t0
        assert np.array_equal(ours.data[0], np.asarray(sets[0]["data"]))
        out.append((label, t_ours, t_pyuff))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=600.0)
    parser.add_argument("--channels", type=int, default=36)
    parser.add_argument("--rate", type=float, default=1024.0)
    parser.add_argument("--child", nargs=2, metavar=("METHOD", "PATH"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "long.tdms"
        t0 = time.perf_counter()
        n = write_tdms(path, args.seconds, args.channels, args.rate)
        raw = n * args.channels * 8
        print(
            f"TDMS file: {args.seconds:g} s × {args.channels} channels × {args.rate:g} Hz float64 "
            f"= {raw / 2**20:.1f} MiB of raw samples ({path.stat().st_size / 2**20:.1f} MiB on "
            f"disk, written in {time.perf_counter() - t0:.1f} s)"
        )
        rows = []
        for method in ("railmodal", "nptdms eager"):
            result = subprocess.run(
                [sys.executable, __file__, "--child", method, str(path)],
                check=True,
                capture_output=True,
                text=True,
            )
            rows.append(json.loads(result.stdout.strip().splitlines()[-1]))
    print()
    print(
        f"{'method':<34s} {'time s':>8s} {'peak RSS MiB':>13s} {'× raw':>7s} "
        f"{'traced MiB':>11s} {'× raw':>7s}"
    )
    for r in rows:
        label = r["method"] + (" (read + checks)" if r["method"] == "railmodal" else " (read only)")
        print(
            f"{label:<34s} {r['seconds']:8.2f} {r['peak_rss_above_baseline'] / 2**20:13.1f} "
            f"{r['peak_rss_above_baseline'] / raw:7.2f} {r['traced_peak'] / 2**20:11.1f} "
            f"{r['traced_peak'] / raw:7.2f}"
        )
    print()
    print(
        f"{'UFF read (same files)':<34s} {'railmodal s':>12s} {'pyuff s':>9s}"
        "  (railmodal incl. checks)"
    )
    with tempfile.TemporaryDirectory() as folder:
        for label, t_ours, t_pyuff in uff_comparison(Path(folder)):
            print(f"{label:<34s} {t_ours:12.2f} {t_pyuff:9.2f}")
    ours = rows[0]
    ratio = max(ours["peak_rss_above_baseline"], ours["traced_peak"]) / raw
    verdict = "met" if ratio <= 2.0 else "NOT met"
    print()
    print(f"target: read + check within 2× raw samples -> {ratio:.2f}× ({verdict})")


if __name__ == "__main__":
    main()
