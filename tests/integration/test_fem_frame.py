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


@pytest.fixture(scope="module")
def model():
    pytest.importorskip("gmsh")
    text = CliRunner().invoke(cli, ["fem", "template"]).output
    data = yaml.safe_load(text)
    data["frame"].update(mesh_size_m=0.2, joint_mesh_size_m=0.12)  # coarse: CI time
    data["n_modes"] = 4
    return build_model(FEConfig.model_validate(data))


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
    """Rayleigh: switching springs on (and raising the load, which only stiffens the
    shipped springs) never lowers a sorted eigenvalue; switching masses on never raises
    one. Checked at every step of the path through all shipped load conditions."""
    assert comparison.loads == ["AW0", "AW1", "AW2", "AW3"]
    assert set(comparison.path.monotonicity) == {"springs AW0", "masses", "AW0→AW1",
                                                 "AW1→AW2", "AW2→AW3"}
    assert max(comparison.path.monotonicity.values()) <= 1e-9
    # the shipped springs stiffen with load in every direction (the premise above)
    for per_load in model.suspension_states.values():
        k = np.array([per_load[load].stiffness_n_per_m for load in comparison.loads])
        assert np.all(np.diff(k, axis=0) > 0)
    # springs alone raise every free mode's branch
    assert np.all(comparison.contributions("AW0")["springs"][:4] > 0)


def test_reduced_path_agrees_with_full_solves(comparison):
    assert comparison.reduction_error < 1e-4


def test_aw3_raises_the_first_frame_mode_by_2_to_8_percent(comparison):
    b = comparison.first_frame_mode("AW0")
    assert b is not None and b == comparison.first_frame_mode("AW3")
    f0 = comparison.frequencies_hz["constrained AW0"][b]
    f3 = comparison.frequencies_hz["constrained AW3"][b]
    assert 1.02 < f3 / f0 < 1.08
    assert "torsion" in comparison.end_labels["constrained AW0"][b]
    # the primary springs' vertical stiffness moves it most among the springs
    top = next(x for x in comparison.sensitivities["constrained AW3"][b]
               if not x.parameter.startswith("mass"))
    assert top.parameter == "primary springs z" and top.value > 0


def test_decomposition_agrees_between_two_mesh_sizes(comparison):
    """The same path on a finer mesh: the springs, masses and load shares of every free
    mode both meshes resolve (free frequencies within 3 %) and found in both, and the
    first frame mode, agree within 1 Hz. (The racking mode's free frequency itself moves
    by about 10 % between these coarse meshes — joint flexibility — and is left out.)"""
    text = CliRunner().invoke(cli, ["fem", "template"]).output
    data = yaml.safe_load(text)
    data["frame"].update(mesh_size_m=0.16, joint_mesh_size_m=0.08)
    fine = compare_states(build_model(FEConfig.model_validate(data)), n_modes=4, steps=12,
                          loads=["AW0", "AW3"])
    a, b = comparison.contributions("AW3"), fine.contributions("AW3")
    assert comparison.labels[:4] == fine.labels[:4]
    resolved = np.abs(fine.frequencies_hz["free"][:4] / comparison.frequencies_hz["free"][:4]
                      - 1) < 0.03
    both = resolved & np.isfinite(a["masses"][:4]) & np.isfinite(b["masses"][:4])
    assert both.sum() >= 2
    for part in ("springs", "masses", "load"):
        assert np.max(np.abs(a[part][:4][both] - b[part][:4][both])) < 1.0, part
    fa = comparison.frequencies_hz["constrained AW0"][comparison.first_frame_mode("AW0")]
    fb = fine.frequencies_hz["constrained AW0"][fine.first_frame_mode("AW0")]
    assert abs(fa - fb) < 1.0
