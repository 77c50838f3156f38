"""Mesh import: every format meshio reads gives the same model, node orders are converted
per format (gmsh tet10, Nastran hex20), and permuted quadratic elements are repaired."""

from __future__ import annotations

import numpy as np
import pytest

from railmodal.errors import InputError
from railmodal.fem.assembly import Material, assemble
from railmodal.fem.mesh import SolidMesh, box_mesh, check_node_order, read_mesh, write_mesh
from railmodal.fem.solve import solve_modes

STEEL = Material(2.06e11, 0.3, 7850.0)


def _freqs(mesh, n=6):
    sm = assemble(mesh, STEEL)
    return solve_modes(sm.stiffness, sm.mass, n, n_rigid_expected=6).frequencies_hz


@pytest.fixture(scope="module")
def tet10_mesh(tmp_path_factory):
    gmsh = pytest.importorskip("gmsh")
    from railmodal.fem.mesh import generate_mesh, mesh_from_gmsh

    path = tmp_path_factory.mktemp("gmsh") / "bracket.msh"
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        occ = gmsh.model.occ
        outer = occ.addBox(0, 0, 0, 0.5, 0.12, 0.1)
        hole = occ.addCylinder(0.25, 0.06, -0.1, 0, 0, 0.3, 0.03)
        occ.cut([(3, outer)], [(3, hole)])
        occ.synchronize()
        top = [t for _, t in gmsh.model.getEntitiesInBoundingBox(-1, -1, 0.099, 1, 1, 0.101, 2)]
        gmsh.model.addPhysicalGroup(2, top, name="top")
        gmsh.model.addPhysicalGroup(3, [1], name="solid")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.045)
        generate_mesh(order=2)
        mesh = mesh_from_gmsh()
        gmsh.option.setNumber("Mesh.SaveAll", 0)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return mesh, path


@pytest.fixture(scope="module")
def tet10_freqs(tet10_mesh):
    return _freqs(tet10_mesh[0])


def test_gmsh_file_and_api_give_the_same_tet10_mesh(tet10_mesh, tet10_freqs):
    _, path = tet10_mesh
    from_file = read_mesh(path)
    assert from_file.cell_type == "tetra10"
    assert "top" in from_file.surfaces
    np.testing.assert_allclose(_freqs(from_file), tet10_freqs, rtol=1e-8)


@pytest.mark.parametrize("suffix", [".inp", ".vtu", ".msh", ".bdf"])
def test_formats_round_trip_tet10(tet10_mesh, tet10_freqs, tmp_path, suffix):
    mesh, _ = tet10_mesh
    path = tmp_path / f"m{suffix}"
    write_mesh(mesh, path)
    back = read_mesh(path)
    assert back.cell_type == "tetra10"
    np.testing.assert_allclose(_freqs(back), tet10_freqs, rtol=1e-8)


@pytest.mark.parametrize("suffix", [".inp", ".vtu", ".msh", ".bdf", ".vtk"])
def test_formats_round_trip_hex20(tmp_path, suffix):
    mesh = box_mesh((0.6, 0.1, 0.05), (6, 1, 1), "hexahedron20")
    path = tmp_path / f"m{suffix}"
    write_mesh(mesh, path)
    back = read_mesh(path)
    assert back.cell_type == "hexahedron20"
    np.testing.assert_allclose(_freqs(back), _freqs(mesh), rtol=1e-8)


def test_hex8_and_linear_tets_are_read(tmp_path):
    mesh = box_mesh((0.6, 0.1, 0.05), (12, 2, 1), "hexahedron")
    write_mesh(mesh, tmp_path / "h8.inp")
    back = read_mesh(tmp_path / "h8.inp")
    assert back.cell_type == "hexahedron"
    np.testing.assert_allclose(_freqs(back, 3), _freqs(mesh, 3), rtol=1e-8)


def test_gmsh_ordered_tet10_is_detected_and_repaired(tet10_mesh):
    mesh, _ = tet10_mesh
    swapped = mesh.cells[:, [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]]  # gmsh order taken as VTK
    wrong = SolidMesh(points=mesh.points, cell_type="tetra10", cells=swapped)
    repaired = check_node_order(wrong)
    np.testing.assert_array_equal(repaired.cells, mesh.cells)


def test_nonsense_mid_nodes_are_an_input_error(tet10_mesh):
    mesh, _ = tet10_mesh
    rng = np.random.default_rng(0)
    cells = mesh.cells.copy()
    cells[:, 4:] = rng.integers(0, mesh.n_nodes, size=cells[:, 4:].shape)
    with pytest.raises(InputError, match="mid-edge nodes"):
        check_node_order(SolidMesh(points=mesh.points, cell_type="tetra10", cells=cells))


def test_missing_file_and_surface_only_mesh_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_mesh(tmp_path / "none.inp")
    import meshio

    meshio.Mesh(np.eye(3), [("triangle", np.array([[0, 1, 2]]))]).write(tmp_path / "tri.vtu")
    with pytest.raises(InputError, match="no supported volume elements"):
        read_mesh(tmp_path / "tri.vtu")
