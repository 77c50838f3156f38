"""The main job end to end (quick form): every stage runs and its numbers hold together.

The synthetic recordings come from a "true" frame that is not the FE model (thinner
walls, stiffer rubber, larger air springs, a mis-placed sensor, noise): PolyMAX must give
the true frame's frequencies back, and the test–FE correlation must show a genuine,
non-zero constrained deviation and a large free one.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from railmodal.cli import main
from railmodal.demo import ACCELEROMETERS, CONDITIONS, run_demo

# the quick demo tracks the FE model and the true frame along their boundary-condition
# paths (two state comparisons); with other jobs on the 2 cores it can exceed 600 s
pytestmark = pytest.mark.timeout(1500)


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    return run_demo(out, quick=True, report_html=True)


def test_outputs_written(demo):
    names = {p.relative_to(demo.out_dir).as_posix() for p in demo.files}
    for required in (
        "vehicle/modes.json",
        "vehicle/droptest.json",
        "vehicle/table3_identification.csv",
        "fem/free.json",
        "oma/conditions.csv",
        "correlation/free.json",
        "plan/plan.json",
        "plan/campbell.png",
        "summary.json",
    ):
        assert required in names
    for path in demo.files:
        assert path.exists() and path.stat().st_size > 0, path
    assert not list(demo.out_dir.rglob("*.tmp"))


def test_report_is_one_offline_file(demo):
    from railmodal.report.document import plotly_js

    html = demo.report_path.read_text(encoding="utf-8")
    assert demo.report_path.name == "report.html"
    assert html.count(plotly_js()) == 1
    for heading in (
        "Vehicle system modes",
        "Drop test (a)",
        "Finite-element modes",
        "Operational modal analysis",
        "Test–FE correlation",
        "Frequency plan",
    ):
        assert heading in html, heading
    from html.parser import HTMLParser

    class Links(HTMLParser):
        def __init__(self):
            super().__init__()
            self.found: list[str] = []

        def handle_starttag(self, tag, attrs):
            self.found += [v for k, v in attrs if k in ("src", "href") and v]

    parser = Links()
    parser.feed(html)
    external = [v for v in parser.found if v.startswith(("http:", "https:", "//"))]
    assert not external, external[:3]


def test_polymax_recovers_the_true_modes_it_was_generated_from(demo):
    for name in CONDITIONS:
        slug = name.replace(" ", "_")
        doc = json.loads((demo.out_dir / f"oma/{slug}.json").read_text())
        found = np.array([m["frequency_hz"] for m in doc["modes"]])
        assert doc["channels"] == list(ACCELEROMETERS)
        load = name.split()[0]
        truth = json.loads(
            (demo.out_dir / f"true_system/frame_modes_constrained_{load}.json").read_text()
        )
        in_band = [m["frequency_hz"] for m in truth["modes"] if 20 <= m["frequency_hz"] <= 118]
        for f in in_band[:4]:
            assert np.min(np.abs(found / f - 1)) < 0.01, (name, f, found)


def test_true_system_differs_from_the_fe_model(demo):
    differences = demo.summary["true_system"]["differences"]
    assert {d["what"] for d in differences} >= {
        "side_beam_wall_m",
        "rubber dynamic_ratio",
        "S05 position",
    }
    assert all(d["model"] != d["true"] for d in differences)
    for load in ("AW0", "AW3"):
        fe = json.loads((demo.out_dir / f"fem/frame_modes_constrained_{load}.json").read_text())
        true = json.loads(
            (demo.out_dir / f"true_system/frame_modes_constrained_{load}.json").read_text()
        )
        f_fe = np.array([m["frequency_hz"] for m in fe["modes"]][:4])
        f_true = np.array([m["frequency_hz"] for m in true["modes"]][:4])
        assert np.max(np.abs(f_true / f_fe - 1)) > 0.005, load
    from railmodal.demo import MISPLACED_SENSOR, _fe_config

    model_cfg, true_cfg = _fe_config(True), _fe_config(True, true_system=True)
    name, position = MISPLACED_SENSOR
    at = {s.name: s.position_m for s in model_cfg.sensors}
    assert tuple(at[name]) != tuple(position)
    assert tuple({s.name: s.position_m for s in true_cfg.sensors}[name]) == tuple(position)
    assert true_cfg.frame.side_beam_wall_m < model_cfg.frame.side_beam_wall_m


def _frame_list(path):
    doc = json.loads(path.read_text())
    keys = sorted(doc["modes"][0]["shape"]) if doc["modes"] else []
    freqs = np.array([m["frequency_hz"] for m in doc["modes"]])
    shapes = np.array([[m["shape"][k][0] for k in keys] for m in doc["modes"]]).T
    return freqs, shapes


def test_the_same_frame_modes_are_listed_at_aw0_and_aw3(demo):
    # the frame modes of both frames are the same physical modes at both loads: the
    # first one keeps its shape at the sensors (MAC on the sensor shapes, independent of
    # the tracking's own frame-DOF MAC) and moves up by a few per cent, as load stiffens
    # the springs (paper: 43.829 -> 46.158 Hz, +5.3 %); the true frame's torsion mixes with
    # a gearbox mode at AW3 and was dropped by the 50 % kinetic-energy rule, its AW3 list
    # then started at the second torsion mode (+30 %)
    for folder in ("fem", "true_system"):
        f0, s0 = _frame_list(demo.out_dir / f"{folder}/frame_modes_constrained_AW0.json")
        f3, s3 = _frame_list(demo.out_dir / f"{folder}/frame_modes_constrained_AW3.json")
        assert len(f3) == len(f0), (folder, f0, f3)
        assert 1.0 < f3[0] / f0[0] < 1.08, (folder, f0[:3], f3[:3])
        mac = (s0[:, 0] @ s3[:, 0]) ** 2 / ((s0[:, 0] @ s0[:, 0]) * (s3[:, 0] @ s3[:, 0]))
        assert mac > 0.8, (folder, mac)


def test_correlation_free_versus_constrained(demo):
    summary = demo.summary["correlation"]
    # a genuine model error: neither zero (as when the model is compared with itself) nor
    # as large as the free model's
    assert 0.3 < summary["constrained AW0"]["mean_abs_deviation_percent"] < 10.0
    assert summary["free"]["mean_abs_deviation_percent"] > 5.0
    assert "side_beam_wall_m" in demo.summary["correlation_cause"]


def test_drop_identification_and_plan(demo):
    vehicle = demo.summary["vehicle"]
    assert vehicle["drop_worst_era_error_percent"] < 0.5
    assert vehicle["dominant_after_drop_a"] == "carbody bounce"
    plan = json.loads((demo.out_dir / "plan/plan.json").read_text())
    row = plan["checks"][0]
    assert set(row) >= {
        "excitation",
        "order",
        "speed_kmh",
        "diameter_m",
        "frequency_hz",
        "component",
        "mode_frequency_hz",
        "criterion",
        "ratio",
        "passed",
        "margin_percent",
    }
    assert {c["speed_kmh"] for c in plan["checks"]} <= set(np.linspace(100, 120, 41).tolist())


def test_demo_cli_bad_output_folder(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(SystemExit) as exit_info:
        main(["--quiet", "demo", "--quick", "--no-report", "--out", str(blocker / "sub")])
    assert exit_info.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
