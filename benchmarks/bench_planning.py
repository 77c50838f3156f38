"""Frequency-plan speed: the vectorized evaluation against a plain Python loop.

The issue's target: 20 wheel-polygon orders × 200 speeds × 5 wheel diameters × 50 modes
evaluates in under 0.2 s. Both columns are measured in this run on the same plan; the
loop is what a spreadsheet-style implementation does (one λ and one verdict at a time)
and its verdicts are compared with the vectorized ones.

Run: ``python benchmarks/bench_planning.py``
"""

from __future__ import annotations

import math
import time

import numpy as np

from railmodal.planning import FrequencyPlan, PlanCase, builtin_criteria, wheel_polygon


def make_plan(criteria_names):
    crit = builtin_criteria()
    rng = np.random.default_rng(0)
    modes = np.sort(rng.uniform(20.0, 400.0, 50))
    return FrequencyPlan(
        (wheel_polygon(range(1, 21)),),
        (PlanCase("bogie frame", "AW0", modes, tuple(crit[c] for c in criteria_names)),),
        np.linspace(20.0, 160.0, 200),
        np.linspace(0.77, 0.84, 5),
    )


def best_of(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def python_loop(plan):
    """One check at a time, as a spreadsheet or a naive script would."""
    failed = 0
    case = plan.cases[0]
    for criterion in case.criteria:
        lo, hi = criterion.lower_factor, criterion.upper_factor
        for order in plan.line_order.tolist():
            for v in plan.speeds_kmh.tolist():
                for d in plan.diameters_m.tolist():
                    f = v * order / (3.6 * math.pi * d)
                    for f_n in case.frequencies_hz.tolist():
                        lam = f / f_n
                        margin = 100.0 * max(lo - lam, lam - hi)
                        if margin <= 0:
                            failed += 1
    return failed


def main() -> None:
    print("plan: 20 orders × 200 speeds × 5 diameters × 50 modes (best of 5)")
    print(
        f"{'criteria':<18}{'checks':>10}{'vectorized s':>15}{'python loop s':>16}"
        f"{'speed-up':>10}{'target':>10}"
    )
    for names in (("eq11",), ("eq10", "eq11", "eq14")):
        plan = make_plan(names)
        t_vec, result = best_of(plan.evaluate)
        t_loop, failed = best_of(lambda p=plan: python_loop(p), repeat=1)
        assert failed == result.n_failed, (failed, result.n_failed)
        verdict = "met" if t_vec < 0.2 else "MISSED"
        print(
            f"{'+'.join(names):<18}{result.n_checks:>10,}{t_vec:>15.4f}{t_loop:>16.3f}"
            f"{t_loop / t_vec:>9.0f}×{'< 0.2 s ' + verdict:>14}"
        )
    plan = make_plan(("eq11",))
    result = plan.evaluate()
    t0 = time.perf_counter()
    n = sum(1 for _ in result.check_rows())
    t_rows = time.perf_counter() - t0
    print(
        f"row export (dicts for JSON/CSV, eq11): {n:,} rows in {t_rows:.2f} s; "
        f"conflict ranges: {len(result.conflicts):,}"
    )


if __name__ == "__main__":
    main()
