"""OMA on records it was not built on: railmodal (three methods) vs pyOMA2 SSI-cov and pLSCF.

Usage::

    OMP_NUM_THREADS=1 PYTHONPATH=src python benchmarks/bench_oma_corpus.py [--real PATH.npz]
        [--no-peers] [--cases NAME,...]

Records: the generated corpus of :mod:`railmodal.oma.structures` (two coupled chains,
4 channels, 600 s, 100–200 Hz, 30 % noise, pink input, close pairs, local modes, drifting
line, hum, dead and clipped channels; the ``heldout_*`` cases were kept aside in the first
tuning and have been evaluated since) and,
with ``--real``, the Palisaden record (pyOMA2's test data, converted to NPZ; published modes
1.882 / 2.422 / 2.687 Hz, no damping or shapes to compare).

railmodal runs with default settings and only the band. pyOMA2 (PyPI ``pyoma-2``, 1.4.x,
optional) runs SSI-cov (``br`` = railmodal's block rows for the record, ``ordmax`` 80) and
pLSCF (``ordmax`` 30, ``nxseg`` = railmodal's FDD segment, at most 4096 samples); it has no
automatic selection, so it is *given the true frequencies* (``mpe(sel_freq=truth)``), which
favours it. Everything runs single-threaded (BLAS pinned with threadpoolctl).

Columns: modes found within 0.5 % of a true mode (one reported mode per true mode), missed,
spurious (reported modes paired with no true mode), the largest frequency error (%), the RMS
damping error (% relative) and the smallest MAC over the live channels of the found modes,
and the wall time of the analysis (s).
"""

from __future__ import annotations

import argparse
import logging
import os
import time
from dataclasses import dataclass

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("TQDM_DISABLE", "1")  # pyOMA2 progress bars

import numpy as np
from threadpoolctl import threadpool_limits

from railmodal.modal import mac_matrix
from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
from railmodal.oma.defaults import plan_record
from railmodal.oma.structures import CORPUS, generate, true_modes

PALISADEN_HZ = (1.882, 2.422, 2.687)


@dataclass(frozen=True)
class Truth:
    """Truth of one record (damping and shapes may be unknown)."""

    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray | None
    shapes: np.ndarray | None
    live: np.ndarray


@dataclass(frozen=True)
class Row:
    """One line of the table."""

    record: str
    tool: str
    found: int
    total: int
    spurious: int
    max_f_error: float
    z_rms: float
    mac_min: float
    wall_s: float


def score(truth: Truth, freqs, damping, shapes) -> tuple[int, int, float, float, float]:
    """Found, spurious, max |Δf| %, ζ RMS error %, min MAC."""
    freqs = np.asarray(freqs, float)
    used: set[int] = set()
    f_err, z_err, macs = [], [], []
    for i, f in enumerate(truth.frequencies_hz):
        if freqs.size == 0:
            break
        error = np.abs(freqs - f) / f
        order = [j for j in np.argsort(error) if j not in used and error[j] <= 0.005]
        if not order:
            continue
        j = int(order[0])
        used.add(j)
        f_err.append(100 * abs(freqs[j] - f) / f)
        if truth.damping_ratios is not None and damping is not None:
            z_err.append(100 * (damping[j] - truth.damping_ratios[i]) / truth.damping_ratios[i])
        if truth.shapes is not None and shapes is not None:
            macs.append(
                float(
                    mac_matrix(np.asarray(shapes)[truth.live, j], truth.shapes[truth.live, i])[0, 0]
                )
            )
    spurious = freqs.size - len(used)
    return (
        len(used),
        spurious,
        max(f_err) if f_err else float("nan"),
        float(np.sqrt(np.mean(np.square(z_err)))) if z_err else float("nan"),
        min(macs) if macs else float("nan"),
    )


def scored_row(name, tool, truth: Truth, freqs, damping, shapes, wall) -> Row:
    """A table row from identified frequencies (Hz), damping ratios and shapes."""
    found, spurious, ferr, zerr, mac = score(truth, freqs, damping, shapes)
    return Row(name, tool, found, truth.frequencies_hz.size, spurious, ferr, zerr, mac, wall)


def run_railmodal(name, data, fs, band, truth, method) -> Row:
    t0 = time.perf_counter()
    with threadpool_limits(1):
        result = operational_modal_analysis(
            data, fs, OmaSettings(method=method, fmin_hz=band[0], fmax_hz=band[1])
        )
    wall = time.perf_counter() - t0
    modes = result.modes
    shapes = np.array([m.shape for m in modes]).T if len(modes) else None
    return scored_row(
        name, f"railmodal {method}", truth, modes.frequencies_hz, modes.damping_ratios, shapes, wall
    )


