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


def test_comparison_splits_the_shift(model):
    cmp = compare_states(model, n_modes=1, loads=["AW0"])
    f = cmp.frequencies_hz
    torsion = 0
    # grounded springs can only raise a mode (Rayleigh: K grows, M unchanged), and the
    # stiffer AW3 air springs raise it further
    assert f["springs AW0"][torsion] >= f["free"][torsion]
    aw3 = solve_state(model, "free", load="AW3", springs=True, n_modes=1)
    assert aw3.frequencies_hz[0] >= f["springs AW0"][torsion] - 1e-6
    parts = cmp.contributions("AW0")
    total = parts["springs"] + parts["masses"] + parts["interaction"]
    np.testing.assert_allclose(total, f["constrained AW0"] - f["free"], equal_nan=True)
