"""Attachments of lumped equipment (railmodal.fem.boundary.attach_equipment) against
independent truths: a body on springs over a rigid clamped block (closed-form six
frequencies), the stiff-spring limit converging to the master–slave RBE2 answer, and the
exact rigid-body mass properties of an RBE2 assembly (analytic box + parallel-axis
terms)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.sparse as sp

from railmodal.errors import InputError
from railmodal.fem.assembly import Material, assemble
from railmodal.fem.boundary import (
    MeshRegion,
    attach_equipment,
    constraint_transformation,
    select_faces,
)
from railmodal.fem.describe import rigid_body_vectors
from railmodal.fem.mesh import box_mesh
from railmodal.fem.solve import solve_modes

A, H = 0.4, 0.2  # block plan size and height (m)
TOP = MeshRegion(box=((-1, -1, H - 1e-9), (1, 1, H + 1e-9)))
BOTTOM = MeshRegion(box=((-1, -1, -1e-9), (1, 1, 1e-9)))
M_BODY, I_BODY = 100.0, (4.0, 6.0, 5.0)


def _extended(mesh, sm, equipment):
    n = mesh.n_dof
    extra = 6 * sum(e.body is not None for e in equipment)
    pad = lambda a: sp.block_diag([a, sp.csr_matrix((extra, extra))], format="csr")  # noqa: E731
    k, m = pad(sm.stiffness), pad(sm.mass)
    for e in equipment:
        m = m + e.mass
        if e.links is not None:
            k = k + e.links
    return k, m, n + extra


def _clamped_block(material):
    mesh = box_mesh((A, A, H), (2, 2, 1), "hexahedron20", origin_m=(-A / 2, -A / 2, 0))
    sm = assemble(mesh, material)
    fixed = np.nonzero(np.repeat(np.abs(mesh.points[:, 2]) < 1e-9, 3))[0]
    return mesh, sm, fixed


def test_body_on_springs_over_a_rigid_clamped_block_matches_the_closed_form():
    """The body sits at the seat's centroid, so its six motions decouple: translations
    sqrt(k_d/m); rotations about x and y meet k_z a²/12, about z (k_x + k_y) a²/12
    (springs spread evenly over the a × a seat)."""
    mesh, sm, fixed = _clamped_block(Material(2e14, 0.3, 1000.0))
    k_link = (2.0e5, 3.0e5, 1.0e6)
    e = attach_equipment(
        mesh,
        select_faces(mesh, TOP),
        "box",
        M_BODY,
        I_BODY,
        (0, 0, H),
        "springs",
        n_total=mesh.n_dof + 6,
        body_offset=mesh.n_dof,
        link_stiffness_n_per_m=k_link,
    )
    k, m, _ = _extended(mesh, sm, [e])
    sol = solve_modes(k, m, 6, fixed=fixed)
    a2 = A * A / 12
    stiff = [*k_link, k_link[2] * a2, k_link[2] * a2, (k_link[0] + k_link[1]) * a2]
    inertia = [M_BODY] * 3 + list(I_BODY)
    exact = np.sort(np.sqrt(np.array(stiff) / np.array(inertia)) / (2 * np.pi))
    np.testing.assert_allclose(sol.frequencies_hz, exact, rtol=1e-6)
    # the links' 6-component stiffness against the rigid seat is the same diagonal
    body = slice(mesh.n_dof, mesh.n_dof + 6)
    np.testing.assert_allclose(np.diag(e.links[body, body].toarray()), stiff, rtol=1e-10)


def _steel_bar():
    """A steel bar 1 m × 0.1 m × 0.1 m clamped at x = 0, the body above its free end."""
    mesh = box_mesh((1.0, 0.1, 0.1), (8, 1, 1), "hexahedron20")
    sm = assemble(mesh, Material(2.1e11, 0.3, 7850.0))
    fixed = np.nonzero(np.repeat(mesh.points[:, 0] < 1e-9, 3))[0]
    seat = select_faces(mesh, MeshRegion(box=((0.75, -1, 0.1 - 1e-9), (1.01, 1, 0.1 + 1e-9))))
    return mesh, sm, fixed, seat


def test_stiff_springs_converge_to_rbe2_from_below():
    mesh, sm, fixed, seat = _steel_bar()
    n = mesh.n_dof
    pos = (0.9, 0.05, 0.25)
    rbe2 = attach_equipment(
        mesh, seat, "body", 50.0, (0.5, 0.8, 0.6), pos, "rbe2", n_total=n + 6, body_offset=n
    )
    k, m, n_total = _extended(mesh, sm, [rbe2])
    t = constraint_transformation(n_total, [rbe2], fixed)
    exact = solve_modes(sp.csr_matrix(t.T @ k @ t), sp.csr_matrix(t.T @ m @ t), 6)
    errors = []
    for stiffness in (1e10, 1e11, 1e12, 1e13, 1e14):
        e = attach_equipment(
            mesh,
            seat,
            "body",
            50.0,
            (0.5, 0.8, 0.6),
            pos,
            "springs",
            n_total=n + 6,
            body_offset=n,
            link_stiffness_n_per_m=(stiffness,) * 3,
        )
        k, m, _ = _extended(mesh, sm, [e])
        f = solve_modes(k, m, 6, fixed=fixed).frequencies_hz
        # finite links are softer than the rigid tie (Rayleigh): never above it
        assert np.all(f <= exact.frequencies_hz * (1 + 1e-9))
        errors.append(np.max(np.abs(f / exact.frequencies_hz - 1)))
    # a penalty-like error ∝ 1/k once the links are far stiffer than the seat
    assert all(b < a for a, b in itertools.pairwise(errors)), errors
    assert errors[-1] < 2e-4 and errors[-2] / errors[-1] > 5, errors
    # the tie makes the seat move rigidly with the body
    v = t @ exact.vectors[:, 0]
    np.testing.assert_allclose(v[rbe2.slaves], rbe2.slave_map @ v[rbe2.body], atol=1e-12)


def test_rbe2_assembly_has_the_exact_rigid_body_mass_properties():
    """A free steel block with a body tied to its top face: the 6 × 6 rigid-body mass
    about the seat centre o equals the block's (ρabc, box inertia + parallel axis) plus
    the body's (m, I_c + m(|r|² I - r rᵀ), coupling m[r]×)."""
    a, b, c, rho = 0.6, 0.3, 0.2, 7850.0
    mesh = box_mesh((a, b, c), (3, 2, 1), "hexahedron20", origin_m=(-a / 2, -b / 2, 0))
    sm = assemble(mesh, Material(2.1e11, 0.3, rho))
    n = mesh.n_dof
    top = select_faces(mesh, MeshRegion(box=((-1, -1, c - 1e-9), (1, 1, c + 1e-9))))
    pos = np.array([0.1, -0.05, 0.45])
    inertia = np.array([[3.0, 0.2, 0.0], [0.2, 5.0, 0.1], [0.0, 0.1, 4.0]])
    e = attach_equipment(
        mesh, top, "body", 120.0, inertia, pos, "rbe2", n_total=n + 6, body_offset=n
    )
    k, m, n_total = _extended(mesh, sm, [e])
    t = constraint_transformation(n_total, [e])
    o = np.array([0.0, 0.0, c])
    rb = rigid_body_vectors(mesh.points, o, [pos])  # a rigid motion of block + body
    w, *_ = np.linalg.lstsq(t.toarray(), rb, rcond=None)
    np.testing.assert_allclose(t @ w, rb, atol=1e-12)  # rigid motions satisfy the tie
    m6 = w.T @ (t.T @ m @ t).toarray() @ w

    def body6(mass, centre, i_c):
        r = centre - o
        skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        out = np.zeros((6, 6))
        out[:3, :3] = mass * np.eye(3)
        out[3:, :3] = mass * skew
        out[:3, 3:] = out[3:, :3].T
        out[3:, 3:] = i_c + mass * (r @ r * np.eye(3) - np.outer(r, r))
        return out

    m_block = rho * a * b * c
    i_block = m_block / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    expected = body6(m_block, np.array([0, 0, c / 2]), i_block) + body6(120.0, pos, inertia)
    np.testing.assert_allclose(m6, expected, rtol=1e-10, atol=1e-9 * m_block)
    # and the free assembly has exactly six rigid-body modes
    sol = solve_modes(sp.csr_matrix(t.T @ k @ t), sp.csr_matrix(t.T @ m @ t), 4, n_rigid_expected=6)
    assert sol.rigid_body_frequencies_hz.size == 6


