"""The native assembly against scikit-fem's (independent implementation), and the
element library's shape functions and quadrature against exact integrals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.fem.assembly import Material, assemble
from railmodal.fem.elements import gauss_hex, gauss_tet, gauss_tri, reference_element
from railmodal.fem.mesh import box_mesh

STEEL = Material(2.06e11, 0.3, 7850.0)


@pytest.mark.parametrize("kind", ["tetra", "tetra10", "hexahedron", "hexahedron20",
                                  "triangle6", "quad8"])
@settings(max_examples=10, deadline=None)
@given(data=st.data())
def test_shape_functions_partition_unity_and_interpolate_nodes(kind, data):
    ref = reference_element(kind)
    dim = ref.nodes.shape[1]
    x = np.array(data.draw(st.lists(st.floats(0, 0.3), min_size=dim, max_size=dim)))[None]
    np.testing.assert_allclose(ref.values(ref.nodes), np.eye(ref.n_nodes), atol=1e-12)
    np.testing.assert_allclose(ref.values(x).sum(), 1.0, atol=1e-12)
    np.testing.assert_allclose(ref.gradients(x).sum(axis=1), 0.0, atol=1e-11)
    # linear fields are reproduced exactly (isoparametric completeness)
    np.testing.assert_allclose(ref.values(x) @ ref.nodes, x, atol=1e-12)


@pytest.mark.parametrize("degree", [2, 4, 5])
def test_tet_quadrature_exact(degree):
    pts, w = gauss_tet(degree)
    for a, b, c in [(degree, 0, 0), (0, degree - 1, 1), (1, 1, degree - 2)]:
        exact = math.factorial(a) * math.factorial(b) * math.factorial(c) / math.factorial(
            a + b + c + 3)
        np.testing.assert_allclose(np.sum(w * pts[:, 0]**a * pts[:, 1]**b * pts[:, 2]**c),
                                   exact, rtol=1e-12)


def test_tri_and_hex_quadrature_exact():
    pts, w = gauss_tri(5)
    np.testing.assert_allclose(np.sum(w * pts[:, 0]**3 * pts[:, 1]**2),
                               math.factorial(3) * math.factorial(2) / math.factorial(7))
    pts, w = gauss_hex(3)
    np.testing.assert_allclose(np.sum(w * pts[:, 0]**4 * pts[:, 2]**2), 8 * (1 / 5) * (1 / 3))


def _gmsh_tet_mesh(order):
    gmsh = pytest.importorskip("gmsh")
    from railmodal.fem.mesh import generate_mesh, mesh_from_gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        occ = gmsh.model.occ
        box = occ.addBox(0, 0, 0, 0.3, 0.1, 0.08)
        hole = occ.addCylinder(0.15, 0.05, -0.1, 0, 0, 0.3, 0.025)
        occ.cut([(3, box)], [(3, hole)])
        occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.03)
        generate_mesh(order=order)
        return mesh_from_gmsh()
    finally:
        gmsh.finalize()


@pytest.mark.parametrize("order", [1, 2])
def test_native_assembly_equals_scikit_fem(order):
    pytest.importorskip("skfem")
    mesh = _gmsh_tet_mesh(order)
    a = assemble(mesh, STEEL, backend="native", chunk=97)  # several chunks
    b = assemble(mesh, STEEL, backend="skfem")
    scale = abs(a.stiffness).max()
    assert abs(a.stiffness - b.stiffness).max() < 1e-11 * scale
    # masses agree exactly where both integrate exactly (straight-sided elements: tet4);
    # on curved tet10 both quadratures are approximate, so compare the total mass only
    if order == 1:
        assert abs(a.mass - b.mass).max() < 1e-12 * abs(a.mass).max()
    np.testing.assert_allclose(a.mass.sum(), b.mass.sum(), rtol=1e-6)


def test_mass_matrix_sums_to_body_mass_and_stiffness_annihilates_rigid_motion():
    mesh = box_mesh((1.0, 0.3, 0.2), (4, 2, 1), "hexahedron20")
    sm = assemble(mesh, STEEL)
    np.testing.assert_allclose(sm.mass.sum() / 3, 7850 * 0.06, rtol=1e-12)
    from railmodal.fem.describe import rigid_body_vectors

    rb = rigid_body_vectors(mesh.points, np.array([0.3, 0.1, 0.0]))
    assert np.abs(sm.stiffness @ rb).max() < 1e-6 * abs(sm.stiffness).max()
