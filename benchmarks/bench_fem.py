"""Benchmark: railmodal vs CalculiX on the same quadratic-tet meshes of the bogie frame.

For each size the built-in frame is meshed once (gmsh, tetra10), written as a gmsh
``.msh`` for railmodal and as a CalculiX deck, then both tools run in their own child
process from the file on disk to 26 eigenpairs (6 rigid-body + 20 elastic, free state):

* railmodal: read mesh + assemble (native kernels) + factorize + shift-invert Lanczos;
* CalculiX (``ccx``): its whole ``*FREQUENCY`` run.

Printed side by side: DOF, wall time (s) and peak resident memory (GB) of each, the
speed-up and memory ratio, and the largest relative frequency difference over the 20
elastic modes. Both get the same number of threads (``--threads``, default 2).

Usage::

    python benchmarks/bench_fem.py                  # ~70k and ~200k DOF
    python benchmarks/bench_fem.py --sizes 70k 200k 600k
    python benchmarks/bench_fem.py --assembly       # also time scikit-fem vs native assembly
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# frame element sizes (m) that give about these DOF counts with tetra10
SIZES = {"70k": (0.11, 0.055), "200k": (0.05, 0.033), "600k": (0.026, 0.02)}

_MESH = r"""
import sys
from railmodal.fem.geometry import FrameParameters
from railmodal.fem.mesh import frame_mesh
p = FrameParameters(mesh_size_m=float(sys.argv[2]), joint_mesh_size_m=float(sys.argv[3]))
m = frame_mesh(p,
               write_to=sys.argv[1])
print(m.n_dof)
"""

_CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
from railmodal.fem.mesh import read_mesh
from railmodal.fem.assembly import Material, assemble
from railmodal.fem.solve import solve_modes
mesh = read_mesh(sys.argv[1])
t1 = time.perf_counter()
sm = assemble(mesh, Material(2.06e11, 0.3, 7850.0), backend=sys.argv[3])
t2 = time.perf_counter()
sol = solve_modes(sm.stiffness, sm.mass, 20, n_rigid_expected=6, threads=int(sys.argv[2]))
t3 = time.perf_counter()
print(json.dumps({"freqs": sol.frequencies_hz.tolist(), "read": t1 - t0,
                  "assemble": t2 - t1, "factorize": sol.timings_s["factorize"],
                  "eigensolve": sol.timings_s["eigensolve"],
                  "factorization": sol.factorization, "n_dof": mesh.n_dof,
                  "maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def _run_railmodal(msh: Path, threads: int, backend: str = "native") -> dict:
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, str(msh), str(threads), backend],
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-2000:])
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["wall"] = wall
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", default=["70k", "200k"], choices=list(SIZES))
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument(
        "--assembly", action="store_true", help="also measure the scikit-fem assembly back end"
    )
    parser.add_argument("--no-ccx", action="store_true", help="skip CalculiX")
    args = parser.parse_args()

    from railmodal.fem.assembly import Material
    from railmodal.fem.mesh import read_mesh
    from railmodal.peers.calculix import ccx_executable, run_frequency

    load = os.getloadavg()[0]
    print(
        f"machine: {os.cpu_count()} cores, load average {load:.1f} at start "
        f"(other jobs share the cores: timings are upper bounds)"
    )
    rows = []
    for size in args.sizes:
        h, hj = SIZES[size]
        with tempfile.TemporaryDirectory(prefix="bench_fem_") as tmp:
            msh = Path(tmp) / "frame.msh"
            t0 = time.perf_counter()
            # meshing in a child: gmsh aborts the process if curving fails
            proc = subprocess.run(
                [sys.executable, "-c", _MESH, str(msh), str(h), str(hj)],
                capture_output=True,
                text=True,
            )
            t_mesh = time.perf_counter() - t0
            if proc.returncode != 0:
                print(f"\n{size}: gmsh failed to mesh the frame ({proc.stderr.strip()[-200:]})")
                continue
            mesh = read_mesh(msh)
            ours = _run_railmodal(msh, args.threads)
            row = {"size": size, "n_dof": mesh.n_dof, "mesh_s": t_mesh, "ours": ours}
            if args.assembly:
                row["skfem"] = _run_railmodal(msh, args.threads, backend="skfem")
            if not args.no_ccx and ccx_executable():
                ccx = run_frequency(
                    mesh,
                    Material(2.06e11, 0.3, 7850.0),
                    26,
                    Path(tmp) / "ccx",
                    threads=args.threads,
                )
                row["ccx"] = ccx
            rows.append(row)
            _print_row(row)
    print()
    print(
        f"{'DOF':>8} | {'railmodal s':>11} {'GB':>5} | {'CalculiX s':>10} {'GB':>5} | "
        f"{'speed-up':>8} {'mem ratio':>9} | {'max |Δf|/f':>10}"
    )
    for row in rows:
        o = row["ours"]
        c = row.get("ccx")
        ours_gb = o["maxrss_kb"] / 1e6
        if c is None:
            print(f"{row['n_dof']:>8} | {o['wall']:>11.1f} {ours_gb:>5.2f} | {'-':>10} {'-':>5} |")
            continue
        ccx_gb = c.peak_memory_bytes / 1e9
        diff = np.max(np.abs(np.array(o["freqs"]) / c.frequencies_hz[6:26] - 1))
        print(
            f"{row['n_dof']:>8} | {o['wall']:>11.1f} {ours_gb:>5.2f} | {c.wall_time_s:>10.1f} "
            f"{ccx_gb:>5.2f} | {c.wall_time_s / o['wall']:>7.2f}x {ours_gb / ccx_gb:>9.2f} | "
            f"{diff:>10.2e}"
        )


def _print_row(row: dict) -> None:
    o = row["ours"]
    print(
        f"\n{row['size']}: {row['n_dof']} DOF (gmsh meshing {row['mesh_s']:.1f} s, not timed "
        f"for either tool)"
    )
    print(
        f"  railmodal: {o['wall']:.1f} s wall (read {o['read']:.1f}, assemble "
        f"{o['assemble']:.1f}, factorize {o['factorize']:.1f} [{o['factorization']}], "
        f"eigensolve {o['eigensolve']:.1f}), peak {o['maxrss_kb'] / 1e6:.2f} GB"
    )
    if "skfem" in row:
        s = row["skfem"]
        print(
            f"  railmodal with scikit-fem assembly: assemble {s['assemble']:.1f} s, "
            f"{s['wall']:.1f} s wall, peak {s['maxrss_kb'] / 1e6:.2f} GB"
        )
    if "ccx" in row:
        c = row["ccx"]
        print(f"  CalculiX:  {c.wall_time_s:.1f} s wall, peak {c.peak_memory_bytes / 1e9:.2f} GB")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
