"""OMA benchmark: railmodal PolyMAX / SSI-cov vs pyOMA2 pLSCF / SSI-cov on the same record.

Usage::

    python benchmarks/bench_oma.py [--quick] [--peers-300s]

The record is the six-mode, 18-channel, 30 s, 1024 Hz synthetic bogie record of the OMA issue
(43.8, 62.0, 82.8, 84.2, 102.6, 118.0 Hz; 0.8–2.5 %; 5 % noise), generated exactly in discrete
time by :mod:`railmodal.oma.synthetic`. Every timed run is single-threaded (BLAS pinned with
threadpoolctl). Memory is the peak growth of traced Python/numpy allocations (tracemalloc)
during the run. pyOMA2 (PyPI ``pyoma-2``, optional) is given the true frequencies for its
manual pole extraction (``mpe(sel_freq=...)``), which favours it; railmodal selects
automatically.

Reported per tool: wall and CPU time, peak memory growth, modes found (within 1 % of a true mode),
whether 82.8/84.2 Hz are separated, RMS frequency error (%), RMS damping error (% relative)
and the smallest MAC with the true shapes over the found modes.
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from railmodal.cli.oma import _read_recording
from railmodal.modal import mac_matrix
from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
from railmodal.oma.synthetic import AmbientSettings, ambient_accelerations, bogie_frame_model

BAND = (30.0, 130.0)


def _measure(func: Callable[[], Any], repeats: int = 1) -> tuple[tuple[float, float], float, Any]:
    """Best (wall, CPU) time in s over ``repeats``, peak traced memory growth (MB), result."""
    best, best_cpu = np.inf, np.inf
    result = None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        result = func()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    tracemalloc.start()
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    func()
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    return (best, best_cpu), peak / 1e6, result


def _score(freqs, damping, shapes, model) -> dict[str, Any]:
    """Match identified modes to the true ones (nearest within 1 %)."""
    freqs = np.asarray(freqs, float)
    damping = np.asarray(damping, float)
    used, f_err, d_err, macs = set(), [], [], []
    matched = {}
    for i, (f_true, z_true) in enumerate(
        zip(model.frequencies_hz, model.damping_ratios, strict=True)
    ):
        if freqs.size == 0:
            break
        rel = np.abs(freqs - f_true) / f_true
        order = np.argsort(rel)
        for j in order:
            if rel[j] > 0.01:
                break
            if j in used:
                continue
            used.add(int(j))
            matched[i] = int(j)
            f_err.append(100 * (freqs[j] - f_true) / f_true)
            d_err.append(100 * (damping[j] - z_true) / z_true)
            if shapes is not None:
                macs.append(mac_matrix(shapes[:, j], model.shapes[:, i])[0, 0])
            break
    separated = 2 in matched and 3 in matched
    return {
        "found": len(matched),
        "spurious": int(freqs.size - len(matched)),
        "separated": separated,
        "f_rms": float(np.sqrt(np.mean(np.square(f_err)))) if f_err else np.nan,
        "z_rms": float(np.sqrt(np.mean(np.square(d_err)))) if d_err else np.nan,
        "mac_min": float(min(macs)) if macs else np.nan,
    }


def _railmodal(record, method: str, model):
    settings = OmaSettings(method=method, fmin_hz=BAND[0], fmax_hz=BAND[1])

    def run():
        return operational_modal_analysis(record, settings=settings)

    seconds, memory, result = _measure(run, repeats=5)
    modes = result.modes
    score = _score(modes.frequencies_hz, modes.damping_ratios, modes.shapes, model)
    return seconds, memory, score


def _pyoma2(record, algorithm: str, model, order: int):
    from pyoma2.algorithms import SSI, pLSCF
    from pyoma2.setup import SingleSetup

    for name in list(logging.root.manager.loggerDict):
        if name.startswith("pyoma2"):
            logging.getLogger(name).setLevel(logging.WARNING)

    data = np.ascontiguousarray(record.data.T)
    fs = record.sample_rate_hz

    def run():
        setup = SingleSetup(data, fs=fs)
        if algorithm == "plscf":
            alg = pLSCF(name="plscf", ordmax=order, nxseg=1024)
        else:
            alg = SSI(name="ssi", br=30, ordmax=order, method="cov")
        setup.add_algorithms(alg)
        setup.run_by_name(alg.name)
        if algorithm == "ssi":
            setup.mpe(alg.name, sel_freq=list(model.frequencies_hz), order_in="find_min")
        else:  # "find_min" finds no stable pole on this record; take the highest order's
            # poles (pyOMA2 stores orders 0 … ordmax − 1)
            try:
                setup.mpe(alg.name, sel_freq=list(model.frequencies_hz), order=order - 1)
            except (IndexError, ValueError):
                pass
        return alg.result

    seconds, memory, result = _measure(run, repeats=1)
    if getattr(result, "Fn", None) is None:
        return seconds, memory, _score([], [], None, model)
    freqs = np.atleast_1d(np.asarray(result.Fn if result.Fn is not None else [], float))
    damping = np.atleast_1d(np.asarray(result.Xi if result.Xi is not None else [], float))
    shapes = np.asarray(result.Phi) if result.Phi is not None else np.zeros((0, 0))
    if freqs.size == 0 or shapes.ndim != 2:
        return seconds, memory, _score([], [], None, model)
    keep = np.isfinite(freqs)
    # pyOMA2 returns one entry per requested frequency; duplicates mean unresolved modes
    freqs, damping, shapes = freqs[keep], damping[keep], shapes[:, keep]
    unique = np.unique(np.round(freqs, 6), return_index=True)[1]
    score = _score(freqs[unique], damping[unique], shapes[:, unique], model)
    return seconds, memory, score


def _row(name: str, seconds: tuple[float, float], memory: float, score: dict[str, Any]) -> str:
    return (
        f"{name:<34} {seconds[0]:8.3f} {seconds[1]:8.3f} {memory:9.1f} {score['found']:>3}/6 "
        f"{'yes' if score['separated'] else 'no':>5} {score['spurious']:>4} "
        f"{score['f_rms']:8.3f} {score['z_rms']:8.2f} {score['mac_min']:8.4f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the pyOMA2 pLSCF run")
    parser.add_argument(
        "--peers-300s",
        action="store_true",
        help="also run pyOMA2 SSI-cov on the 300 s record (≈ +2.6 GB)",
    )
    args = parser.parse_args()
    logging.getLogger("pyoma2").setLevel(logging.WARNING)
    os.environ.setdefault("TQDM_DISABLE", "1")
    model = bogie_frame_model(18, rng=0)
    generated = ambient_accelerations(model, AmbientSettings(duration_s=30.0), rng=100)
    with tempfile.TemporaryDirectory() as folder:  # both tools read the same NPZ file
        path = Path(folder) / "bogie_30s.npz"
        np.savez(
            path,
            data=generated.data,
            fs=generated.sample_rate_hz,
            channels=np.array(generated.channel_names),
        )
        record = _read_recording(path)
    long_record = ambient_accelerations(model, AmbientSettings(duration_s=300.0), rng=100)
    model72 = bogie_frame_model(72, rng=0)
    record72 = ambient_accelerations(model72, AmbientSettings(duration_s=30.0), rng=100)

    header = (
        f"{'tool / method':<34} {'wall[s]':>8} {'cpu[s]':>8} {'mem[MB]':>9} {'found':>5} "
        f"{'pair':>5} {'spur':>4} {'fRMS[%]':>8} {'ζRMS[%]':>8} {'MACmin':>8}"
    )
    print("OMA benchmark, 18 ch × 30 s × 1024 Hz, single-threaded (BLAS pinned to 1 thread)")
    print(header)
    print("-" * len(header))
    rows = {}
    with threadpool_limits(1):
        rows["rm_polymax"] = _railmodal(record, "polymax", model)
        print(_row("railmodal PolyMAX (all orders ≤64)", *rows["rm_polymax"]))
        rows["rm_ssi"] = _railmodal(record, "ssi", model)
        print(_row("railmodal SSI-cov (30 br, ≤80 st)", *rows["rm_ssi"]))
        rows["rm_fdd"] = _railmodal(record, "fdd", model)
        print(_row("railmodal EFDD", *rows["rm_fdd"]))
        try:
            rows["py_ssi"] = _pyoma2(record, "ssi", model, 100)
            print(_row("pyOMA2 SSI-cov (30 br, ≤100)", *rows["py_ssi"]))
            if not args.quick:
                rows["py_plscf"] = _pyoma2(record, "plscf", model, 30)
                print(_row("pyOMA2 pLSCF (order 30)", *rows["py_plscf"]))
        except ImportError:
            print("pyOMA2 not installed (pip install pyoma-2): peer rows skipped")
        rows["rm_polymax_300"] = _railmodal(long_record, "polymax", model)
        print(_row("railmodal PolyMAX, 300 s record", *rows["rm_polymax_300"]))
        if args.peers_300s and "py_ssi" in rows:
            rows["py_ssi_300"] = _pyoma2(long_record, "ssi", model, 100)
            print(_row("pyOMA2 SSI-cov, 300 s record", *rows["py_ssi_300"]))
        rows["rm_polymax_72"] = _railmodal(record72, "polymax", model72)
        print(_row("railmodal PolyMAX, 72 channels", *rows["rm_polymax_72"]))
        rows["rm_ssi_72"] = _railmodal(record72, "ssi", model72)
        print(_row("railmodal SSI-cov, 72 channels", *rows["rm_ssi_72"]))

    t_pm, c_pm = rows["rm_polymax"][0]
    print()
    print("Targets (railmodal full PolyMAX pipeline, 30 s, 18 channels):")
    print(
        f"  wall time {t_pm:.3f} s, CPU time {c_pm:.3f} s (target < 0.5 s): "
        f"wall {'met' if t_pm < 0.5 else 'NOT met'}, CPU {'met' if c_pm < 0.5 else 'NOT met'}"
    )
    mem = rows["rm_polymax"][1]
    print(
        f"  peak memory growth {mem:.1f} MB (target < 300 MB): {'met' if mem < 300 else 'NOT met'}"
    )
    ratio = rows["rm_polymax_300"][0][1] / c_pm
    print(
        f"  300 s / 30 s CPU cost ratio {ratio:.2f} (target < 3): "
        f"{'met' if ratio < 3 else 'NOT met'}"
    )
    for key, name, target in (("py_plscf", "pLSCF order 30", 30.0), ("py_ssi", "SSI-cov", 1.0)):
        if key in rows:
            wall = rows[key][0][0] / t_pm
            cpu = rows[key][0][1] / c_pm
            print(
                f"  speed-up vs pyOMA2 {name}: wall {wall:.1f}×, CPU {cpu:.1f}× "
                f"(target {'≥' if target > 1 else '>'} {target:g}×): "
                f"wall {'met' if wall >= target else 'NOT met'}, "
                f"CPU {'met' if cpu >= target else 'NOT met'}"
            )
    print("Note: on a machine shared with other jobs, wall time includes waiting for a core;")
    print("CPU time (time.process_time, one BLAS thread) is the work done. railmodal: best of")
    print("5 runs; pyOMA2: one run each (its pLSCF takes tens of seconds).")


if __name__ == "__main__":
    main()
