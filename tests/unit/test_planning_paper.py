"""The bogie-frame frequency-matching paper's worked example, on the paper's numbers only.

Every frequency below is one the paper prints: the first frame mode 43.829 Hz (AW0) and
46.158 Hz (AW3), the wheel diameter 0.84 m, the speed 100 km/h, the Eq. 11 factors
0.85 / 1.15, the Eq. 10 factors 0.7 / 1.414 and the Eq. 13 damping ratios 0.1 % / 5 % with
the 3 % threshold; the polygon frequencies (31.59, 42.10, 52.63 Hz) are recomputed from
Eq. 15. The paper's Table 2 (the other identified modes) is missing from its text.

What the text supports, and what it does not:

* reproduced: Eq. 15 at 100 km/h; the Eq. 13 band (0.8267–1.1975, printed rounded as
  0.82–1.20); at AW0 order 4 violates Eq. 11; at AW3 orders 4 and 5 violate Eq. 11 and
  order 3 is clear.
* **not reproducible — AW0, order 5 violates Eq. 11**: with the one AW0 mode the paper
  gives, 52.63 Hz lies above 1.15 × 43.829 = 50.40 Hz and order 5 *passes* Eq. 11 (margin
  +5.1 %). The paper's verdict needs a second frame mode below 52.63 / 0.85 = 61.9 Hz,
  which the text does not give; the verdict is therefore tested only as a labelled what-if.
* **not reproducible as cited — AW0, order 3 "does not satisfy Eq. (13)"**: the Eq. 13/14
  band (0.8267 < λ < 1.1975) holds λ = 31.58 / 43.829 = 0.72 outside, i.e. order 3 passes.
  The verdict coincides with Eq. 10 instead (31.58 Hz > 0.7 × 43.829 = 30.68 Hz, and at
  AW3 31.58 Hz < 0.7 × 46.158 = 32.31 Hz, matching the paper's "without interference") —
  a reading of the text, not something the paper states.
"""

from __future__ import annotations

import json
import math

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

AW0_HZ = 43.829  # paper: first frame mode, "Before Wheelset AW0"
AW3_HZ = 46.158  # paper: first frame mode, "Before Wheelset AW3"
D_M = 0.84  # paper: semi-worn wheel diameter
V_KMH = 100.0  # paper: the worked example's speed


def _eq15(order: int) -> float:
    return V_KMH * order / (3.6 * math.pi * D_M)


def _verdicts(mode_frequencies, criterion, orders=(3, 4, 5), speed=V_KMH):
    crit = builtin_criteria()[criterion]
    plan = FrequencyPlan((wheel_polygon(orders),),
                         (PlanCase("bogie frame", "", mode_frequencies, (crit,)),),
                         [speed], [D_M])
    result = plan.evaluate()
    return {int(plan.line_order[v.line_index]): v.passed for v in result.verdicts()}, result


def test_eq15_polygon_frequencies_at_100_kmh():
    f = wheel_polygon(range(3, 6)).frequencies_hz([V_KMH], [D_M])[:, 0, 0]
    # the paper prints 31.59, 42.10 and 52.63 Hz (Eq. 15 gives 31.578 for order 3)
    np.testing.assert_allclose(f, [31.59, 42.10, 52.63], atol=0.015)
    np.testing.assert_allclose(f, [_eq15(3), _eq15(4), _eq15(5)], rtol=1e-12)


def test_eq13_band_from_damping_and_threshold():
    band = avoid_band(0.001, 0.05, 0.03)
    assert round(band.lower_ratio, 4) == 0.8267
    assert round(band.upper_ratio, 4) == 1.1975
    # the paper's rounded Eq. 14 values (0.82, 1.20) lie just outside the computed band
    assert 0.82 < band.lower_ratio and band.upper_ratio < 1.20
    # eq14 criterion carries the computed, not the rounded, edges
    eq14 = builtin_criteria()["eq14"]
    assert eq14.lower_factor == pytest.approx(band.lower_ratio, abs=1e-12)
    assert eq14.upper_factor == pytest.approx(band.upper_ratio, abs=1e-12)


def test_eq11_band_edges_in_hz():
    eq11 = builtin_criteria()["eq11"]
    for f1 in (AW0_HZ, AW3_HZ):
        np.testing.assert_allclose(eq11.forbidden_band_hz(f1), [0.85 * f1, 1.15 * f1])


def test_aw0_order_4_violates_eq11_and_order_5_passes_with_the_papers_numbers():
    passed, result = _verdicts([AW0_HZ], "eq11")
    # the paper says orders 4 and 5 violate; with its one AW0 mode only order 4 does
    assert passed == {3: True, 4: False, 5: True}
    row = next(r for r in result.check_rows() if r["order"] == 5)
    assert row["margin_percent"] == pytest.approx(100 * (_eq15(5) / AW0_HZ - 1.15), abs=1e-9)
    assert 5.0 < row["margin_percent"] < 5.2


def test_what_if_a_second_mode_below_52_63_over_0_85_makes_order_5_violate():
    """WHAT-IF, not the paper's data: a hypothetical second frame mode (the paper's
    Table 2 is missing) just below / above 52.63 / 0.85 Hz, the limit that would explain
    the paper's AW0 order-5 verdict."""
    limit = _eq15(5) / 0.85
    passed, _ = _verdicts([AW0_HZ, 0.999 * limit], "eq11")
    assert passed == {3: True, 4: False, 5: False}
    passed, _ = _verdicts([AW0_HZ, 1.001 * limit], "eq11")
    assert passed == {3: True, 4: False, 5: True}


def test_aw0_order_3_passes_eq14_but_violates_eq10():
    # "does not satisfy Eq. (13)": the Eq. 13/14 band does not reproduce it...
    passed, _ = _verdicts([AW0_HZ], "eq14")
    assert passed[3] is True
    # ...Eq. 10 does (31.58 Hz > 0.7 × 43.829 Hz)
    passed, result = _verdicts([AW0_HZ], "eq10")
    assert passed[3] is False
    assert result.blocks[0].ratio[0, 0, 0, 0] == pytest.approx(_eq15(3) / AW0_HZ, rel=1e-12)
    assert _eq15(3) > 0.7 * AW0_HZ


def test_aw3_orders_4_5_violate_eq11_and_order_3_is_clear():
    passed, _ = _verdicts([AW3_HZ], "eq11")
    assert passed == {3: True, 4: False, 5: False}
    for criterion in ("eq10", "eq14"):
        passed, _ = _verdicts([AW3_HZ], criterion)
        assert passed[3] is True, criterion
    assert _eq15(3) < 0.7 * AW3_HZ


def test_quick_cli_reproduces_what_the_text_supports(tmp_path, capsys):
    out = tmp_path / "plan.json"
    with pytest.raises(SystemExit) as exit_info:
        main(["plan", "--mode", "43.829", "--speed", "100:120", "--orders", "1-5",
              "--diameter", "0.84", "--json", str(out)])
    assert exit_info.value.code == 0
    doc = json.loads(out.read_text())
    rows = [r for r in doc["checks"] if r["speed_kmh"] == 100.0 and r["criterion"] == "eq11"]
    assert len(rows) == 5  # one row per order at 100 km/h
    by = {r["order"]: r for r in rows}
    assert by[4]["passed"] is False
    assert by[5]["passed"] is True
    assert by[3]["frequency_hz"] == pytest.approx(_eq15(3), rel=1e-12)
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
