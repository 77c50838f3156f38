"""The bogie-frame frequency-matching paper's worked example (REFERENCES.md §6).

Truth: the paper's printed numbers — Eq. 15 frequencies at 100 km/h and D = 0.84 m,
the Eq. 13 band for ζ = 0.1 % / 5 % and a 3 % threshold, and its verdicts for the first
frame mode at AW0 (43.829 Hz) and AW3 (46.158 Hz).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from railmodal.cli import main
from railmodal.planning import (
    FrequencyPlan,
    PlanCase,
    avoid_band,
    builtin_criteria,
    wheel_polygon,
)

AW0_HZ = 43.829
AW3_HZ = 46.158


def _verdicts(mode_frequencies, criterion, orders=(3, 4, 5), speed=100.0):
    crit = builtin_criteria()[criterion]
    plan = FrequencyPlan((wheel_polygon(orders),),
                         (PlanCase("bogie frame", "", mode_frequencies, (crit,)),),
                         [speed], [0.84])
    result = plan.evaluate()
    return {int(plan.line_order[v.line_index]): v.passed for v in result.verdicts()}, result


def test_eq15_polygon_frequencies_at_100_kmh():
    f = wheel_polygon(range(1, 6)).frequencies_hz([100.0], [0.84])[:, 0, 0]
    np.testing.assert_allclose(np.round(f, 2), [10.53, 21.05, 31.58, 42.10, 52.63])


def test_eq13_band_from_damping_and_threshold():
    band = avoid_band(0.001, 0.05, 0.03)
    assert round(band.lower_ratio, 4) == 0.8267
    assert round(band.upper_ratio, 4) == 1.1975
    # the paper's rounded Eq. 14 values lie just outside the computed band
    assert 0.82 < band.lower_ratio and band.upper_ratio < 1.20
    # eq14 criterion carries the computed, not the rounded, edges
    eq14 = builtin_criteria()["eq14"]
    assert eq14.lower_factor == pytest.approx(band.lower_ratio, abs=1e-12)
    assert eq14.upper_factor == pytest.approx(band.upper_ratio, abs=1e-12)


def test_eq11_band_edges_in_hz():
    eq11 = builtin_criteria()["eq11"]
    np.testing.assert_allclose(np.round(eq11.forbidden_band_hz(AW0_HZ), 2), [37.25, 50.40])
    np.testing.assert_allclose(np.round(eq11.forbidden_band_hz(AW3_HZ), 2), [39.23, 53.08])


def test_aw0_orders_4_and_5_violate_eq11_when_second_mode_below_61_9():
    passed, _ = _verdicts([AW0_HZ, 61.0], "eq11")
    assert passed == {3: True, 4: False, 5: False}
    # 52.63 / 0.85 = 61.92 Hz: a second mode above that frees order 5
    passed, _ = _verdicts([AW0_HZ, 62.0], "eq11")
    assert passed == {3: True, 4: False, 5: True}
    passed, _ = _verdicts([AW0_HZ, 61.9], "eq11")
    assert passed[5] is False


def test_aw0_order_3_violates_eq10():
    passed, result = _verdicts([AW0_HZ], "eq10")
    assert passed[3] is False  # 31.58 > 0.7 × 43.829 = 30.68 Hz
    block = result.blocks[0]
    assert block.ratio[0, 0, 0, 0] == pytest.approx(31.578 / AW0_HZ, rel=1e-4)
    assert 0.7 * AW0_HZ == pytest.approx(30.68, abs=0.005)


def test_aw3_orders_4_5_violate_eq11_and_order_3_passes_eq10():
    passed, _ = _verdicts([AW3_HZ], "eq11")
    assert passed == {3: True, 4: False, 5: False}
    passed, _ = _verdicts([AW3_HZ], "eq10")
    assert passed[3] is True  # 31.58 < 0.7 × 46.158 = 32.31 Hz
    assert 0.7 * AW3_HZ == pytest.approx(32.31, abs=0.005)


def test_quick_cli_reproduces_the_paper(tmp_path, capsys):
    out = tmp_path / "plan.json"
    with pytest.raises(SystemExit) as exit_info:
        main(["plan", "--mode", "43.829", "--mode", "61.0", "--speed", "100:120",
              "--orders", "1-5", "--diameter", "0.84", "--json", str(out)])
    assert exit_info.value.code == 0
    doc = json.loads(out.read_text())
    rows = [r for r in doc["checks"] if r["speed_kmh"] == 100.0 and r["criterion"] == "eq11"]
    # one row per order × mode at 100 km/h
    assert len(rows) == 5 * 2
    by = {(r["order"], r["mode_frequency_hz"]): r for r in rows}
    assert by[(4, 43.829)]["passed"] is False
    assert by[(5, 61.0)]["passed"] is False
    assert by[(5, 43.829)]["passed"] is True
    assert by[(3, 43.829)]["frequency_hz"] == pytest.approx(31.578, abs=5e-4)
    keys = {"excitation", "order", "speed_kmh", "diameter_m", "frequency_hz", "component",
            "mode_frequency_hz", "criterion", "ratio", "passed", "margin_percent"}
    assert keys <= set(rows[0])
    assert doc["conflicts"]


def test_paper_plan_file_side_by_side(capsys):
    from importlib import resources

    path = resources.files("railmodal") / "data" / "plans" / "paper_bogie_frame.yaml"
    with pytest.raises(SystemExit) as exit_info:
        main(["plan", str(path), "--speed", "100"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    assert "AW0" in text and "AW3" in text