def run_pyoma2(name, data, fs, band, truth, algorithm) -> Row:
    from pyoma2.algorithms import SSI, pLSCF
    from pyoma2.setup import SingleSetup

    for logger in list(logging.root.manager.loggerDict):
        if logger.startswith("pyoma2"):
            logging.getLogger(logger).setLevel(logging.ERROR)
    plan = plan_record(data.shape[1], fs, band[0], band[1], decimate=False)
    samples = np.ascontiguousarray(data.T)
    sel = [float(f) for f in truth.frequencies_hz]
    t0 = time.perf_counter()
    with threadpool_limits(1):
        setup = SingleSetup(samples, fs=fs)
        if algorithm == "plscf":
            order = 30
            nxseg = int(min(4096, round(plan.fdd_segment_s * fs)))
            alg = pLSCF(name="plscf", ordmax=order, nxseg=nxseg)
        else:
            order = 80
            alg = SSI(name="ssi", br=int(plan.ssi_block_rows), ordmax=order, method="cov")
        setup.add_algorithms(alg)
        setup.run_by_name(alg.name)
        # "find_min": the lowest order with a stable pole near each given frequency; when it
        # finds none (heavy noise), the poles of a high fixed order
        key = "order" if algorithm == "plscf" else "order_in"  # pyOMA2's two spellings
        for order_in in ("find_min", order - 2, order - 1):
            try:
                setup.mpe(alg.name, sel_freq=sel, **{key: order_in})
            except (IndexError, ValueError, TypeError, KeyError):
                continue
            found = getattr(alg.result, "Fn", None)
            if found is not None and np.size(found) > 0 and np.any(np.isfinite(found)):
                break
    wall = time.perf_counter() - t0
    result = alg.result
    freqs = getattr(result, "Fn", None)

    def nothing_found() -> Row:
        nan = float("nan")
        n_true = truth.frequencies_hz.size
        return Row(name, f"pyOMA2 {algorithm}", 0, n_true, 0, nan, nan, nan, wall)

    if freqs is None:
        return nothing_found()
    freqs = np.atleast_1d(np.asarray(freqs, float))
    damping = np.atleast_1d(np.asarray(result.Xi, float))
    shapes = np.asarray(result.Phi)
    if freqs.size == 0 or shapes.ndim != 2:
        return nothing_found()
    keep = np.isfinite(freqs)
    freqs, damping, shapes = freqs[keep], damping[keep], shapes[:, keep]
    unique = np.unique(np.round(freqs, 6), return_index=True)[1]  # duplicates: unresolved
    return scored_row(
        name, f"pyOMA2 {algorithm}", truth, freqs[unique], damping[unique], shapes[:, unique], wall
    )


def records(args):
    """Yield ``(name, data, fs, band, truth)``."""
    wanted = set(args.cases.split(",")) if args.cases else None
    for case in CORPUS:
        if wanted and case.name not in wanted:
            continue
        record = generate(case)
        tm = true_modes(case)
        inside = (tm.frequencies_hz >= case.band_hz[0]) & (tm.frequencies_hz <= case.band_hz[1])
        live = np.ones(len(case.sensors), dtype=bool)
        if case.dead_channel is not None:
            live[case.dead_channel] = False
        yield (
            case.name + (" (held out)" if case.held_out else ""),
            record.data,
            record.sample_rate_hz,
            case.band_hz,
            Truth(tm.frequencies_hz[inside], tm.damping_ratios[inside], tm.shapes[:, inside], live),
        )
    if args.real:
        with np.load(args.real) as archive:
            data, fs = archive["data"], float(archive["fs"])
        yield (
            "palisaden (real)",
            data,
            fs,
            (0.5, 5.0),
            Truth(np.array(PALISADEN_HZ), None, None, np.ones(data.shape[0], bool)),
        )


def main() -> None:
    logging.disable(logging.WARNING)  # pyOMA2 logs every step at INFO
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--real", default=None, help="Palisaden record as NPZ (data, fs)")
    parser.add_argument("--no-peers", action="store_true", help="skip pyOMA2")
    parser.add_argument("--cases", default=None, help="comma-separated case names")
    args = parser.parse_args()
    peers = not args.no_peers
    if peers:
        try:
            import importlib.metadata

            version = importlib.metadata.version("pyoma-2")
        except importlib.metadata.PackageNotFoundError:
            print("pyOMA2 not installed (pip install 'pyoma-2>=1.4,<1.5'): peer rows skipped")
            peers = False
    header = (
        f"{'record':<36} {'tool':<18} {'found':>7} {'spur':>4} {'max|Δf|%':>9} "
        f"{'ζRMS%':>7} {'MACmin':>7} {'wall[s]':>8}"
    )
    print(
        "OMA corpus benchmark, single-threaded; pyOMA2 "
        + (version if peers else "absent")
        + " given the true frequencies"
    )
    print(header)
    print("-" * len(header))
    for name, data, fs, band, truth in records(args):
        rows = [run_railmodal(name, data, fs, band, truth, m) for m in ("polymax", "ssi", "fdd")]
        if peers:
            for algorithm in ("ssi", "plscf"):
                try:
                    rows.append(run_pyoma2(name, data, fs, band, truth, algorithm))
                except Exception as exc:  # a peer failing is a result, not a crash
                    print(
                        f"{name:<36} pyOMA2 {algorithm}: failed ({type(exc).__name__}: "
                        f"{str(exc)[:60]})"
                    )
        for row in rows:
            print(
                f"{row.record:<36} {row.tool:<18} {row.found:>3}/{row.total:<3} "
                f"{row.spurious:>4} {row.max_f_error:9.3f} {row.z_rms:7.1f} "
                f"{row.mac_min:7.3f} {row.wall_s:8.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
