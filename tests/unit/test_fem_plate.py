"""NAFEMS FV52 thick square plate (10 × 10 × 1 m, E = 200 GPa, ν = 0.3, ρ = 8000 kg/m³).

Truth: the published NAFEMS reference frequencies, the converged values of the "hard"
simply supported form, and OptiStruct's published frequency/reference ratios for the
NAFEMS 4 × 4 × 1 mesh of 20-node hexahedra (REFERENCES.md §8).
"""

from __future__ import annotations

import numpy as np
import pytest

from railmodal.fem.assembly import Material, assemble
from railmodal.fem.mesh import box_mesh
from railmodal.fem.solve import solve_modes

STEEL = Material(200e9, 0.3, 8000.0)
NAFEMS = np.array([45.897, 109.44, 109.44, 167.89, 193.59, 206.19, 206.19])


def _line_support(points):
    on_edge = np.isclose(points[:, 2], 0) & (
        np.isclose(points[:, 0], 0) | np.isclose(points[:, 0], 10)
        | np.isclose(points[:, 1], 0) | np.isclose(points[:, 1], 10))
    return 3 * np.nonzero(on_edge)[0] + 2


def _hard_support(points):
    fx = np.nonzero(np.isclose(points[:, 0], 0) | np.isclose(points[:, 0], 10))[0]
    fy = np.nonzero(np.isclose(points[:, 1], 0) | np.isclose(points[:, 1], 10))[0]
    return np.unique(np.concatenate([3 * fx + 1, 3 * fx + 2, 3 * fy, 3 * fy + 2]))


def test_fv52_hexa20_4x4x1_regression_matches_published_ratios():
    mesh = box_mesh((10, 10, 1), (4, 4, 1), "hexahedron20")
    sm = assemble(mesh, STEEL)
    sol = solve_modes(sm.stiffness, sm.mass, 7, fixed=_line_support(mesh.points),
                      n_rigid_expected=3)
    assert sol.rigid_body_frequencies_hz.size == 3  # in-plane rigid motions remain free
    ratios = sol.frequencies_hz / NAFEMS
    published = [0.976, 1.010, 1.010, 1.007, 1.002, 1.002, 1.002]
    np.testing.assert_allclose(ratios, published, atol=0.0015)


def test_fv52_hard_form_converges_from_above_to_the_published_limit():
    limits = np.array([45.97, 109.87, 168.85])
    errors = []
    for n in (4, 8, 12):
        mesh = box_mesh((10, 10, 1), (n, n, max(1, n // 4)), "hexahedron20")
        sm = assemble(mesh, STEEL)
        f = solve_modes(sm.stiffness, sm.mass, 8, fixed=_hard_support(mesh.points)).frequencies_hz
        # bending modes: 1, 2 (double) and the third distinct bending mode; the hard form
        # also has an in-plane pair near 155 Hz, skipped here
        bending = np.array([f[0], f[1], f[np.argmin(np.abs(f - 168.9))]])
        errors.append(bending / limits - 1)
    errors = np.array(errors)
    assert (np.diff(errors, axis=0) < 0).all()  # monotone convergence from above
    np.testing.assert_allclose(errors[-1], 0, atol=1.0e-3)
    # and the limits sit +0.2 / +0.4 / +0.6 % above the NAFEMS line-support values
    np.testing.assert_allclose(limits / NAFEMS[[0, 1, 3]] - 1, [0.002, 0.004, 0.006], atol=6e-4)


@pytest.mark.parametrize("cell_type", ["hexahedron20"])
def test_rigid_body_modes_of_free_block_are_six_zeros(cell_type):
    mesh = box_mesh((1.0, 0.5, 0.3), (3, 2, 1), cell_type)
    sm = assemble(mesh, STEEL)
    sol = solve_modes(sm.stiffness, sm.mass, 3, n_rigid_expected=6)
    assert sol.rigid_body_frequencies_hz.size == 6
    assert np.all(sol.rigid_body_frequencies_hz < 1e-2)
    assert sol.frequencies_hz[0] > 100


def test_all_modes_in_a_band():
    mesh = box_mesh((10, 10, 1), (8, 8, 2), "hexahedron20")
    sm = assemble(mesh, STEEL)
    fixed = _hard_support(mesh.points)
    lowest = solve_modes(sm.stiffness, sm.mass, 8, fixed=fixed).frequencies_hz
    band = solve_modes(sm.stiffness, sm.mass, 2, fixed=fixed, band_hz=(100.0, 160.0))
    expected = lowest[(lowest >= 100) & (lowest <= 160)]
    assert expected.size == 4  # the 110 Hz bending pair and the 155 Hz in-plane pair
    np.testing.assert_allclose(band.frequencies_hz, expected, rtol=1e-8)
