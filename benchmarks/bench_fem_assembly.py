"""Benchmark: FE assembly of K and M for the bogie frame — railmodal's native kernels,
scikit-fem and SfePy, side by side on the same quadratic-tet mesh.

The built-in frame is meshed once with gmsh (tetra10) and written to disk. Each back end
then runs in its own child process (so peak memory is its own): read the mesh, assemble
the stiffness and consistent mass of linear elasticity, and solve 26 eigenpairs with the
same railmodal eigensolver. Printed side by side: DOF, assembly wall time, peak resident
memory, and the first elastic frequencies, whose agreement shows that the three assemble
the same problem.

SfePy builds its P2 field on the mesh's corner nodes, so its elements are straight-sided
while the gmsh tetra10 mesh is curved on the tube walls. The ``native-straight`` row
assembles the same mesh with its mid-side nodes moved to the edge midpoints: it must agree
with SfePy, and the difference to ``native`` is the effect of the curved geometry.

Usage::

    python benchmarks/bench_fem_assembly.py [--size 0.11 0.055] [--backends native sfepy ...]

SfePy is an optional benchmark dependency (``pip install sfepy``); rows are skipped
without it.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_MESH = r"""
import sys
from railmodal.fem.geometry import FrameParameters
from railmodal.fem.mesh import frame_mesh
mesh = frame_mesh(FrameParameters(mesh_size_m=float(sys.argv[2]),
                                  joint_mesh_size_m=float(sys.argv[3])), write_to=sys.argv[1])
print(mesh.n_dof)
"""

_CHILD = r"""
import json, resource, sys, time
import numpy as np
from railmodal.fem.mesh import read_mesh
from railmodal.fem.solve import solve_modes
E, NU, RHO = 2.06e11, 0.3, 7850.0
mesh = read_mesh(sys.argv[1])
backend = sys.argv[2]
if backend == "native-straight":
    # mid-side nodes moved to the edge midpoints (VTK tetra10 edge order): the same
    # straight-sided geometry as SfePy's P2 field on the corner nodes
    from dataclasses import replace
    points = mesh.points.copy()
    edges = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]
    for k, (a, b) in enumerate(edges):
        points[mesh.cells[:, 4 + k]] = 0.5 * (points[mesh.cells[:, a]] + points[mesh.cells[:, b]])
    mesh = replace(mesh, points=points)
    backend = "native"
start = time.perf_counter()
if backend in ("native", "skfem"):
    from railmodal.fem.assembly import Material, assemble
    system = assemble(mesh, Material(E, NU, RHO), backend=backend)
    stiffness, mass = system.stiffness, system.mass
else:
    from sfepy.discrete import Equation, FieldVariable, Integral, Material, Problem
    from sfepy.discrete import Equations
    from sfepy.discrete.fem import FEDomain, Field, Mesh
    from sfepy.mechanics.matcoefs import stiffness_from_youngpoisson
    from sfepy.terms import Term
    from sfepy.base.base import output
    output.set_output(quiet=True)
    corners = mesh.cells[:, :4]
    used, conn = np.unique(corners, return_inverse=True)
    conn = conn.reshape(corners.shape).astype(np.int32)
    coors = mesh.points[used]
    sf_mesh = Mesh.from_data("frame", coors, np.zeros(len(coors), dtype=np.int32), [conn],
                             [np.zeros(len(conn), dtype=np.int32)], ["3_4"])
    omega = FEDomain("domain", sf_mesh).create_region("Omega", "all")
    field = Field.from_args("u", np.float64, "vector", omega, approx_order=2)
    u = FieldVariable("u", "unknown", field)
    v = FieldVariable("v", "test", field, primary_var_name="u")
    material = Material("m", D=stiffness_from_youngpoisson(3, E, NU), rho=RHO)
    integral = Integral("i", order=4)
    eq_k = Equation("K", Term.new("dw_lin_elastic(m.D, v, u)", integral, omega, m=material,
                                  v=v, u=u))
    eq_m = Equation("M", Term.new("dw_dot(m.rho, v, u)", integral, omega, m=material,
                                  v=v, u=u))
    problem = Problem("modal", equations=Equations([eq_k, eq_m]))
    problem.time_update()
    problem.update_materials()
    stiffness = eq_k.evaluate(mode="weak", dw_mode="matrix", asm_obj=problem.mtx_a)
    mass = stiffness.copy()
    mass.data[:] = 0.0
    mass = eq_m.evaluate(mode="weak", dw_mode="matrix", asm_obj=mass)
assembly = time.perf_counter() - start
peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
solution = solve_modes(stiffness.tocsc(), mass.tocsc(), 20, n_rigid_expected=6)
print(json.dumps({"n_dof": int(stiffness.shape[0]), "assembly_s": assembly,
                  "assembly_peak_gb": peak_kb / 1e6,
                  "frequencies_hz": solution.frequencies_hz[:6].tolist()}))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--size",
        nargs=2,
        type=float,
        default=(0.11, 0.055),
        metavar=("MESH_M", "JOINT_M"),
        help="element sizes (m)",
    )
    parser.add_argument(
        "--backends", nargs="+", default=["native", "skfem", "native-straight", "sfepy"]
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        msh = Path(folder) / "frame.msh"
        made = subprocess.run(
            [sys.executable, "-c", _MESH, str(msh), *map(str, args.size)],
            capture_output=True,
            text=True,
            check=True,
        )
        print(
            f"frame mesh: {made.stdout.strip().splitlines()[-1]} DOF (tetra10), "
            f"sizes {args.size[0]} / {args.size[1]} m"
        )
        print(
            f"{'back end':16s} {'DOF':>8s} {'assembly s':>11s} {'peak GB':>8s}  "
            "first elastic frequencies (Hz)"
        )
        for backend in args.backends:
            if backend == "sfepy" and importlib.util.find_spec("sfepy") is None:
                print(f"{backend:16s} skipped (pip install sfepy)")
                continue
            start = time.perf_counter()
            run = subprocess.run(
                [sys.executable, "-c", _CHILD, str(msh), backend], capture_output=True, text=True
            )
            if run.returncode != 0:
                print(f"{backend:16s} failed: {run.stderr.strip().splitlines()[-1]}")
                continue
            out = json.loads(run.stdout.strip().splitlines()[-1])
            freqs = ", ".join(f"{f:.3f}" for f in out["frequencies_hz"])
            print(
                f"{backend:16s} {out['n_dof']:8d} {out['assembly_s']:11.2f} "
                f"{out['assembly_peak_gb']:8.2f}  {freqs}   "
                f"(child {time.perf_counter() - start:.0f} s)"
            )


if __name__ == "__main__":
    main()
