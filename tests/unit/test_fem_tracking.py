"""Continuous mode tracking (railmodal.fem.tracking) and the reduced basis
(railmodal.fem.reduction) against closed-form truths."""

from __future__ import annotations

import numpy as np
import pytest

from railmodal.fem.tracking import Stage, track_modes


def _clamped_block():
    from railmodal.fem.assembly import Material, assemble
    from railmodal.fem.mesh import box_mesh

    mesh = box_mesh((1.0, 0.2, 0.2), (5, 1, 1), "hexahedron20")
    sm = assemble(mesh, Material(2.1e11, 0.3, 7850))
    fixed = np.nonzero(np.repeat(mesh.points[:, 0] < 1e-9, 3))[0]
    return mesh, sm, fixed


def test_proportional_path_matches_the_closed_form():
    """ΔK = a K0 then ΔM = b M0 leave the shapes unchanged: every branch ends at
    f0 sqrt((1 + a) / (1 + b)), the spectra are monotone, the Hellmann–Feynman integral
    matches the change and nothing veers."""
    _, sm, fixed = _clamped_block()
    a, b = 0.5, 0.3
    path = track_modes(sm.stiffness, sm.mass,
                       [Stage("stiffer", a * sm.stiffness, None, 4),
                        Stage("heavier", None, b * sm.mass, 4)],
                       n_track=4, n_window=8, fixed=fixed)
    f0 = path.at_stage_end(-1)[:4]
    np.testing.assert_allclose(path.at_stage_end(0)[:4], f0 * np.sqrt(1 + a), rtol=1e-8)
    np.testing.assert_allclose(path.at_stage_end(1)[:4], f0 * np.sqrt((1 + a) / (1 + b)),
                               rtol=1e-8)
    assert path.monotonicity["stiffer"] <= 1e-9 and path.monotonicity["heavier"] <= 1e-9
    # the trapezoid rule on dλ/ds = -λ b/(1+bs) errs by O(h²): well under 0.1 % of f
    assert np.nanmax(path.hf_error_hz[:, :4] / f0) < 1e-3
    assert not path.veerings


def test_two_coupled_oscillators_veer_and_keep_their_eigenvalue_curves():
    """k_A = 1 + 2s crosses k_B = 2 at s = 1/2; a coupling ε = 0.05 turns the crossing
    into a veering with the minimum gap 2ε (λ units): the lower branch stays the lower
    one (its shape changes from A to B) and the pair is reported."""
    eps = 0.05
    k = np.array([[1.0, eps, 0.0], [eps, 2.0, 0.0], [0.0, 0.0, 10.0]]) * (2 * np.pi) ** 2
    dk = np.diag([2.0, 0.0, 0.0]) * (2 * np.pi) ** 2
    path = track_modes(k, np.eye(3), [Stage("stiffen A", dk, None, 40)], n_track=2,
                       n_window=3)
    lam = (path.frequencies_hz[:, :2]) ** 2  # in units of (2π)² rad²/s²
    exact = np.array([np.linalg.eigvalsh(k / (2 * np.pi) ** 2 + s * dk / (2 * np.pi) ** 2)[:2]
                      for s in path.t])
    np.testing.assert_allclose(lam, exact, rtol=1e-9)
    assert np.min(lam[:, 1] - lam[:, 0]) == pytest.approx(2 * eps, rel=0.05)
    (veer,) = [v for v in path.veerings if set(v.branches) == {0, 1}]
    assert abs(veer.s - 0.5) < 0.1
    # the lower branch carries A's shape at the start and B's at the end
    assert abs(path.start_vectors[0, 0]) > 0.99 and abs(path.end_vectors[1, 0]) > 0.99


def test_reduced_basis_reproduces_the_full_solution():
    from scipy.linalg import eigh

    from railmodal.fem.assembly import Material, assemble
    from railmodal.fem.boundary import boundary_faces, mass_matrix, spring_matrix
    from railmodal.fem.mesh import box_mesh
    from railmodal.fem.reduction import project, reduced_basis
    from railmodal.fem.solve import solve_modes

    mesh = box_mesh((1.0, 0.2, 0.1), (6, 2, 1), "hexahedron20")
    sm = assemble(mesh, Material(2.1e11, 0.3, 7850))
    faces = boundary_faces(mesh)
    bottom = faces[np.all(mesh.points[faces][:, :, 2] < 1e-9, axis=1)
                   & np.all(mesh.points[faces][:, :, 0] < 0.2, axis=1)]
    top = faces[np.all(mesh.points[faces][:, :, 2] > 0.1 - 1e-9, axis=1)
                & np.all(mesh.points[faces][:, :, 0] > 0.8, axis=1)]
    ks = spring_matrix(mesh, bottom, [1e7, 1e7, 3e7])
    mm = mass_matrix(mesh, top, 40.0, [1.0, 1.0, 1.0], [0.9, 0.1, 0.3])
    v = reduced_basis(sm.stiffness, sm.mass, mesh.points, [ks, mm], 6)
    lam = eigh(project(v, sm.stiffness + ks), project(v, sm.mass + mm), eigvals_only=True)
    full = solve_modes(sm.stiffness + ks, sm.mass + mm, 8, rigid_tol_hz=0.0).frequencies_hz
    np.testing.assert_allclose(np.sqrt(lam[:8]) / (2 * np.pi), full, rtol=1e-6)
    assert v.shape[1] < sm.stiffness.shape[0] // 4
