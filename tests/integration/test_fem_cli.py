"""The ``railmodal fem`` commands: template, modes (JSON/VTU), frame, and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from railmodal.cli import cli, main
from railmodal.fem.config import FEConfig
from railmodal.fem.mesh import box_mesh, write_mesh


def _block_config(tmp_path, **extra):
    mesh = box_mesh((0.4, 0.4, 0.2), (2, 2, 1), "hexahedron20", origin_m=(-0.2, -0.2, 0))
    write_mesh(mesh, tmp_path / "block.inp")
    cfg = {
        "mesh": "block.inp",
        "material": {"youngs_modulus_pa": 2e12, "poisson_ratio": 0.3, "density_kg_m3": 1000},
        "springs": [{"name": "seat", "select": {"box": [[-1, -1, -1e-9], [1, 1, 1e-9]]},
                     "stiffness_by_load_n_per_m": {"AW0": [2e5, 3e5, 1e6],
                                                   "AW3": [2e5, 3e5, 4e6]}}],
        "masses": [{"mass_kg": 100, "inertia_kg_m2": [4, 6, 5], "position_m": [0, 0, 0.5],
                    "attach": {"box": [[-1, -1, 0.2 - 1e-9], [1, 1, 0.2 + 1e-9]]}}],
        "sensors": [{"name": "S01", "position_m": [0.2, 0.2, 0.2], "directions": ["x", "z"]}],
        "n_modes": 3,
    }
    cfg.update(extra)
    path = tmp_path / "block.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_template_is_a_valid_configuration():
    result = CliRunner().invoke(cli, ["fem", "template"])
    assert result.exit_code == 0
    cfg = FEConfig.model_validate(yaml.safe_load(result.output))
    assert cfg.frame is not None and cfg.loads() == ["AW0", "AW1", "AW2", "AW3"]
    assert "# " in result.output  # commented


def test_modes_free_block_json_and_vtu(tmp_path):
    import meshio

    path = _block_config(tmp_path)
    out, vtu = tmp_path / "modes.json", tmp_path / "modes.vtu"
    result = CliRunner().invoke(cli, ["fem", "modes", str(path), "--state", "free",
                                      "--n-modes", "4", "--json", str(out), "--vtu", str(vtu)])
    assert result.exit_code == 0, result.output
    doc = json.loads(out.read_text())
    assert doc["n_dof"] == 3 * 51 and len(doc["rigid_body_modes"]) == 6
    assert len(doc["modes"]) == 4 and len(doc["modes"][0]["effective_mass_kg"]) == 6
    assert doc["sensor_modes"]["coordinates"] == ["S01.x", "S01.z"]
    fields = meshio.read(vtu).point_data
    assert len(fields) == 4
    from railmodal.modal import ModeSet

    modes = ModeSet.from_dict(doc["sensor_modes"])
    np.testing.assert_allclose(modes.frequencies_hz, [m["frequency_hz"] for m in doc["modes"]])


def test_modes_constrained_bounce_at_aw3(tmp_path):
    path = _block_config(tmp_path, n_modes=1)
    out = tmp_path / "c.json"
    result = CliRunner().invoke(cli, ["fem", "modes", str(path), "--load", "AW3",
                                      "--json", str(out)])
    assert result.exit_code == 0, result.output
    doc = json.loads(out.read_text())
    # every mode of a rigid block on springs is a suspension mode
    bounce = np.sqrt(4e6 / (1000 * 0.032 + 100)) / (2 * np.pi)
    assert np.min(np.abs(np.array(doc["suspension_modes_hz"]) - bounce)) < 1e-3 * bounce
    assert doc["load"] == "AW3"


@pytest.mark.parametrize("change, message", [
    ({"n_modez": 3}, "n_modez"),
    ({"springs": [{"select": {"surface": "nope"}, "stiffness_n_per_m": [1, 1, 1]}]},
     "no surface 'nope'"),
    ({"material": {"youngs_modulus_pa": -1, "poisson_ratio": 0.3, "density_kg_m3": 1}},
     "youngs_modulus_pa"),
])
def test_bad_config_exits_2_with_one_line(tmp_path, capsys, change, message):
    path = _block_config(tmp_path, **change)
    with pytest.raises(SystemExit) as exc:
        main(["fem", "modes", str(path), "--state", "constrained", "--load", "AW0"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_unknown_load_condition_is_an_input_error(tmp_path, capsys):
    path = _block_config(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(["fem", "modes", str(path), "--load", "AW9"])
    assert exc.value.code == 2
    assert "AW9" in capsys.readouterr().err


def test_frame_mesh_only_writes_msh_with_named_seats(tmp_path):
    from railmodal.fem.mesh import read_mesh

    out = tmp_path / "frame.msh"
    cfg = yaml.safe_load(CliRunner().invoke(cli, ["fem", "template"]).output)
    cfg["frame"].update(mesh_size_m=0.16, joint_mesh_size_m=0.09, element_order=1)
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(cfg))
    result = CliRunner().invoke(cli, ["fem", "frame", "--config", str(tmp_path / "f.yaml"),
                                      "--out", str(out), "--mesh-only"])
    assert result.exit_code == 0, result.output
    mesh = read_mesh(out)
    for name in ("air_spring_left", "primary_spring_rr", "motor_mount_front",
                 "gearbox_mount_rear"):
        assert name in mesh.surfaces


@pytest.mark.slow
@pytest.mark.timeout(1500)  # the tracked path with the equipment on links: 593 s at load 12-16
def test_frame_comparison_table(tmp_path):
    cfg = yaml.safe_load(CliRunner().invoke(cli, ["fem", "template"]).output)
    cfg["frame"].update(mesh_size_m=0.2, joint_mesh_size_m=0.12)
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(cfg))
    result = CliRunner().invoke(cli, ["fem", "frame", "--config", str(tmp_path / "f.yaml"),
                                      "--n-modes", "1"])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    header = next(line for line in lines if "Δspr" in line)
    assert "con AW0" in header and "con AW3" in header and "AW3-AW0" in header
    row = lines[lines.index(header) + 1].split()
    assert row[0] == "1" and row[1] == "torsion"
    free, spr = float(row[2]), float(row[3])
    assert spr >= free  # springs alone can only raise the mode


# -- robustness: refuse honestly, one line --------------------------------------------------
def test_tiny_mesh_size_is_refused_before_meshing(tmp_path, capsys, monkeypatch):
    import subprocess

    import railmodal.fem.mesh as fem_mesh

    def no_gmsh(*args, **kwargs):  # pragma: no cover - reached only if the check is missing
        raise AssertionError("gmsh was called")

    monkeypatch.setattr(fem_mesh, "generate_mesh", no_gmsh)
    monkeypatch.setattr(subprocess, "run", no_gmsh)  # the meshing child
    cfg = yaml.safe_load(CliRunner().invoke(cli, ["fem", "template"]).output)
    cfg["frame"].update(mesh_size_m=1e-4, joint_mesh_size_m=1e-4)
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(SystemExit) as exc:
        main(["fem", "frame", "--config", str(tmp_path / "f.yaml"), "--mesh-only"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "mesh_size_m" in err and "elements" in err


def test_estimated_element_count_is_within_a_factor_two_of_gmsh():
    pytest.importorskip("gmsh")
    from railmodal.fem.geometry import FrameParameters, estimated_elements
    from railmodal.fem.mesh import frame_mesh

    p = FrameParameters(mesh_size_m=0.2, joint_mesh_size_m=0.12)
    n = frame_mesh(p, order=1).n_cells
    assert 0.5 < estimated_elements(p) / n < 2.0


def test_absurd_youngs_modulus_is_out_of_physical_range(tmp_path, capsys):
    path = _block_config(tmp_path, material={"youngs_modulus_pa": 1e300, "poisson_ratio": 0.3,
                                             "density_kg_m3": 7850})
    with pytest.raises(SystemExit) as exc:
        main(["fem", "modes", str(path), "--state", "free"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    # Refused by the modulus bound of the FE config (railmodal.bounds) before any solve.
    assert len(err.splitlines()) == 1 and "youngs_modulus_pa" in err and "1e+300" in err
    assert "Arpack" not in err


def test_constrained_without_any_grounding_says_it_is_free(tmp_path):
    path = _block_config(tmp_path, springs=[], n_modes=2)
    out = tmp_path / "c.json"
    result = CliRunner().invoke(cli, ["fem", "modes", str(path), "--json", str(out)])
    assert result.exit_code == 0, result.output
    assert "note: the constrained state has no supports and no grounded springs" in result.output
    doc = json.loads(out.read_text())
    assert len(doc["rigid_body_modes"]) == 6 and doc["notes"]


def test_more_modes_than_the_model_has_says_so(tmp_path):
    path = _block_config(tmp_path)
    result = CliRunner().invoke(cli, ["fem", "modes", str(path), "--state", "free",
                                      "--n-modes", "500"])
    assert result.exit_code == 0, result.output
    note = next(line for line in result.output.splitlines() if line.startswith("note:"))
    assert "500 elastic modes asked" in note and "153 free DOF" in note


def test_inverted_element_is_named_1_based():
    from railmodal.errors import InputError
    from railmodal.fem.mesh import SolidMesh, check_node_order

    mesh = box_mesh((1.0, 1.0, 1.0), (2, 1, 1), "hexahedron")
    cells = mesh.cells.copy()
    cells[0] = cells[0][[4, 5, 6, 7, 0, 1, 2, 3]]  # first element turned inside out
    bad = SolidMesh(points=mesh.points, cell_type="hexahedron", cells=cells)
    with pytest.raises(InputError, match=r"first: element 1, 1-based"):
        check_node_order(bad)


@pytest.mark.parametrize("disabled", ["", "cholmod,pardiso"])
def test_rigid_body_split_does_not_depend_on_the_factorization(monkeypatch, disabled):
    """Free block: exactly six rigid-body modes and the same elastic spectrum with CHOLMOD
    and with scipy's SuperLU (the relative rigid-body tolerance and the adaptive shift)."""
    from railmodal.fem.assembly import Material, assemble
    from railmodal.fem.solve import DISABLE_ENV, available_factorizations, solve_modes

    monkeypatch.setenv(DISABLE_ENV, disabled)
    if disabled:
        assert available_factorizations() == ["scipy"]
    mesh = box_mesh((0.4, 0.4, 0.2), (2, 2, 1), "hexahedron20", origin_m=(-0.2, -0.2, 0))
    sm = assemble(mesh, Material(2e14, 0.3, 1000))
    sol = solve_modes(sm.stiffness, sm.mass, 4, n_rigid_expected=6)
    assert sol.rigid_body_frequencies_hz.size == 6
    monkeypatch.setenv(DISABLE_ENV, "cholmod,pardiso")
    ref = solve_modes(sm.stiffness, sm.mass, 4, n_rigid_expected=6, factorization="scipy",
                      shift_hz=0.05 * 245477.0)
    np.testing.assert_allclose(sol.frequencies_hz, ref.frequencies_hz, rtol=1e-6)


