"""``frame_modeset`` lists the same physical frame modes at every load.

A frame mode that mixes with an equipment mode between two loads (a veering in the load
stage) can have more than half of its kinetic energy in the equipment at the second load;
the energy rule then calls it a mass mode although the frame's shape is still there, on
one of the two branches. The demo's true frame: torsion at 39.9 Hz, 45 % of its kinetic
energy in the equipment at AW0, 61 % at AW3 next to a gearbox mode at 41.3 Hz.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from railmodal.fem.analysis import StateComparison, build_model, frame_modeset, solve_state
from railmodal.fem.config import FEConfig
from railmodal.fem.mesh import box_mesh


@pytest.fixture(scope="module")
def bar():
    """A free steel bar (1 × 0.1 × 0.1 m) with four sensors, and its first three elastic
    modes (mass-normalised, mass-orthogonal)."""
    mesh = box_mesh((1.0, 0.1, 0.1), (8, 1, 1), "hexahedron20")
    cfg = FEConfig.model_validate(
        {
            "mesh": "bar.inp",
            "material": {"youngs_modulus_pa": 2.1e11, "poisson_ratio": 0.3, "density_kg_m3": 7850},
            "sensors": [
                {"name": f"S{i}", "position_m": [x, 0.05, 0.1], "directions": ["y", "z"]}
                for i, x in enumerate((0.0, 0.3, 0.6, 1.0))
            ],
            "n_modes": 3,
        }
    )
    model = build_model(cfg, mesh=mesh)
    free = solve_state(model, "free", n_modes=3)
    return model, free.vectors[:, :3]


def _comparison(vectors: np.ndarray) -> StateComparison:
    a, b, c = vectors.T
    # AW0: branch 0 is the frame mode a, branch 1 an equipment mode b, branch 2 frame c.
    # AW3: branches 0 and 1 have veered, the frame's shape a is on branch 1 (MAC 0.64) and
    # both are called mass modes by the energy rule; c is still a frame mode.
    aw0 = np.column_stack([a, b, c])
    aw3 = np.column_stack([0.8 * b - 0.6 * a, 0.6 * b + 0.8 * a, c])
    return StateComparison(
        labels=["mode a", "mode b", "mode c"],
        frequencies_hz={
            "constrained AW0": np.array([40.0, 41.5, 50.0]),
            "constrained AW3": np.array([41.8, 41.0, 51.8]),
        },
        mac={},
        loads=["AW0", "AW3"],
        end_labels={
            "constrained AW0": ["a", "gearbox on its mount", "c"],
            "constrained AW3": ["masses on their mounts", "masses on their mounts", "c"],
        },
        kinds={
            "constrained AW0": ["frame", "mass", "frame"],
            "constrained AW3": ["mass", "mass", "frame"],
        },
        path=SimpleNamespace(stage_vectors=[aw0, aw3]),
        stage_of_column={"constrained AW0": 0, "constrained AW3": 1},
    )


def test_a_frame_mode_called_a_mass_mode_at_the_second_load_is_still_listed(bar):
    model, vectors = bar
    cmp = _comparison(vectors)
    aw0 = frame_modeset(model, cmp, "AW0")
    aw3 = frame_modeset(model, cmp, "AW3")
    np.testing.assert_allclose(aw0.frequencies_hz, [40.0, 50.0])
    # the energy rule alone keeps only 51.8 Hz at AW3
    np.testing.assert_allclose(aw3.frequencies_hz, [41.0, 51.8])
    assert [m.extra["branch"] for m in aw3] == [1, 2]
    assert [m.extra["branch_at_first_load"] for m in aw3] == [0, 2]
    assert [m.extra["kind_here"] for m in aw3] == ["mass", "frame"]
    # 0.8² of the frame shape on branch 1; branch 0 has 0.6²
    assert aw3[0].extra["mac_to_first_load"] == pytest.approx(0.64, abs=1e-9)
    assert aw3.metadata["not_followed"] == []


def test_a_frame_mode_whose_shape_is_gone_is_named(bar):
    model, vectors = bar
    aw3 = frame_modeset(model, _comparison(vectors), "AW3", min_mac=0.7)
    np.testing.assert_allclose(aw3.frequencies_hz, [51.8])
    assert aw3.metadata["not_followed"] == [40.0]
