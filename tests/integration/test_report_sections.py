"""Report sections of every workflow, built from small real results, and ``--report`` on
every workflow command.

The figures are read back from the rendered HTML (their JSON specs) and compared with the
result objects, and where possible with an independent computation (the vehicle mode shape
on the wireframe from the rigid-body kinematics ``w = z − x·θ + y·φ``).
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

pytest.importorskip("plotly")

from railmodal.cli import cli
from railmodal.modal import Mode, ModeSet
from railmodal.report import Report, plotly_js
from railmodal.report.document import _Gallery, _Table
from railmodal.report.sections import (
    correlation_section,
    decay_section,
    drop_study_section,
    fem_section,
    oma_comparison_section,
    oma_section,
    plan_section,
    vehicle_modes_section,
    vehicle_wireframe,
)

_SPEC = re.compile(r'<script type="application/json" id="([^"]+)">(.*?)</script>', re.S)


def _render(report: Report, tmp_path, name: str = "report.html") -> tuple[str, dict]:
    """Render; return the page text and its figure specs by element id."""
    path = report.render(tmp_path / name)
    text = path.read_text("utf-8")
    assert text.count(plotly_js()) == 1
    return text, {ident: json.loads(body) for ident, body in _SPEC.findall(text)}


def _tables(report: Report) -> list:
    return [item.table for s in report.sections for item in s.items if isinstance(item, _Table)]


def _galleries(report: Report) -> list:
    return [item for s in report.sections for item in s.items if isinstance(item, _Gallery)]


def _traces(spec: dict, role: str) -> list[dict]:
    return [t for t in spec["data"] if (t.get("meta") or {}).get("role") == role]


def _titled(specs: dict, start: str) -> list[dict]:
    return [s for s in specs.values()
            if s.get("layout", {}).get("title", {}).get("text", "").startswith(start)]


# -- fixtures: small real results ----------------------------------------------------------
@pytest.fixture(scope="module")
def vehicle():
    from railmodal.vehicle.model import build_vehicle_model
    from railmodal.vehicle.modes import vehicle_modes
    from railmodal.vehicle.presets import load_preset

    model = build_vehicle_model(load_preset("metro"))
    return model, vehicle_modes(model)


@pytest.fixture(scope="module")
def oma_results():
    from railmodal.oma.analysis import OmaSettings, operational_modal_analysis
    from railmodal.oma.synthetic import AmbientSettings, ambient_accelerations, bogie_frame_model

    settings = AmbientSettings(duration_s=12.0, sample_rate_hz=400.0)
    out = {}
    for name, seed, method in (("AW0", 21, "polymax"), ("AW3", 5, "ssi")):
        record = ambient_accelerations(bogie_frame_model(6, rng=0), settings, rng=seed)
        out[name] = operational_modal_analysis(record, settings=OmaSettings(
            method=method, fmin_hz=30.0, fmax_hz=130.0, max_order=20))
    return out


def _block_config(tmp_path):
    from railmodal.fem.mesh import box_mesh, write_mesh

    mesh = box_mesh((0.4, 0.4, 0.2), (2, 2, 1), "hexahedron20", origin_m=(-0.2, -0.2, 0))
    write_mesh(mesh, tmp_path / "block.inp")
    cfg = {
        "mesh": "block.inp",
        "material": {"youngs_modulus_pa": 2e11, "poisson_ratio": 0.3, "density_kg_m3": 7800},
        "springs": [{"name": "seat", "select": {"box": [[-1, -1, -1e-9], [1, 1, 1e-9]]},
                     "stiffness_by_load_n_per_m": {"AW0": [2e5, 3e5, 1e6],
                                                   "AW3": [2e5, 3e5, 4e6]}}],
        "masses": [{"mass_kg": 100, "inertia_kg_m2": [4, 6, 5], "position_m": [0, 0, 0.5],
                    "attach": {"box": [[-1, -1, 0.2 - 1e-9], [1, 1, 0.2 + 1e-9]]}}],
        "sensors": [{"name": "S01", "position_m": [0.2, 0.2, 0.2], "directions": ["x", "z"]}],
        "n_modes": 3,
    }
    path = tmp_path / "block.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path, cfg


@pytest.fixture(scope="module")
def fe(tmp_path_factory):
    from railmodal.fem.analysis import compare_states, solve_state
    from railmodal.fem.config import FEConfig
    from railmodal.io.fe_config import build_fe_model

    folder = tmp_path_factory.mktemp("fe")
    _, cfg = _block_config(folder)
    model = build_fe_model(FEConfig.model_validate(cfg), base_dir=folder)
    return (model, compare_states(model, n_modes=3),
            [solve_state(model, "free", n_modes=3),
             solve_state(model, "constrained", load="AW3", n_modes=3)])


def _quick_plan():
    from railmodal.planning import FrequencyPlan, PlanCase, builtin_criteria, wheel_polygon

    crit = builtin_criteria()
    return FrequencyPlan(
        (wheel_polygon((1, 2, 3, 4, 5)),),
        (PlanCase("frame", "AW0", np.array([43.829, 64.44]),
                  tuple(crit[c] for c in ("eq10", "eq11", "eq14"))),
         PlanCase("frame", "AW3", np.array([46.158, 84.0]), (crit["eq10"],))),
        np.arange(100.0, 121.0), np.array([0.77, 0.84]),
    ).evaluate()


# -- section builders ----------------------------------------------------------------------
def test_vehicle_modes_section(vehicle, tmp_path):
    model, modes = vehicle
    report = vehicle_modes_section(Report("vehicle"), model, modes)
    _, specs = _render(report, tmp_path)
    damped = modes.damped
    (mode_rows,) = _tables(report)
    np.testing.assert_array_equal([r["frequency_hz"] for r in mode_rows.rows],
                                  damped.frequencies_hz)
    assert [r["label"] for r in mode_rows.rows] == [m.label for m in damped]
    assert [r["overdamped"] for r in mode_rows.rows] == [m.overdamped for m in damped]

    oscillating = [m for m in damped if not m.overdamped]
    (gallery,) = _galleries(report)
    assert len(gallery.figures) == len(oscillating) > 6
    figures = [specs[k] for k in sorted(k for k in specs if re.search(r"-g\d+$", k))]
    figures.sort(key=lambda f: int(f["layout"]["title"]["text"].split(":")[0].split()[1]))
    wireframe, points = vehicle_wireframe(model)
    names = list(model.dof_names)
    for mode, fig in zip(oscillating, figures, strict=True):
        assert len(fig["frames"]) == fig["layout"]["meta"]["n_frames"] >= 12
        # independent kinematics: w = z − x·θ + y·φ of the node's body at its point
        w = np.array([mode.shape[names.index(f"{b}.bounce")]
                      - x * mode.shape[names.index(f"{b}.pitch")]
                      + y * mode.shape[names.index(f"{b}.roll")] for b, x, y in points])
        scale = fig["layout"]["meta"]["scale"]
        frame0 = np.array(fig["frames"][0]["data"][1]["z"])
        drawn = (frame0 - wireframe.coordinates_m[:, 2]) / scale
        np.testing.assert_allclose(drawn, w.real, atol=2e-5 * np.abs(w).max())
        # x and y do not move (the model is vertical-only)
        np.testing.assert_allclose(fig["frames"][3]["data"][1]["x"],
                                   wireframe.coordinates_m[:, 0], atol=1e-9)
    automac = _titled(specs, "AutoMAC")[0]["data"][0]["z"]
    np.testing.assert_allclose(automac, damped.mac(), atol=1e-12)


def test_vehicle_without_equipment_has_no_equipment_box(tmp_path):
    from railmodal.vehicle.model import build_vehicle_model
    from railmodal.vehicle.modes import vehicle_modes
    from railmodal.vehicle.params import VehicleParameters
    from railmodal.vehicle.presets import preset_data

    data = preset_data("metro")
    data["equipment"] = None
    model = build_vehicle_model(VehicleParameters.model_validate(data))
    wireframe, points = vehicle_wireframe(model)
    assert model.n_dof == 9 and {b for b, _, _ in points} == {"carbody", "front_bogie",
                                                              "rear_bogie"}
    # carbody box 8 + per bogie 4 corners, 2 seats and 2 air-spring tops
    assert len(wireframe.node_names) == 8 + 2 * 8
    report = vehicle_modes_section(Report("no equipment"), model, vehicle_modes(model))
    (gallery,) = _galleries(report)
    assert len(gallery.figures) == sum(not m.overdamped for m in vehicle_modes(model).damped)
    _render(report, tmp_path)


def test_drop_study_section(vehicle, tmp_path):
    from railmodal.vehicle.drop_analysis import drop_study
    from railmodal.vehicle.droptest import DropSettings, resolve_conditions

    model, _ = vehicle
    study = drop_study(model, resolve_conditions("a,c"), DropSettings(duration_s=4.0))
    report = drop_study_section(Report("drop"), study)
    _, specs = _render(report, tmp_path)
    assert [s.title.split(":")[0] for s in report.sections] == [
        "Drop tests", "Drop test (a)", "Drop test (c)"]
    summary = _tables(report)[0]
    for analysis in study.conditions:
        name = analysis.condition.name
        for row in analysis.identified:
            (target,) = [r for r in summary.rows
                         if (r["label"], r["method"]) == (row.label, row.method)]
            assert target["theory"] == row.theoretical_damped_frequency_hz
            assert target[f"f_{name}"] == row.identified_damped_frequency_hz
            assert target[f"e_{name}"] == row.error_percent
        energy = _titled(specs, f"Condition ({name}): modal energy")[0]
        assert [t["name"] for t in energy["data"]] == list(analysis.energy.labels)
        t = np.array(energy["data"][0]["x"])
        assert t[-1] <= analysis.energy.time_s[0] + 3.0 and len(t) <= 600
        k = np.searchsorted(analysis.energy.time_s, t[5])
        np.testing.assert_allclose([tr["y"][5] for tr in energy["data"]],
                                   analysis.energy.ratio[:, k])
        spectrum = _titled(specs, f"Condition ({name}): free-decay spectrum")[0]
        np.testing.assert_allclose(_traces(spectrum, "peaks")[0]["x"],
                                   analysis.spectrum_peaks.frequency_hz)
        np.testing.assert_allclose(_traces(spectrum, "era")[0]["x"],
                                   [m.damped_frequency_hz for m in analysis.era_modes])
    identification = [t for t in _tables(report) if t.caption == "Identification"]
    assert [len(t.rows) for t in identification] == [len(a.identified) for a in study.conditions]


def test_decay_section(tmp_path):
    from railmodal.identify.free_decay import identify_free_decay

    rate, t = 200.0, np.arange(1600) / 200.0
    zeta, fd = 0.03, 4.0
    sigma = zeta * 2 * math.pi * fd / math.sqrt(1 - zeta**2)
    data = np.vstack([np.exp(-sigma * t) * np.cos(2 * math.pi * fd * t + p) for p in (0, 1)])
    result = identify_free_decay(data, sample_rate_hz=rate, fmin_hz=0.5, fmax_hz=20.0)
    report = decay_section(Report("decay"), result, source="test")
    _, specs = _render(report, tmp_path)
    (spectrum,) = specs.values()
    era = _traces(spectrum, "era")[0]["x"]
    assert abs(era[0] - fd) < 1e-3 * fd
    (rows,) = _tables(report)
    assert len(rows.rows) == len(result.modes_table())


def test_fem_section(fe, tmp_path):
    model, comparison, results = fe
    report = fem_section(Report("fe"), comparison, results, model)
    _, specs = _render(report, tmp_path)
    frame, free, constrained = _tables(report)
    # the frame table shows, per free mode, the tracked shape in every state
    np.testing.assert_array_equal([r["free"] for r in frame.rows],
                                  comparison.frequencies_hz["free"][:comparison.n_free])
    for load in ("AW0", "AW3"):
        np.testing.assert_array_equal(
            [r[f"con {load}"] for r in frame.rows],
            comparison.shape_frequencies(f"constrained {load}"))
    # the stage shifts are read off the path, and each frame row names its sensitivities
    np.testing.assert_allclose([r["dspr"] for r in frame.rows],
                               comparison.contributions("AW3")["springs"])
    assert all(isinstance(r["sens"], str) and r["sens"] for r in frame.rows)
    assert any("RBE3" in getattr(item, "text", "") for item in report.sections[-1].items)
    np.testing.assert_array_equal([r["frequency_hz"] for r in free.rows],
                                  results[0].frequencies_hz)
    np.testing.assert_array_equal([r["frequency_hz"] for r in constrained.rows],
                                  results[1].frequencies_hz)
    np.testing.assert_array_equal([r["m_z"] for r in constrained.rows],
                                  results[1].effective_mass[:, 2])
    (gallery,) = _galleries(report)
    assert len(gallery.figures) == 3
    surface = gallery.figures[0]["data"][0]
    # a 2 × 2 × 1 block: 16 surface quads, 32 triangles on the 18 corner nodes, and the
    # triangles cover the box surface 2·0.4·0.4 + 4·0.4·0.2 = 0.64 m² once
    assert len(surface["i"]) == 32 and len(surface["x"]) == 18
    xyz = model.mesh.points[np.unique(model.mesh.cells[:, :8])]
    assert len(xyz) == 18
    from railmodal.report.sections import fe_surface

    _, corners, tri = fe_surface(model)
    a, b, c = (corners[tri[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    assert area == pytest.approx(0.64, rel=1e-12)
    assert all(re.search(r"-g\d+$", k) or k.endswith("-spec") for k in specs)


def test_oma_section(oma_results, tmp_path):
    result = oma_results["AW0"]
    report = oma_section(Report("oma"), result)
    _, specs = _render(report, tmp_path)
    (diagram,) = [s for s in specs.values() if s.get("railmodal", {}).get("kind")
                  == "stabilization"]
    poles = _traces(diagram, "poles")
    assert sum(len(t["x"]) for t in poles) == result.diagram.status.size
    index = sorted(c[0] for t in poles for c in t["customdata"])
    assert index == list(range(result.diagram.status.size))
    np.testing.assert_allclose(diagram["railmodal"]["poles"]["frequency_hz"],
                               result.diagram.poles.frequencies_hz)
    assert diagram["layout"]["xaxis"]["range"] == [30.0, 130.0]
    picked = diagram["railmodal"]["preselected"]
    assert len(picked) == len(result.modes) == 6
    for index, mode in zip(sorted(picked, key=lambda i: diagram["railmodal"]["poles"]
                                  ["frequency_hz"][i]), result.modes, strict=True):
        assert index in result.selection.modes[list(result.modes).index(mode)].members
    spectrum = next(t for t in diagram["data"] if (t.get("meta") or {}).get("role")
                    == "spectrum")
    np.testing.assert_allclose(spectrum["y"], result.diagram.spectrum)
    (modes,) = _tables(report)
    np.testing.assert_array_equal([r["frequency_hz"] for r in modes.rows],
                                  result.modes.frequencies_hz)
    np.testing.assert_array_equal([r["mpc"] for r in modes.rows],
                                  [m.extra["mpc"] for m in result.modes])


def test_oma_section_with_a_sensor_wireframe(oma_results, tmp_path):
    from railmodal.report import Wireframe

    result = oma_results["AW0"]
    n = len(result.modes.coordinates)
    frame = Wireframe(tuple(f"N{i}" for i in range(n)),
                      np.column_stack([np.arange(n), np.zeros(n), np.zeros(n)]),
                      tuple((i, i + 1) for i in range(n - 1)))
    report = oma_section(Report("oma"), result, wireframe=frame,
                         coordinate_dofs=[(f"N{i}", "+z") for i in range(n)])
    (gallery,) = _galleries(report)
    assert len(gallery.figures) == len(result.modes)
    _render(report, tmp_path)


def test_oma_comparison_section(oma_results, tmp_path):
    from railmodal.oma.compare import pair_modes

    report = oma_comparison_section(Report("cmp"), oma_results)
    _, specs = _render(report, tmp_path)
    (rows,) = _tables(report)
    a, b = oma_results["AW0"].modes, oma_results["AW3"].modes
    pairs = {p.index_a: p for p in pair_modes(a, b)}
    assert len(pairs) >= 3
    header = {h: k for k, h in rows.columns}
    for i, row in enumerate(rows.rows):
        if i in pairs:
            assert row[header["Δf AW3 [%]"]] == pytest.approx(
                pairs[i].frequency_change_percent)
    (mac,) = specs.values()
    np.testing.assert_allclose(mac["data"][0]["z"], a.mac(b))


def test_correlation_section(oma_results, tmp_path):
    from railmodal.correlate import correlate_modes

    test_modes = oma_results["AW0"].modes
    fe_modes = ModeSet(tuple(Mode(1.02 * m.frequency_hz, 0.0, m.shape.real, label=f"FE{i}")
                             for i, m in enumerate(oma_results["AW3"].modes)),
                       oma_results["AW3"].modes.coordinates, source="FE")
    correlations = {"free": correlate_modes(test_modes, fe_modes),
                    "constrained AW0": correlate_modes(test_modes, test_modes)}
    report = correlation_section(Report("corr"), correlations)
    _, specs = _render(report, tmp_path)
    summary, free, constrained = _tables(report)
    assert [r["state"] for r in summary.rows] == ["free", "constrained AW0"]
    assert summary.rows[1]["max"] == pytest.approx(0.0, abs=1e-12)
    assert list(free.rows) == correlations["free"].table_rows()
    assert [r["deviation_percent"] for r in constrained.rows] == [0.0] * len(test_modes)
    macs = _titled(specs, "MAC test × FE")
    assert len(macs) == 2
    np.testing.assert_allclose(macs[0]["data"][0]["z"], correlations["free"].mac)
    comac = _titled(specs, "CoMAC per coordinate (free)")[0]["data"][0]
    np.testing.assert_allclose(comac["y"], correlations["free"].comac)
    assert comac["x"] == list(correlations["free"].common_coordinates)


def test_plan_section(tmp_path):
    result = _quick_plan()
    assert len(result.conflicts) > 0
    report = plan_section(Report("plan"), result)
    _, specs = _render(report, tmp_path)
    charts = _titled(specs, "Campbell chart")
    assert len(charts) == len(result.plan.cases)
    for chart, case in zip(charts, result.plan.cases, strict=True):
        lines = _traces(chart, "mode")
        np.testing.assert_array_equal([t["y"][0] for t in lines], case.frequencies_hz)
        crit = case.criteria[0]
        bands = _traces(chart, "band")
        np.testing.assert_allclose([max(t["y"]) for t in bands],
                                   crit.upper_factor * case.frequencies_hz)
        speeds = np.array(_traces(chart, "excitation")[0]["x"])
        order1 = np.array(_traces(chart, "excitation")[0]["y"])
        # wheel-polygon order 1 at D = 0.84 m: f = v / (π D)
        np.testing.assert_allclose(order1, speeds / 3.6 / (math.pi * 0.84), rtol=1e-12)
    n_conflicts_drawn = sum(len(t["x"]) for c in charts for t in _traces(c, "conflicts"))
    largest = int(np.argmax(result.plan.diameters_m))
    expected = sum(
        1 for k in range(len(result.conflicts))
        if result.conflicts.diameter_index[k] == largest
        and result.conflicts.criterion_index[k] == 0
    )
    assert n_conflicts_drawn == expected > 0
    verdicts, conflicts = _tables(report)
    assert len(verdicts.rows) == len(result.verdicts())
    assert [r["verdict"] == "pass" for r in verdicts.rows] == [v.passed
                                                               for v in result.verdicts()]
    assert len(conflicts.rows) == len(result.conflicts)


# -- --report on the CLI -------------------------------------------------------------------
def _invoke_report(args, path):
    result = CliRunner().invoke(cli, [*args, "--report", str(path)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    text = path.read_text("utf-8")
    assert text.count(plotly_js()) == 1
    return text


def test_cli_vehicle_reports(tmp_path):
    text = _invoke_report(["vehicle", "modes", "--preset", "metro"], tmp_path / "m.html")
    assert "Vehicle system modes" in text and "AutoMAC" in text
    text = _invoke_report(["vehicle", "droptest", "--preset", "metro", "--condition", "a",
                           "--duration", "4"], tmp_path / "d.html")
    assert "Drop test (a)" in text and "wilson-theta" in text


def test_cli_identify_decay_report(tmp_path):
    t = np.arange(1600) / 200.0
    data = np.vstack([np.exp(-0.5 * t) * np.cos(2 * math.pi * 4.0 * t + p) for p in (0, 1)])
    np.savez(tmp_path / "drop.npz", data=data, fs=200.0, channels=np.array(["a", "b"]))
    text = _invoke_report(["identify", "decay", str(tmp_path / "drop.npz")],
                          tmp_path / "r.html")
    assert "Free-decay identification" in text


def test_cli_oma_report(tmp_path):
    from railmodal.oma.synthetic import AmbientSettings, ambient_accelerations, bogie_frame_model

    record = ambient_accelerations(bogie_frame_model(6, rng=0),
                                   AmbientSettings(duration_s=10.0, sample_rate_hz=400.0), rng=3)
    np.savez(tmp_path / "r.npz", data=record.data, fs=record.sample_rate_hz)
    text = _invoke_report(["oma", str(tmp_path / "r.npz"), "--fmin", "30", "--fmax", "130",
                           "--max-order", "16", "--json", str(tmp_path / "a.json")],
                          tmp_path / "oma.html")
    assert '"kind":"stabilization"' in text and "Picked poles" in text
    text = _invoke_report(["oma", "compare", str(tmp_path / "a.json"), str(tmp_path / "a.json"),
                           "--names", "AW0,AW3"], tmp_path / "compare.html")
    assert "Modes of AW0 across conditions" in text and "MAC AW0 × AW3" in text


def test_cli_fem_modes_report(tmp_path):
    path, _ = _block_config(tmp_path)
    text = _invoke_report(["fem", "modes", str(path), "--state", "free"], tmp_path / "f.html")
    assert '"type":"mesh3d"' in text and "effective masses" in text


def test_cli_fem_frame_report(tmp_path):
    pytest.importorskip("gmsh")
    cfg = yaml.safe_load(CliRunner().invoke(cli, ["fem", "template"]).output)
    cfg["frame"].update(mesh_size_m=0.16, joint_mesh_size_m=0.09, element_order=1)
    cfg["n_modes"] = 2
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(cfg))
    text = _invoke_report(["fem", "frame", "--config", str(tmp_path / "f.yaml")],
                          tmp_path / "frame.html")
    assert "constrained AW3 (Hz)" in text and '"type":"mesh3d"' in text


def test_cli_plan_and_correlate_reports(tmp_path):
    text = _invoke_report(["plan", "--mode", "43.829", "--mode", "64.44", "--speed", "100:120",
                           "--orders", "1-5"], tmp_path / "p.html")
    assert "Campbell chart" in text and "verdict-" in text
    shapes = np.eye(3)
    for name, scale in (("test", 1.0), ("fe", 1.05)):
        modes = ModeSet(tuple(Mode(scale * f, 0.01, shapes[i]) for i, f in
                              enumerate((40.0, 60.0, 80.0))), ("a", "b", "c"), source=name)
        (tmp_path / f"{name}.json").write_text(json.dumps(modes.to_dict()))
    text = _invoke_report(["correlate", str(tmp_path / "test.json"), str(tmp_path / "fe.json")],
                          tmp_path / "c.html")
    assert "MAC test × FE (fe)" in text and "CoMAC" in text


def test_plan_section_at_one_speed(tmp_path):
    from dataclasses import replace

    plan = _quick_plan().plan
    result = replace(plan, speeds_kmh=np.array([110.0]), diameters_m=np.array([0.84]))
    result = result.evaluate()
    report = plan_section(Report("plan"), result)
    _, specs = _render(report, tmp_path)
    chart = _titled(specs, "Campbell chart")[0]
    speeds = _traces(chart, "excitation")[0]["x"]
    assert speeds[0] == 0.0 and 110.0 in speeds and speeds[-1] == 110.0
    assert [s["x0"] for s in chart["layout"]["shapes"] if s.get("type") == "rect"] == [109.5]