def test_rbe2_tie_on_a_fixed_seat_is_refused():
    mesh, _, fixed = _clamped_block(Material(2.1e11, 0.3, 7850.0))
    n = mesh.n_dof
    e = attach_equipment(
        mesh,
        select_faces(mesh, BOTTOM),
        "body",
        10.0,
        (1, 1, 1),
        (0, 0, -0.1),
        "rbe2",
        n_total=n + 6,
        body_offset=n,
    )
    with pytest.raises(InputError, match="rbe2 'body' ties seat nodes that a support fixes"):
        constraint_transformation(n + 6, [e], fixed)


def test_attachment_is_chosen_per_item_in_the_config():
    from railmodal.fem.analysis import build_model, solve_state
    from railmodal.fem.config import FEConfig

    mesh = box_mesh((1.0, 0.1, 0.1), (8, 1, 1), "hexahedron20")
    seat = {"box": [[0.75, -1, 0.1 - 1e-9], [1.01, 1, 0.1 + 1e-9]]}
    base = {
        "mesh": "bar.inp",
        "material": {"youngs_modulus_pa": 2.1e11, "poisson_ratio": 0.3, "density_kg_m3": 7850},
        "supports": [{"select": {"box": [[-1e-9, -1, -1], [1e-9, 1, 1]]}, "fix": ["x", "y", "z"]}],
        "n_modes": 4,
    }
    item = {
        "name": "box",
        "mass_kg": 50.0,
        "inertia_kg_m2": [0.5, 0.8, 0.6],
        "position_m": [0.9, 0.05, 0.25],
        "attach": seat,
    }
    assert FEConfig.model_validate({**base, "masses": [item]}).masses[0].attachment == "springs"
    freqs = {}
    for kind in ("springs", "rbe2", "rbe3"):
        cfg = FEConfig.model_validate({**base, "masses": [{**item, "attachment": kind}]})
        model = build_model(cfg, mesh=mesh)
        assert model.attachments() == {"box": kind}
        result = solve_state(model, "constrained", n_modes=4)
        assert result.vectors.shape[0] == mesh.n_dof
        freqs[kind] = result.frequencies_hz
    # Rayleigh: the rigid tie is the kinematic coupling's mass plus a constraint, and the
    # finite links' limit, so neither rbe3 nor springs lie above it; the default 1e10 N/m
    # links are within 1 % of it on the bar's first mode (47 Hz)
    assert np.all(freqs["rbe3"] <= freqs["rbe2"] * (1 + 1e-9))
    assert np.all(freqs["springs"] <= freqs["rbe2"] * (1 + 1e-9))
    assert abs(freqs["springs"][0] / freqs["rbe2"][0] - 1) < 1e-2
    with pytest.raises(ValueError, match="link_stiffness_n_per_m belongs to attachment"):
        FEConfig.model_validate(
            {
                **base,
                "masses": [{**item, "attachment": "rbe3", "link_stiffness_n_per_m": [1, 1, 1]}],
            }
        )


