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


def test_png_and_report_charts_share_the_speed_axis():
    """The PNG and the HTML Campbell chart span the same speeds (both from campbell_data)."""
    from railmodal.report import Report
    from railmodal.report.sections import plan_section

    result = _result()
    report = plan_section(Report("plan"), result, criterion="eq11", diameter_m=0.84)
    charts = [item.figure for section in report.sections for item in section.items
              if hasattr(item, "figure")]
    fig = campbell_figure(result, criterion="eq11", diameter_m=0.84)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(charts) == len(axes) == 2
    for chart, ax in zip(charts, axes, strict=True):
        html_speeds = [x for trace in chart["data"] if trace.get("mode") == "lines"
                       for x in trace["x"] if x is not None]
        # order lines (not the axhline mode lines, drawn in axes coordinates 0..1)
        png_speeds = [x for line in ax.get_lines() if len(line.get_xdata()) > 2
                      for x in line.get_xdata()]
        # the plan's grid is 100..120 km/h: both charts start and end there
        assert min(html_speeds) == min(png_speeds) == 100.0
        assert max(html_speeds) == max(png_speeds) == 120.0


def test_crossing_speeds_are_v_equals_f_pi_d_over_order():
    """Eq. 15 rearranged: a polygon order r meets a mode f_n at v = f_n·π·D / r (m/s)."""
    from railmodal.planning.campbell import campbell_data

    result = _result()
    data = campbell_data(result, 0, criterion="eq11", diameter_m=0.80)
    assert data.selected_diameter_m == 0.80
    expected = {(r, f): f * np.pi * 0.80 / r for r in range(1, 6) for f in (43.829, 61.0)
                if 100 / 3.6 <= f * np.pi * 0.80 / r <= 120 / 3.6}
    found = {(data.lines[c.line_index].order, data.modes[c.mode_index].frequency_hz):
             c.speed_m_s for c in data.crossings}
    assert found.keys() == expected.keys() and expected
    for key, speed in expected.items():
        assert abs(found[key] - speed) < 1e-12 * speed
    # and the line really passes through the mode frequency there
    for c in data.crossings:
        line = data.lines[c.line_index]
        f_at = np.interp(c.speed_m_s, data.speeds_m_s, line.frequencies_hz[:, 1])
        assert abs(f_at - c.frequency_hz) < 1e-9 * c.frequency_hz
