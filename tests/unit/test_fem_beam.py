"""Free-free beams: Euler–Bernoulli (analytic βL) and Timoshenko (converged 1-D solution).

A slender rectangular steel bar of 20-node hexahedra; frequencies of its bending modes are
compared with f = (βL)² / (2π L²) · sqrt(EI / ρA). A stubby bar is compared with the
Timoshenko beam (shear coefficient κ = 10(1+ν)/(12+11ν), rotary inertia), solved by an
independent 1-D finite-element model refined until converged.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from railmodal.fem.assembly import Material, assemble
from railmodal.fem.mesh import box_mesh
from railmodal.fem.solve import solve_modes

STEEL = Material(210e9, 0.3, 7850.0)
BETA_L = np.array([4.730041, 7.853205, 10.995608, 14.137165])


def _bending_frequencies(length, side, nx, ny, n_modes):
    """Vertical (z) bending frequencies of a bar of height ``side`` and width 1.5 ``side``
    (the width separates the lateral bending modes from the vertical ones)."""
    mesh = box_mesh((length, 1.5 * side, side), (nx, ny, ny), "hexahedron20")
    sm = assemble(mesh, STEEL)
    sol = solve_modes(sm.stiffness, sm.mass, n_modes, n_rigid_expected=6)
    v = sol.vectors.reshape(mesh.n_nodes, 3, -1)
    # keep the modes bending in z (dominant uz), one per bending order
    uz_share = (v[:, 2] ** 2).sum(axis=0) / (v**2).sum(axis=(0, 1))
    return sol.frequencies_hz[uz_share > 0.8]


def test_free_free_euler_bernoulli_beam():
    length, side = 2.0, 0.04
    f = _bending_frequencies(length, side, 40, 1, 12)[:4]
    area, inertia = side**2, side**4 / 12
    ref = BETA_L**2 / (2 * np.pi * length**2) * np.sqrt(
        STEEL.youngs_modulus_pa * inertia / (STEEL.density_kg_m3 * area))
    # slenderness 50: shear and rotary inertia lower the 3-D values by < 1 %
    rel = f / ref - 1
    assert np.all(rel < 0.003)
    assert np.all(rel > -0.012)
    np.testing.assert_allclose(f[0], ref[0], rtol=2e-3)


def _timoshenko_free_free(length, side, n_el=400, n_modes=4):
    e, nu, rho = STEEL.youngs_modulus_pa, STEEL.poisson_ratio, STEEL.density_kg_m3
    g = e / (2 * (1 + nu))
    area, inertia = side**2, side**4 / 12
    kappa = 10 * (1 + nu) / (12 + 11 * nu)
    h = length / n_el
    # exact (interdependent interpolation) Timoshenko element, DOFs (w, θ) per node
    phi = 12 * e * inertia / (kappa * g * area * h**2)
    kk = e * inertia / ((1 + phi) * h**3) * np.array([
        [12, 6 * h, -12, 6 * h], [6 * h, (4 + phi) * h**2, -6 * h, (2 - phi) * h**2],
        [-12, -6 * h, 12, -6 * h], [6 * h, (2 - phi) * h**2, -6 * h, (4 + phi) * h**2]])
    # consistent mass: translation + rotary inertia with linear shape functions converge
    # with refinement (n_el = 400 → converged to < 1e-5 for the first modes)
    mt = rho * area * h / 420 * np.array([
        [156, 22 * h, 54, -13 * h], [22 * h, 4 * h**2, 13 * h, -3 * h**2],
        [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h**2, -22 * h, 4 * h**2]])
    mr = rho * inertia / (30 * h) * np.array([
        [36, 3 * h, -36, 3 * h], [3 * h, 4 * h**2, -3 * h, -h**2],
        [-36, -3 * h, 36, -3 * h], [3 * h, -h**2, -3 * h, 4 * h**2]])
    n = 2 * (n_el + 1)
    big_k, big_m = np.zeros((n, n)), np.zeros((n, n))
    for i in range(n_el):
        s = slice(2 * i, 2 * i + 4)
        big_k[s, s] += kk
        big_m[s, s] += mt + mr
    w = sla.eigh(big_k, big_m, eigvals_only=True, subset_by_index=[0, n_modes + 1])
    return np.sqrt(np.abs(w[2:])) / (2 * np.pi)


def test_timoshenko_reference_converges_and_tends_to_euler_bernoulli():
    coarse = _timoshenko_free_free(1.0, 0.02, n_el=200)
    fine = _timoshenko_free_free(1.0, 0.02, n_el=400)
    np.testing.assert_allclose(coarse, fine, rtol=2e-5)
    area, inertia = 0.02**2, 0.02**4 / 12
    eb = BETA_L**2 / (2 * np.pi) * np.sqrt(STEEL.youngs_modulus_pa * inertia /
                                           (STEEL.density_kg_m3 * area))
    # L/h = 50: the theories differ by the shear/rotary-inertia correction, < 0.6 %
    assert np.all(fine[:2] < eb[:2])
    np.testing.assert_allclose(fine[:2], eb[:2], rtol=6e-3)


def test_free_free_timoshenko_beam_stubby():
    length, side = 0.6, 0.06  # L/h = 10: shear and rotary inertia matter (3-10 %)
    f3d = _bending_frequencies(length, side, 20, 2, 10)[:3]
    tim = _timoshenko_free_free(length, side, n_modes=3)
    area, inertia = side**2, side**4 / 12
    eb = BETA_L[:3] ** 2 / (2 * np.pi * length**2) * np.sqrt(
        STEEL.youngs_modulus_pa * inertia / (STEEL.density_kg_m3 * area))
    assert np.all(tim < 0.97 * eb)  # the test distinguishes the two theories
    np.testing.assert_allclose(f3d[:2], tim[:2], rtol=0.01)
    # 3-D elasticity departs from beam theory with the mode order, but stays far closer to
    # Timoshenko than to Euler–Bernoulli
    assert np.all(np.abs(f3d / tim - 1) < 0.3 * np.abs(f3d / eb - 1))