def test_tracked_path_with_stiff_links_matches_the_full_solves():
    """A free bar on grounded springs with a body on links: the path (springs → links
    with massless bodies, condensed exactly → masses) ends where the full extended solve
    is, the stages are monotone, and each branch's links share is ≥ 0, its inertia share
    ≤ 0 (Hellmann–Feynman signs)."""
    from railmodal.fem.analysis import build_model, compare_states, solve_state
    from railmodal.fem.config import FEConfig

    mesh = box_mesh((1.0, 0.1, 0.1), (8, 1, 1), "hexahedron20")
    cfg = FEConfig.model_validate(
        {
            "mesh": "bar.inp",
            "material": {"youngs_modulus_pa": 2.1e11, "poisson_ratio": 0.3, "density_kg_m3": 7850},
            "springs": [
                {
                    "name": "seat",
                    "select": {"box": [[-1e-9, -1, -1], [0.13, 1, 1e-9]]},
                    "stiffness_n_per_m": [1e7, 1e7, 4e7],
                }
            ],
            "masses": [
                {
                    "name": "box",
                    "mass_kg": 50.0,
                    "inertia_kg_m2": [0.5, 0.8, 0.6],
                    "position_m": [0.9, 0.05, 0.25],
                    "attach": {"box": [[0.75, -1, 0.1 - 1e-9], [1.01, 1, 0.1 + 1e-9]]},
                }
            ],
            "n_modes": 3,
        }
    )
    model = build_model(cfg, mesh=mesh)
    cmp = compare_states(model, n_modes=3, steps=6)
    assert cmp.path.stage_names == ["springs -", "links", "masses"]
    assert max(cmp.path.monotonicity.values()) <= 1e-9
    # the reduced basis (modes, seat and mount responses, the links' mode corrections)
    # reproduces the full extended solve to 1.2e-4 here (measured)
    assert cmp.reduction_error < 5e-4
    full = solve_state(model, "constrained", n_modes=6)
    tracked = np.sort(
        cmp.frequencies_hz["constrained -"][np.isfinite(cmp.frequencies_hz["constrained -"])]
    )
    for f in full.frequencies_hz[:3]:
        assert np.min(np.abs(tracked / f - 1)) < 5e-4
    parts = cmp.branch_contributions("-")
    assert np.all(parts["links"] >= -1e-9) and np.all(parts["inertia"] <= 1e-9)
    np.testing.assert_allclose(parts["links"] + parts["inertia"], parts["masses"])
