"""Benchmark: the four drop conditions end to end, as `railmodal vehicle droptest` runs them.

For each preset: the wall time of the whole study (eigen analysis, the four Wilson-θ
integrations at the default Δt = 0.5 ms for 10 s after the last drop, MEM, the per-motion
FFT and the ERA identifications, the validity checks and the paper comparison), then per
stage, and the per-motion table (the paper's Table 3) against the eigen solution.
Target (issue 13): all four conditions with MEM and both identifications under 1 s.
The load average is printed beside the figures (the machine is shared).

Run: python benchmarks/bench_droptest.py [--preset metro] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import time

from threadpoolctl import threadpool_limits

from railmodal.vehicle.drop_analysis import drop_study, free_decay_start_s, identify_condition
from railmodal.vehicle.droptest import CONDITIONS, DropSettings, simulate_drop
from railmodal.vehicle.energy import motion_mode_energy
from railmodal.vehicle.model import build_vehicle_model
from railmodal.vehicle.modes import vehicle_modes
from railmodal.vehicle.presets import load_preset


def stage_times(preset: str, settings: DropSettings) -> dict[str, float]:
    """Wall time (s) of each stage for the four conditions."""
    model = build_vehicle_model(load_preset(preset))
    t0 = time.perf_counter()
    modes = vehicle_modes(model)
    t1 = time.perf_counter()
    responses = [simulate_drop(model, c, settings) for c in CONDITIONS.values()]
    t2 = time.perf_counter()
    energies = [
        motion_mode_energy(model, modes, r.time_s, r.displacement, r.velocity) for r in responses
    ]
    t3 = time.perf_counter()
    for response, energy in zip(responses, energies, strict=True):
        start = free_decay_start_s(response)
        shares = energy.window_shares(start, None)
        excited = [label for label, s in zip(energy.labels, shares, strict=True) if s >= 0.05]
        identify_condition(response, modes, model, excited)
    t4 = time.perf_counter()
    return {"eigen": t1 - t0, "integration": t2 - t1, "mem": t3 - t2, "identification": t4 - t3}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", action="append", help="preset(s); default both")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    presets = args.preset or ["metro", "manchester-1"]
    settings = DropSettings()
    load = os.getloadavg()
    print(
        f"railmodal drop-test benchmark: 4 conditions, 10 s after the last drop at "
        f"dt = {1e3 * settings.dt_s:g} ms (best of {args.repeat}); BLAS limited to 1 thread; "
        f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    )
    with threadpool_limits(1):
        model = build_vehicle_model(load_preset(presets[0]))
        drop_study(model, list(CONDITIONS.values()), settings)  # warm-up (imports, caches)
        for preset in presets:
            model = build_vehicle_model(load_preset(preset))
            totals, cpus = [], []
            for _ in range(args.repeat):
                t, cpu = time.perf_counter(), time.process_time()
                study = drop_study(model, list(CONDITIONS.values()), settings)
                totals.append(time.perf_counter() - t)
                cpus.append(time.process_time() - cpu)
            stages = [stage_times(preset, settings) for _ in range(args.repeat)]
            best = {k: min(r[k] for r in stages) for k in stages[0]}
            total = min(totals)
            print(
                f"\n{preset}: whole study {total * 1000:.0f} ms wall, {min(cpus) * 1000:.0f} ms "
                f"CPU   target < 1000 ms: {'met' if total < 1 else 'NOT met'}   "
                f"(load {os.getloadavg()[0]:.2f})"
            )
            print("  stages: " + ", ".join(f"{k} {v * 1000:.0f} ms" for k, v in best.items()))
            print(
                f"  {'motion':17s} {'cond':4s} {'f peak':>8s} {'zeta_hp':>7s} {'f_d FFT':>8s} "
                f"{'f_d th':>8s} {'FFT err%':>8s} {'peak err%':>9s} {'ERA err%':>8s}"
            )
            worst_fft = worst_era = 0.0
            for r in study.motion_rows:

                def fmt(v, d=3):
                    return "—" if v is None else f"{v:+.{d}f}"

                print(
                    f"  {r.motion_type:17s} ({r.condition})  {r.peak_frequency_hz:8.4f} "
                    f"{r.damping_ratio or float('nan'):7.3f} {r.damped_frequency_hz:8.4f} "
                    f"{r.theory_damped_frequency_hz:8.4f} {fmt(r.error_percent, 2):>8s} "
                    f"{fmt(r.peak_error_percent, 2):>9s} {fmt(r.era_error_percent):>8s}"
                )
                worst_fft = max(worst_fft, abs(r.error_percent or float("inf")))
                worst_era = max(worst_era, abs(r.era_error_percent or float("inf")))
            print(
                f"  worst |error|: per-motion FFT {worst_fft:.2f} % (bar 3.5 %, paper's largest "
                f"6.5 %), ERA {worst_era:.3f} % (bar 0.1 %)"
            )


if __name__ == "__main__":
    main()
