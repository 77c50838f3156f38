"""The built-in bogie frame: free state (6 rigid-body modes skipped, the lowest mode is the
frame torsion), constrained state with springs and coupled masses, the state comparison,
and the FE mode set at the sensor points."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from railmodal.cli import cli
from railmodal.fem.analysis import build_model, compare_states, solve_state
from railmodal.fem.config import FEConfig
from railmodal.modal import ModeSet

#: Two meshes whose free modes agree within 0.3 % (measured: 33.02/33.00, 34.37/34.46,
#: 80.22/80.19, 97.25/97.32, 112.26/112.23 Hz; 63 246 / 64 203 DOF), against 33.04, 34.68,
#: 80.52, 96.54, 112.18 Hz on the template's 0.11 / 0.055 m mesh. The joint size sets the
#: racking mode: 0.2 / 0.12 m gives 43.85 Hz, 0.2 / 0.06 m 36.44 Hz.
CONVERGED_MESHES = ((0.2, 0.045), (0.16, 0.05))


def _template_model(mesh_size_m, joint_mesh_size_m):
    pytest.importorskip("gmsh")
    text = CliRunner().invoke(cli, ["fem", "template"]).output
    data = yaml.safe_load(text)
    data["frame"].update(mesh_size_m=mesh_size_m, joint_mesh_size_m=joint_mesh_size_m)
    data["n_modes"] = 4
    return build_model(FEConfig.model_validate(data))


@pytest.fixture(scope="module")
def model():
    return _template_model(*CONVERGED_MESHES[0])


def test_free_frame(model):
    free = solve_state(model, "free")
    assert free.rigid_body_frequencies_hz.size == 6
    assert free.labels[0] == "frame torsion"
    assert 20 < free.frequencies_hz[0] < 60
    # elastic modes of a free body carry no effective mass
    assert np.all(free.effective_mass[:, :3] < 1e-6 * free.total_mass[0])
    np.testing.assert_allclose(free.total_mass[:3], free.total_mass[0])
    assert isinstance(free.modeset, ModeSet)
    assert free.modeset.coordinates[:2] == ("S01.y", "S01.z")


@pytest.fixture(scope="module")
def comparison(model):
    return compare_states(model, n_modes=4, steps=12)


def test_monotonicity_over_every_shipped_state(model, comparison):
    """Rayleigh: switching the springs and the equipment links on (and raising the load,
    which only stiffens the shipped springs) never lowers a sorted eigenvalue; switching
    masses on never raises one. Checked at every step of the path through all shipped
    load conditions."""
    assert comparison.loads == ["AW0", "AW1", "AW2", "AW3"]
    assert set(comparison.path.monotonicity) == {"springs AW0", "links", "masses",
                                                 "AW0→AW1", "AW1→AW2", "AW2→AW3"}
    assert max(comparison.path.monotonicity.values()) <= 1e-9
    # the shipped springs stiffen with load in every direction (the premise above)
    for per_load in model.suspension_states.values():
        k = np.array([per_load[load].stiffness_n_per_m for load in comparison.loads])
        assert np.all(np.diff(k, axis=0) > 0)
    # springs alone raise every free mode's branch
    assert np.all(comparison.contributions("AW0")["springs"][:4] > 0)


def test_reduced_path_agrees_with_full_solves(comparison):
    # measured 1.2e-3 with the equipment on stiff links (0.000 % with rbe3 attachments)
    assert comparison.reduction_error < 5e-3


def test_aw3_raises_the_first_frame_mode_by_2_to_8_percent(comparison):
    b = comparison.first_frame_mode("AW0")
    assert b is not None and b == comparison.first_frame_mode("AW3")
    f0 = comparison.frequencies_hz["constrained AW0"][b]
    f3 = comparison.frequencies_hz["constrained AW3"][b]
    assert 1.02 < f3 / f0 < 1.08
    assert "torsion" in comparison.end_labels["constrained AW0"][b]
    # the primary springs' vertical stiffness moves it most among the springs
    top = next(x for x in comparison.sensitivities["constrained AW3"][b]
               if not x.parameter.startswith(("mass", "links")))
    assert top.parameter == "primary springs z" and top.value > 0


@pytest.mark.slow
def test_decomposition_agrees_between_two_mesh_sizes(comparison):
    """The same path on a second converged mesh (:data:`CONVERGED_MESHES`).

    Measured (springs attachments): the springs share of all four free modes agrees within
    0.04 Hz and the links share within 0.01 Hz (both along each branch); the equipment
    and load shares of the shapes that a constrained frame mode carries on both meshes
    (torsion, side-beam 2nd lateral bending) within 0.36 Hz; the first frame mode within
    0.3 Hz. The racking shape is spread over several constrained modes (best MAC 0.28 /
    0.35, threshold 0.3) and the cross-beam bending's over the equipment modes (0.02): no
    single mode carries them, so they have no equipment share on one or both meshes.
    """
    fine = compare_states(_template_model(*CONVERGED_MESHES[1]), n_modes=4, steps=12,
                          loads=["AW0", "AW3"])
    assert comparison.labels[:4] == fine.labels[:4]
    np.testing.assert_allclose(fine.frequencies_hz["free"][:4],
                               comparison.frequencies_hz["free"][:4], rtol=0.01)
    a, b = comparison.branch_contributions("AW3"), fine.branch_contributions("AW3")
    for part in ("springs", "links"):
        assert np.max(np.abs(a[part][:4] - b[part][:4])) < 1.0, part
    a, b = comparison.contributions("AW3"), fine.contributions("AW3")
    both = np.isfinite(a["masses"][:4]) & np.isfinite(b["masses"][:4])
    assert both[0] and both[2]  # torsion and the side beams' 2nd lateral bending
    for part in ("springs", "masses", "load", "total"):
        assert np.max(np.abs(a[part][:4][both] - b[part][:4][both])) < 1.0, part
    fa = comparison.frequencies_hz["constrained AW0"][comparison.first_frame_mode("AW0")]
    fb = fine.frequencies_hz["constrained AW0"][fine.first_frame_mode("AW0")]
    assert abs(fa - fb) < 1.0
