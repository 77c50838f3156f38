"""Peer-tool check: railmodal vs CalculiX (Debian ``calculix-ccx``) on the same curved
quadratic-tetrahedron mesh of a thin-walled perforated box beam, free-free, first 20
elastic modes within 0.1 %."""

from __future__ import annotations

import numpy as np
import pytest

from railmodal.fem.assembly import Material, assemble
from railmodal.fem.solve import solve_modes
from railmodal.peers.calculix import ccx_executable, read_frequencies, run_frequency

pytestmark = pytest.mark.skipif(ccx_executable() is None, reason="ccx not installed")
STEEL = Material(2.06e11, 0.3, 7850.0)


def _tube_mesh():
    gmsh = pytest.importorskip("gmsh")
    from railmodal.fem.mesh import generate_mesh, mesh_from_gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        occ = gmsh.model.occ
        outer = occ.addBox(0, 0, 0, 0.8, 0.16, 0.12)
        inner = occ.addBox(-0.1, 0.012, 0.012, 1.0, 0.136, 0.096)
        hole = occ.addCylinder(0.4, 0.08, -0.1, 0, 0, 0.4, 0.04)
        occ.cut([(3, outer)], [(3, inner), (3, hole)])
        occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.045)
        generate_mesh(order=2)
        return mesh_from_gmsh()
    finally:
        gmsh.finalize()


def test_free_modes_agree_with_calculix_within_0p1_percent(tmp_path):
    mesh = _tube_mesh()
    assert mesh.n_dof < 20000  # keep CI time low
    sm = assemble(mesh, STEEL)
    ours = solve_modes(sm.stiffness, sm.mass, 20, n_rigid_expected=6)
    assert ours.rigid_body_frequencies_hz.size == 6
    ccx = run_frequency(mesh, STEEL, 26, tmp_path)
    theirs = ccx.frequencies_hz
    assert theirs.size == 26
    assert np.all(theirs[:6] < 1.0)  # CalculiX's six rigid-body modes
    rel = ours.frequencies_hz / theirs[6:26] - 1
    assert np.max(np.abs(rel)) < 1e-3, rel


def test_dat_parser_reads_the_eigenvalue_table(tmp_path):
    text = """
                        S T E P       1


     E I G E N V A L U E   O U T P U T

 MODE NO    EIGENVALUE                       FREQUENCY
                                     REAL PART            IMAGINARY PART
                           (RAD/TIME)      (CYCLES/TIME     (RAD/TIME)

      1   0.1000000E+05   0.1000000E+03   0.1591549E+02   0.0000000E+00
      2   0.4000000E+05   0.2000000E+03   0.3183099E+02   0.0000000E+00

     P A R T I C I P A T I O N   F A C T O R S
"""
    (tmp_path / "a.dat").write_text(text)
    np.testing.assert_allclose(read_frequencies(tmp_path / "a.dat"), [15.91549, 31.83099])