def _frame_cli_error(tmp_path, capsys, extra=None):
    cfg = yaml.safe_load(CliRunner().invoke(cli, ["fem", "template"]).output)
    cfg["frame"].update(mesh_size_m=0.3, joint_mesh_size_m=0.3, **(extra or {}))
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(SystemExit) as exc:
        main(["fem", "frame", "--config", str(tmp_path / "f.yaml"), "--mesh-only"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_gmsh_abort_becomes_one_line(tmp_path, capsys, monkeypatch):
    """gmsh's C++ code calls abort() when curving fails; it meshes in a child process, so
    the SIGABRT (here a child that aborts the same way) is one error line, exit 2."""
    pytest.importorskip("gmsh")
    import railmodal.fem.mesh as fem_mesh

    monkeypatch.setattr(fem_mesh, "_CHILD", "import os; os.abort()")
    err = _frame_cli_error(tmp_path, capsys)
    assert "gmsh was killed by signal 6 while meshing the built-in frame" in err
    assert "mesh_size_m 0.3 m / joint_mesh_size_m 0.3 m, walls 16 / 14 mm" in err


def test_gmsh_stalling_on_thin_walls_is_stopped_at_the_time_limit(tmp_path, capsys):
    """8 mm walls with 0.3 m elements: gmsh did not finish in 180 s (measured twice, at
    0.3/0.3 and 0.24/0.12 m); the child is stopped at ``frame.mesh_time_limit_s``."""
    pytest.importorskip("gmsh")
    err = _frame_cli_error(tmp_path, capsys, {"side_beam_wall_m": 0.008,
                                              "cross_beam_wall_m": 0.008,
                                              "mesh_time_limit_s": 20})
    assert "gmsh did not finish meshing the built-in frame within 20 s" in err
    assert "walls 8 / 8 mm" in err
