"""Boundary conditions with known answers: a stiff block on distributed springs carrying a
lumped mass with rotary inertia (closed-form bounce and yaw frequencies), mesh independence
of the distributed springs, and the kinematic (RBE3) coupling."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.fem.assembly import Material, assemble
from railmodal.fem.boundary import (
    MeshRegion,
    coupling_matrix,
    mass_matrix,
    select_faces,
    spring_matrix,
)
from railmodal.fem.describe import rigid_body_vectors
from railmodal.fem.mesh import box_mesh
from railmodal.fem.solve import solve_modes

A, H = 0.4, 0.2  # block plan size and height (m)
RIGID = Material(2e14, 0.3, 1000.0)  # stiff enough that the block moves as a rigid body
K = (2.0e5, 3.0e5, 1.0e6)  # total spring stiffness of the bottom face (N/m)
M_LUMP, I_LUMP = 100.0, (4.0, 6.0, 5.0)
BOTTOM = MeshRegion(box=((-1, -1, -1e-9), (1, 1, 1e-9)))
TOP = MeshRegion(box=((-1, -1, H - 1e-9), (1, 1, H + 1e-9)))


def _system(divisions):
    mesh = box_mesh((A, A, H), divisions, "hexahedron20", origin_m=(-A / 2, -A / 2, 0))
    sm = assemble(mesh, RIGID)
    ks = spring_matrix(mesh, select_faces(mesh, BOTTOM), K)
    mm = mass_matrix(mesh, select_faces(mesh, TOP), M_LUMP, I_LUMP, (0.0, 0.0, H + 0.3))
    return mesh, sm, ks, mm


@pytest.mark.parametrize("divisions", [(2, 2, 1), (3, 5, 2)])
def test_block_on_springs_bounce_and_yaw(divisions):
    mesh, sm, ks, mm = _system(divisions)
    sol = solve_modes(sm.stiffness + ks, sm.mass + mm, 6, rigid_tol_hz=0.0)
    m_block = RIGID.density_kg_m3 * A * A * H
    f_bounce = np.sqrt(K[2] / (m_block + M_LUMP)) / (2 * np.pi)
    # yaw: Winkler springs resist rotation with (kx + ky) · A²/12; inertia of block + lump
    k_yaw = (K[0] + K[1]) * A**2 / 12
    j_yaw = m_block * (A**2 + A**2) / 12 + I_LUMP[2]
    f_yaw = np.sqrt(k_yaw / j_yaw) / (2 * np.pi)
    rb = rigid_body_vectors(mesh.points, np.array([0.0, 0.0, 0.0]))
    part = (rb.T @ (sm.mass @ sol.vectors)) ** 2
    bounce = int(np.argmax(part[2]))
    yaw = int(np.argmax(part[5]))
    np.testing.assert_allclose(sol.frequencies_hz[bounce], f_bounce, rtol=1e-4)
    np.testing.assert_allclose(sol.frequencies_hz[yaw], f_yaw, rtol=1e-4)


def test_distributed_springs_do_not_depend_on_the_mesh():
    freqs = []
    for div in [(2, 2, 1), (4, 3, 1), (6, 6, 2)]:
        _mesh, sm, ks, mm = _system(div)
        freqs.append(solve_modes(sm.stiffness + ks, sm.mass + mm, 6,
                                 rigid_tol_hz=0.0).frequencies_hz)
    np.testing.assert_allclose(freqs[0], freqs[1], rtol=1e-5)
    np.testing.assert_allclose(freqs[0], freqs[2], rtol=1e-5)


@settings(max_examples=15, deadline=None)
@given(t=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
       r=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
       p=st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3))
def test_coupling_recovers_any_rigid_motion_of_the_patch(t, r, p):
    mesh = box_mesh((A, A, H), (3, 2, 1), "hexahedron20", origin_m=(-A / 2, -A / 2, 0))
    dofs, tm = coupling_matrix(mesh, select_faces(mesh, TOP), p)
    motion = rigid_body_vectors(mesh.points, np.asarray(p)) @ np.array([*t, *r])
    np.testing.assert_allclose(tm @ motion[dofs], [*t, *r], atol=1e-10)


def test_coupled_mass_adds_mass_and_inertia_but_no_stiffness():
    mesh = box_mesh((A, A, H), (2, 2, 1), "hexahedron20", origin_m=(-A / 2, -A / 2, 0))
    pos = np.array([0.1, -0.05, 0.5])
    mm = mass_matrix(mesh, select_faces(mesh, TOP), M_LUMP, I_LUMP, pos)
    rb = rigid_body_vectors(mesh.points, pos)
    m6 = rb.T @ (mm @ rb)
    np.testing.assert_allclose(m6, np.diag([M_LUMP] * 3 + list(I_LUMP)), atol=1e-9)
    # a pure stretching of the patch (no rigid part) carries no kinetic energy of the mass
    stretch = np.zeros(mesh.n_dof)
    stretch[0::3] = mesh.points[:, 0]
    stretch[1::3] = -mesh.points[:, 1]
    assert abs(stretch @ (mm @ stretch)) < 1e-9 * M_LUMP


def test_spring_total_stiffness_equals_input_for_rigid_translation():
    mesh = box_mesh((A, A, H), (3, 3, 1), "hexahedron20", origin_m=(-A / 2, -A / 2, 0))
    ks = spring_matrix(mesh, select_faces(mesh, BOTTOM), K)
    rb = rigid_body_vectors(mesh.points, np.zeros(3))[:, :3]
    np.testing.assert_allclose(rb.T @ (ks @ rb), np.diag(K), rtol=1e-12, atol=1e-6)
