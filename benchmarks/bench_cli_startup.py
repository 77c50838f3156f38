"""Command-line start-up benchmark: what a user waits for, imports included.

Usage::

    python benchmarks/bench_cli_startup.py [--repeat 5]

Times, as whole processes (``python -m railmodal ...``, wall clock, best and median of
``--repeat`` runs, single-threaded BLAS):

* ``railmodal --version`` — the cost of starting the command line (target < 0.2 s);
* ``railmodal oma RECORD.npz --method polymax`` on the six-mode 18 ch × 30 s × 1024 Hz bogie
  record of the OMA benchmark, default settings, JSON written (target < 0.6 s);
* the same identification called in-process (no start-up), for the share the imports take;
* the import costs alone: numpy; the scipy modules the PolyMAX path needs (``linalg``,
  ``fft``, ``cluster.hierarchy``); ``railmodal.oma.analysis``; ``railmodal.io.readers``;
  ``railmodal.cli.oma``.

The machine is shared: the script prints the load average before and after.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _load() -> str:
    try:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "n/a"


def _time_process(argv: list[str], repeat: int, env: dict[str, str]) -> tuple[float, float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        done = subprocess.run(argv, capture_output=True, text=True, env=env, check=False)
        times.append(time.perf_counter() - start)
        if done.returncode != 0:
            raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}): {done.stderr[-400:]}")
    return min(times), statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per command (default 5)")
    args = parser.parse_args()

    from threadpoolctl import threadpool_limits

    from railmodal.io.writers.npz import write_npz
    from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
    from railmodal.oma.synthetic import AmbientSettings, ambient_accelerations, bogie_frame_model

    env = dict(os.environ)
    for key in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env[key] = "1"
    python = sys.executable
    print(f"load average before: {_load()}  (python {sys.version.split()[0]})")

    with tempfile.TemporaryDirectory() as folder:
        record = ambient_accelerations(
            bogie_frame_model(18, rng=0),
            AmbientSettings(sample_rate_hz=1024.0, duration_s=30.0, noise_ratio=0.05),
            rng=1,
        )
        path = Path(folder) / "bogie.npz"
        write_npz(record, path)
        out = Path(folder) / "modes.json"

        rows = []
        best, median = _time_process([python, "-m", "railmodal", "--version"], args.repeat, env)
        rows.append(("railmodal --version", best, median, 0.2))
        oma_cmd = [
            python,
            "-m",
            "railmodal",
            "-q",
            "oma",
            str(path),
            "--method",
            "polymax",
            "--json",
            str(out),
        ]
        best, median = _time_process(oma_cmd, args.repeat, env)
        rows.append(("railmodal oma (polymax, defaults)", best, median, 0.6))
        for module in (
            "numpy",
            "scipy.linalg, scipy.fft, scipy.cluster.hierarchy",
            "railmodal.oma.analysis",
            "railmodal.io.readers",
            "railmodal.cli.oma",
        ):
            best, median = _time_process([python, "-c", f"import {module}"], args.repeat, env)
            rows.append((f"import {module}", best, median, None))

        inproc = []
        with threadpool_limits(1):
            for _ in range(args.repeat):
                start = time.perf_counter()
                operational_modal_analysis(record, settings=OmaSettings(method="polymax"))
                inproc.append(time.perf_counter() - start)
        rows.append(("identification in-process", min(inproc), statistics.median(inproc), None))

    print(f"\n{'what':40s} {'best (s)':>9s} {'median (s)':>11s} {'target (s)':>11s}")
    for name, best, median, target in rows:
        flag = "" if target is None else ("  ok" if best < target else "  over")
        target_text = "" if target is None else f"{target:.2f}"
        print(f"{name:40s} {best:9.3f} {median:11.3f} {target_text:>11s}{flag}")
    print(f"\nload average after: {_load()}")


if __name__ == "__main__":
    main()
