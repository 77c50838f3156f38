"""Benchmark: the four drop conditions end to end (integration, MEM, identification).

Prints, for each preset, the wall time of each stage for all four conditions (10 s each at
Δt = 1 ms) and the identification accuracy on every mode excited with ≥ 5 % of the energy.
Target (issue 3): all four conditions with MEM and identification under 1 s on 2 cores.

Run: python benchmarks/bench_droptest.py [--preset metro] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from threadpoolctl import threadpool_limits

from railmodal.vehicle.drop_analysis import analyse_condition, identify_condition
from railmodal.vehicle.droptest import CONDITIONS, DropSettings, simulate_drop
from railmodal.vehicle.energy import motion_mode_energy
from railmodal.vehicle.model import build_model
from railmodal.vehicle.modes import vehicle_modes
from railmodal.vehicle.presets import load_preset


def stage_times(preset: str, settings: DropSettings) -> dict[str, float]:
    model = build_model(load_preset(preset))
    t0 = time.perf_counter()
    modes = vehicle_modes(model)
    t1 = time.perf_counter()
    responses = [simulate_drop(model, c, settings) for c in CONDITIONS.values()]
    t2 = time.perf_counter()
    energies = [motion_mode_energy(model, modes, r.time_s, r.displacement, r.velocity)
                for r in responses]
    t3 = time.perf_counter()
    for response, energy in zip(responses, energies, strict=True):
        shares = energy.window_shares()
        excited = [label for label, s in zip(energy.labels, shares, strict=True) if s >= 0.05]
        identify_condition(response, modes, model, excited)
    t4 = time.perf_counter()
    return {"eigen": t1 - t0, "integration": t2 - t1, "mem": t3 - t2,
            "identification": t4 - t3, "total": t4 - t0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", action="append", help="preset(s); default both")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    presets = args.preset or ["metro", "manchester-1"]
    settings = DropSettings(duration_s=10.0, dt_s=1e-3)
    print("railmodal drop-test benchmark: 4 conditions x 10 s at dt = 1 ms (best of "
          f"{args.repeat}); BLAS limited to 1 thread")
    with threadpool_limits(1):
        stage_times(presets[0], settings)  # warm-up (imports, caches)
        for preset in presets:
            runs = [stage_times(preset, settings) for _ in range(args.repeat)]
            best = {k: min(r[k] for r in runs) for k in runs[0]}
            print(f"\n{preset}: " + ", ".join(f"{k} {v * 1000:.0f} ms" for k, v in best.items())
                  + f"   target total < 1000 ms: {'met' if best['total'] < 1 else 'NOT met'}")
            model = build_model(load_preset(preset))
            modes = vehicle_modes(model)
            print(f"  {'cond':4s} {'mode':28s} {'share':>6s} {'f_d th':>8s} {'ERA err%':>9s} "
                  f"{'ζ err%':>7s} {'FFT err%':>9s}")
            worst_f, worst_z, worst_fft = 0.0, 0.0, 0.0
            for condition in CONDITIONS.values():
                analysis = analyse_condition(model, modes, condition, settings)
                shares = {k: max(analysis.shares_initial[k], analysis.shares_decay[k])
                          for k in analysis.excited}
                rows = {(r.label, r.method): r for r in analysis.identified}
                for label in analysis.excited:
                    era, fft = rows.get((label, "era")), rows.get((label, "fft"))
                    if era is None:
                        continue
                    e = era.error_percent
                    z = era.damping_error_percent
                    f = fft.error_percent if fft else None
                    worst_f = max(worst_f, abs(e) if e is not None else np.inf)
                    worst_z = max(worst_z, abs(z) if z is not None else np.inf)
                    worst_fft = max(worst_fft, abs(f) if f is not None else 0.0)
                    fmt = lambda v: "missed" if v is None else f"{v:+.3f}"  # noqa: E731
                    print(f"  ({condition.name})  {label:28s} {100 * shares[label]:5.1f}% "
                          f"{era.theoretical_damped_frequency_hz:8.4f} {fmt(e):>9s} "
                          f"{fmt(z):>7s} {fmt(f):>9s}")
            print(f"  worst |error|: ERA frequency {worst_f:.3f} % (bar 0.5 %), ERA damping "
                  f"{worst_z:.2f} % (bar 10 %), FFT frequency {worst_fft:.2f} % "
                  "(paper's largest 6.5 %)")


if __name__ == "__main__":
    main()
