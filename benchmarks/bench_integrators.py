"""Time railmodal's integrators on a 12-DOF system × 10 000 steps, and compare Wilson-θ with
OpenSeesPy's ``integrator('WilsonTheta', θ)`` on the same system when openseespy is installed
(``pip install 'railmodal[bench-dynamics]'``).

The system is a 12-mass chain (masses 500–3000 kg, springs 0.4–5 MN/m, fixed at one end),
Rayleigh damping, a constant load on the free end from t = 0, Δt = 1 ms. Both codes start
from rest with the initial acceleration from the equation of motion (OpenSees is told it
with ``setNodeAccel``; it would otherwise assume zero). With a constant load OpenSees'
evaluation of the load at t + θΔt equals Bathe's extrapolation, so the two must agree to
round-off.

Run: ``python benchmarks/bench_integrators.py [--repeat N] [--threads N]``. Prints best-of-N
wall times. BLAS runs single-threaded by default (``--threads 1``): for these small matrices
(36 × 36 step maps, ~200 × 800 Hankel matrices) thread start-up costs more than it saves,
several times over on a busy 2-core machine.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import tempfile
import time

import numpy as np
from threadpoolctl import threadpool_limits

from railmodal.dynamics import exact_response, newmark, wilson_theta
from railmodal.identify import era_free_decay, fft_peak_frequencies

N_DOF = 12
DT = 1e-3
N_STEPS = 10_000
THETA = 1.4


def chain_system():
    """Masses (kg), spring stiffnesses (N/m), M, C, K and the load history (N)."""
    rng = np.random.default_rng(12)
    masses = rng.uniform(500.0, 3000.0, N_DOF)
    springs = rng.uniform(0.4e6, 5e6, N_DOF)  # spring i joins node i-1 (0 = ground) and i
    stiffness = np.zeros((N_DOF, N_DOF))
    for i, k in enumerate(springs):
        stiffness[i, i] += k
        if i > 0:
            stiffness[i - 1, i - 1] += k
            stiffness[i - 1, i] -= k
            stiffness[i, i - 1] -= k
    mass = np.diag(masses)
    alpha, beta = 0.5, 2e-4  # Rayleigh: C = αM + βK
    damping = alpha * mass + beta * stiffness
    load = np.zeros((N_STEPS + 1, N_DOF))
    load[:, -1] = 10e3
    return masses, springs, mass, damping, stiffness, load, (alpha, beta)


def best_time(function, repeat):
    best = np.inf
    result = None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def opensees_module():
    """Import openseespy.opensees; if its bundled shared libraries are not found, re-run
    this script once with ``LD_LIBRARY_PATH`` pointing at ``openseespylinux/lib``."""
    try:
        import openseespy.opensees as ops
    except ImportError as exc:
        spec = importlib.util.find_spec("openseespylinux")
        if spec is None or not spec.submodule_search_locations:
            return None, f"{type(exc).__name__}: {exc}"
        lib = os.path.join(next(iter(spec.submodule_search_locations)), "lib")
        current = os.environ.get("LD_LIBRARY_PATH", "")
        if not os.path.isdir(lib) or lib in current.split(os.pathsep):
            return None, f"{type(exc).__name__}: {exc}"
        path = os.pathsep.join(filter(None, [lib, current]))
        environment = dict(os.environ, LD_LIBRARY_PATH=path)
        os.execve(sys.executable, [sys.executable, *sys.argv], environment)
    return ops, ""


def opensees_wilson(ops, masses, springs, rayleigh, load_value, initial_acceleration):
    """Displacements (n_steps + 1, n_dof) from OpenSees' Wilson-θ on the chain."""
    ops.wipe()
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    for node in range(N_DOF + 1):
        ops.node(node, 0.0)
    ops.fix(0, 1)
    for i in range(N_DOF):
        ops.mass(i + 1, float(masses[i]))
        ops.uniaxialMaterial("Elastic", i + 1, float(springs[i]))
        # zeroLength elements take no Rayleigh damping unless asked
        ops.element("zeroLength", i + 1, i, i + 1, "-mat", i + 1, "-dir", 1, "-doRayleigh", 1)
    ops.rayleigh(rayleigh[0], rayleigh[1], 0.0, 0.0)
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(N_DOF, float(load_value))
    for i in range(N_DOF):
        ops.setNodeAccel(i + 1, 1, float(initial_acceleration[i]), "-commit")
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.test("NormDispIncr", 1e-12, 10)
    ops.algorithm("Linear")
    ops.integrator("WilsonTheta", THETA)
    ops.analysis("Transient")
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "disp.out")
        ops.recorder(
            "Node",
            "-file",
            path,
            "-precision",
            16,
            "-node",
            *range(1, N_DOF + 1),
            "-dof",
            1,
            "disp",
        )
        status = ops.analyze(N_STEPS, DT)
        ops.remove("recorders")
        ops.wipe()
        values = np.loadtxt(path)
    if status != 0:
        raise RuntimeError(f"OpenSees analyze returned {status}")
    return np.vstack([np.zeros(N_DOF), values.reshape(N_STEPS, N_DOF)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per timing (best of)")
    parser.add_argument("--threads", type=int, default=1, help="BLAS threads (0: library default)")
    args = parser.parse_args()
    if args.threads > 0:
        with threadpool_limits(limits=args.threads):
            run(args)
    else:
        run(args)


def run(args: argparse.Namespace) -> None:
    """Measure and print."""
    masses, springs, mass, damping, stiffness, load, rayleigh = chain_system()
    print(
        f"system: {N_DOF}-DOF chain, {N_STEPS} steps of {DT * 1e3:g} ms "
        f"({N_STEPS * DT:g} s), best of {args.repeat}, BLAS threads: "
        f"{args.threads or 'default'}"
    )
    rows = []
    t_wilson, wilson = best_time(
        lambda: wilson_theta(mass, damping, stiffness, load, DT, theta=THETA), args.repeat
    )
    t_newmark, trapezoidal = best_time(
        lambda: newmark(mass, damping, stiffness, load, DT), args.repeat
    )
    t_exact, exact = best_time(
        lambda: exact_response(mass, damping, stiffness, load, DT), args.repeat
    )
    scale = np.abs(exact.displacement).max()
    rows.append(
        (
            "railmodal wilson_theta (θ=1.4)",
            t_wilson,
            np.abs(wilson.displacement - exact.displacement).max() / scale,
        )
    )
    rows.append(
        (
            "railmodal newmark (β=¼, γ=½)",
            t_newmark,
            np.abs(trapezoidal.displacement - exact.displacement).max() / scale,
        )
    )
    rows.append(("railmodal exact_response (FOH)", t_exact, 0.0))
    ops, why = opensees_module()
    opensees_note = ""
    if ops is None:
        opensees_note = f"OpenSeesPy not available ({why}); install railmodal[bench-dynamics]"
    else:
        t_ops, ops_disp = best_time(
            lambda: opensees_wilson(
                ops, masses, springs, rayleigh, load[0, -1], wilson.acceleration[0]
            ),
            args.repeat,
        )
        rows.append(
            (
                "OpenSeesPy integrator WilsonTheta 1.4",
                t_ops,
                np.abs(ops_disp - exact.displacement).max() / scale,
            )
        )
        difference = np.abs(ops_disp - wilson.displacement).max()
        opensees_note = (
            f"max |u_railmodal − u_OpenSees| = {difference:.3e} m "
            f"({difference / scale:.2e} of max |u| = {scale:.4g} m); "
            f"speed-up {t_ops / t_wilson:.1f}×"
        )
    # identification of a 10 s, 13-channel free decay at 1 kHz (the drop-test workload)
    rng = np.random.default_rng(1)
    t = np.arange(N_STEPS) * DT
    decay = np.zeros((13, t.size))
    for fd, zeta in [
        (0.9, 0.25),
        (1.2, 0.1),
        (1.4, 0.2),
        (7.0, 0.08),
        (9.0, 0.1),
        (11.0, 0.05),
        (13.0, 0.06),
    ]:
        wd = 2 * np.pi * fd
        pole = complex(-zeta * wd / np.sqrt(1 - zeta**2), wd)
        decay += np.real(
            np.outer(rng.standard_normal(13) * np.exp(1j * rng.uniform(0, 6)), np.exp(pole * t))
        )
    t_era, era = best_time(lambda: era_free_decay(decay, 1 / DT, fmax_hz=20.0), args.repeat)
    t_fft, _ = best_time(lambda: fft_peak_frequencies(decay, 1 / DT, fmax_hz=20.0), args.repeat)
    width = max(len(r[0]) for r in rows) + 2
    print(f"{'integrator':<{width}}{'time [s]':>10}  {'max |u − u_exact| / max |u|':>28}")
    for name, seconds, error in rows:
        print(f"{name:<{width}}{seconds:>10.4f}  {error:>28.3e}")
    print(opensees_note)
    print(
        f"identification, 13 channels × 10 s at 1 kHz: ERA {t_era:.4f} s "
        f"({len(era.modes)} modes), FFT peaks {t_fft:.4f} s"
    )
    total = 4 * (t_wilson + t_era + t_fft)
    print(
        f"four drop conditions (Wilson-θ + ERA + FFT each, without the vehicle model "
        f"and MEM): {total:.3f} s"
    )
    sys.stdout.flush()


if __name__ == "__main__":
    main()
