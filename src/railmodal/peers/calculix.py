"""Exchange with CalculiX (``ccx``): write a frequency-step deck, run it, read the result.

A peer-tool driver, not part of :mod:`railmodal.fem`: it runs a subprocess in a scratch
folder, which the numerical core never does.

Used to cross-check railmodal against the free peer tool on identical meshes and by the
benchmark. The deck uses the mesh's own element type (``C3D4``, ``C3D10``, ``C3D8``,
``C3D20``; node order as in :mod:`railmodal.fem.elements`, which is CalculiX's) and an
optional list of fixed DOFs.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railmodal.fem.assembly import Material
from railmodal.fem.mesh import SolidMesh

__all__ = ["CalculixRun", "ccx_executable", "read_frequencies", "run_frequency", "write_deck"]

_CCX_TYPES = {"tetra": "C3D4", "tetra10": "C3D10", "hexahedron": "C3D8", "hexahedron20": "C3D20"}


def ccx_executable() -> str | None:
    """Return the path of ``ccx`` (Debian package ``calculix-ccx``), or None.

    Returns
    -------
    str or None
        Path of the executable (``ccx`` or ``ccx_2.20``), None when not on ``PATH``.
    """
    return shutil.which("ccx") or shutil.which("ccx_2.20")


def write_deck(
    mesh: SolidMesh,
    material: Material,
    n_modes: int,
    path: str | os.PathLike[str],
    fixed: np.ndarray | None = None,
    shift_hz: float | None = None,
) -> None:
    """Write a CalculiX input deck with one ``*FREQUENCY`` step for ``n_modes`` modes.

    Coordinates are written with 13 significant digits (CalculiX reads at most 20
    characters per number).

    ``fixed`` are global DOF indices (``3 * node + direction``) held at zero. With
    ``shift_hz`` the eigenvalues are sought near that frequency (CalculiX's lower bound).

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (coordinates in m).
    material : Material
        Isotropic material (Young's modulus in Pa, density in kg/m³).
    n_modes : int
        Number of modes to compute.
    path : str or os.PathLike
        The ``.inp`` file to write.
    fixed : numpy.ndarray, optional
        Global DOF indices ``3 * node + direction`` (direction 0, 1, 2 = x, y, z) held at zero.
    shift_hz : float, optional
        Frequency in Hz near which the eigenvalues are sought (CalculiX's lower bound).
    """
    lines = ["*HEADING", "railmodal cross-check", "*NODE"]
    ids = np.arange(1, mesh.n_nodes + 1)
    lines += [
        f"{i},{x:.12e},{y:.12e},{z:.12e}" for i, (x, y, z) in zip(ids, mesh.points, strict=True)
    ]
    lines.append(f"*ELEMENT, TYPE={_CCX_TYPES[mesh.cell_type]}, ELSET=EALL")
    conn = mesh.cells + 1
    for e, row in enumerate(conn, start=1):
        items = [str(e), *map(str, row)]
        # at most 16 entries per line, continuation lines end with a comma
        text = ",".join(items[:16])
        if len(items) > 16:
            text += ",\n" + ",".join(items[16:])
        lines.append(text)
    if fixed is not None and len(fixed):
        lines.append("*BOUNDARY")
        for dof in np.asarray(fixed, dtype=np.int64):
            node, d = divmod(int(dof), 3)
            lines.append(f"{node + 1},{d + 1},{d + 1}")
    lines += [
        "*MATERIAL, NAME=MAT",
        "*ELASTIC",
        f"{material.youngs_modulus_pa:.12e},{material.poisson_ratio:.12e}",
        "*DENSITY",
        f"{material.density_kg_m3:.12e}",
        "*SOLID SECTION, ELSET=EALL, MATERIAL=MAT",
        "*STEP",
        "*FREQUENCY",
        f"{n_modes}" + (f",{shift_hz:.6g}" if shift_hz is not None else ""),
        "*END STEP",
        "",
    ]
    Path(path).write_text("\n".join(lines), encoding="ascii")


def read_frequencies(dat_path: str | os.PathLike[str]) -> np.ndarray:
    """Return the frequencies (Hz) of the ``E I G E N V A L U E   O U T P U T`` table of a ``.dat``.

    Parameters
    ----------
    dat_path : str or os.PathLike
        The ``.dat`` file CalculiX wrote.

    Returns
    -------
    numpy.ndarray
        The frequencies in Hz, in table order.

    Raises
    ------
    RuntimeError
        The file holds no eigenvalue table.
    """
    text = Path(dat_path).read_text(encoding="latin-1")
    start = text.find("E I G E N V A L U E   O U T P U T")
    if start < 0:
        raise RuntimeError(f"{dat_path}: no eigenvalue output")
    freqs: list[float] = []
    for line in text[start:].splitlines()[1:]:
        parts = line.split()
        if not parts:
            if freqs:
                break
            continue
        if re.fullmatch(r"\d+", parts[0]) and len(parts) >= 4:
            freqs.append(float(parts[3]))
        elif freqs:
            break
    return np.array(freqs)


@dataclass(frozen=True)
class CalculixRun:
    """Result of one CalculiX run.

    Attributes
    ----------
    frequencies_hz : ndarray
        All frequencies CalculiX reported (Hz), including rigid-body ones.
    wall_time_s : float
        Wall time of the whole ``ccx`` run (s).
    peak_memory_bytes : int
        Peak resident memory of the ``ccx`` process (bytes).
    """

    frequencies_hz: np.ndarray
    wall_time_s: float
    peak_memory_bytes: int


_WRAPPER = (
    "import resource, subprocess, sys\n"
    "r = subprocess.run(sys.argv[1:], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)\n"
    "sys.stderr.write(r.stdout.decode(errors='replace')[-2000:])\n"
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
    "sys.exit(r.returncode)\n"
)


def run_frequency(
    mesh: SolidMesh,
    material: Material,
    n_modes: int,
    workdir: str | os.PathLike[str],
    fixed: np.ndarray | None = None,
    threads: int | None = None,
    shift_hz: float | None = None,
) -> CalculixRun:
    """Write the deck, run ``ccx`` in ``workdir`` and read its frequencies.

    Parameters
    ----------
    mesh : SolidMesh
        The mesh (coordinates in m).
    material : Material
        Isotropic material (Young's modulus in Pa, density in kg/m³).
    n_modes : int
        Number of modes to compute.
    workdir : str or os.PathLike
        Folder for the deck and CalculiX's output files.
    fixed : numpy.ndarray, optional
        Global DOF indices held at zero (see :func:`write_deck`).
    threads : int, optional
        ``OMP_NUM_THREADS`` and ``CCX_NPROC_EQUATION_SOLVER`` of the run (default: unset).
    shift_hz : float, optional
        Frequency in Hz near which the eigenvalues are sought.

    Returns
    -------
    CalculixRun
        The frequencies in Hz, wall time in s and peak memory in bytes.

    Raises
    ------
    RuntimeError
        ``ccx`` is missing or failed.
    """
    exe = ccx_executable()
    if exe is None:
        raise RuntimeError("ccx (Debian package calculix-ccx) is not installed")
    work = Path(workdir)
    work.mkdir(parents=True, exist_ok=True)
    write_deck(mesh, material, n_modes, work / "job.inp", fixed=fixed, shift_hz=shift_hz)
    env = dict(os.environ)
    if threads is not None:
        env["OMP_NUM_THREADS"] = str(threads)
        env["CCX_NPROC_EQUATION_SOLVER"] = str(threads)
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", _WRAPPER, exe, "job"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"ccx failed: {proc.stderr.strip()[-500:]}")
    peak_kb = int(proc.stdout.strip().splitlines()[-1])
    return CalculixRun(
        frequencies_hz=read_frequencies(work / "job.dat"),
        wall_time_s=wall,
        peak_memory_bytes=peak_kb * 1024,
    )
