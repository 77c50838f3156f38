"""Campbell chart: the drawn conflict segments are the plan's conflicts."""

from __future__ import annotations

import numpy as np

from railmodal.planning import FrequencyPlan, PlanCase, builtin_criteria, wheel_polygon
from railmodal.plots.planning import campbell_figure, save_campbell_chart


def _result():
    crit = builtin_criteria()
    plan = FrequencyPlan(
        (wheel_polygon(range(1, 6)),),
        (PlanCase("frame", "AW0", [43.829, 61.0], (crit["eq11"], crit["eq10"])),
         PlanCase("frame", "AW3", [46.158], (crit["eq11"],))),
        np.arange(100.0, 121.0), [0.80, 0.84],
    )
    return plan.evaluate()


def test_conflict_segments_match_conflicts():
    result = _result()
    fig = campbell_figure(result, criterion="eq11", diameter_m=0.84)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 2
    c = result.conflicts
    for case_index, ax in enumerate(axes):
        red = [line for line in ax.get_lines() if line.get_color() == "red"]
        expected = np.count_nonzero((c.case_index == case_index) & (c.criterion_index == 0)
                                    & (c.diameter_index == 1))
        assert len(red) == expected > 0
        for line in red:
            x, y = line.get_data()
            assert 100.0 <= min(x) <= max(x) <= 120.0
            # segments lie on a polygon line through the origin: y/x is an order's slope
            slope = y[0] / x[0]
            orders = slope * 3.6 * np.pi * 0.84
            assert abs(orders - round(orders)) < 1e-9


def test_png_written_atomically(tmp_path):
    out = tmp_path / "sub" / "chart.png"
    save_campbell_chart(_result(), out)
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert [p.name for p in out.parent.iterdir()] == ["chart.png"]
