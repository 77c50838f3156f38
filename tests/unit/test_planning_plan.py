"""The vectorized plan: checks against a scalar re-computation, exact conflict speed
ranges against dense sampling, mode scopes, and result export."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.errors import InputError
from railmodal.planning import (
    FrequencyPlan,
    PlanCase,
    builtin_criteria,
    fixed_frequency,
    rail_corrugation,
    wheel_polygon,
)
from railmodal.planning.plan import merge_intervals

CRIT = builtin_criteria()


def _plan(modes, speeds, diameters, orders=(1, 2, 3, 4, 5), criteria=("eq10", "eq11", "eq14"),
          extra=()):
    return FrequencyPlan(
        (wheel_polygon(orders), *extra),
        (PlanCase("frame", "AW0", modes, tuple(CRIT[c] for c in criteria)),),
        speeds, diameters,
    )


def test_checks_match_scalar_loop():
    plan = _plan([43.829, 61.0, 82.8], [60.0, 100.0, 120.0], [0.77, 0.84],
                 extra=(rail_corrugation(0.5),))
    result = plan.evaluate()
    rows = list(result.check_rows())
    assert len(rows) == result.n_checks == 3 * (6 * 3 * 2 * 3)
    for row in rows[::7]:
        if row["excitation"] == "wheel polygon":
            f = row["speed_kmh"] * row["order"] / (3.6 * np.pi * row["diameter_m"])
        else:
            f = row["speed_kmh"] / 3.6 / 0.5
        crit = CRIT[row["criterion"]]
        lam = f / row["mode_frequency_hz"]
        inside = crit.lower_factor <= lam <= crit.upper_factor
        assert row["frequency_hz"] == pytest.approx(f)
        assert row["ratio"] == pytest.approx(lam)
        assert row["passed"] is (not inside)
    assert result.n_failed == sum(not r["passed"] for r in rows)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(10.0, 150.0), min_size=1, max_size=4),
       st.floats(20.0, 100.0), st.floats(101.0, 200.0), st.floats(0.7, 0.95))
def test_conflict_ranges_are_exact(modes, v_lo, v_hi, diameter):
    plan = _plan(modes, [v_lo, v_hi], [diameter])
    result = plan.evaluate()
    # dense truth: sample the speed range and recompute λ per line, mode and criterion
    v = np.linspace(v_lo, v_hi, 4001)
    f_modes = np.sort(modes)
    c = result.conflicts
    for case_crit, crit in enumerate(plan.cases[0].criteria):
        for line, order in enumerate(plan.line_order):
            f = order * v / (3.6 * np.pi * diameter)
            for m, f_n in enumerate(f_modes):
                lam = f / f_n
                bad = (lam >= crit.lower_factor) & (lam <= crit.upper_factor)
                sel = ((c.criterion_index == case_crit) & (c.line_index == line)
                       & (c.mode_index == m))
                assert np.count_nonzero(sel) <= 1
                if np.any(bad):
                    assert np.count_nonzero(sel) == 1
                    k = np.nonzero(sel)[0][0]
                    step = v[1] - v[0]
                    assert c.speed_from_kmh[k] == pytest.approx(v[bad].min(), abs=step)
                    assert c.speed_to_kmh[k] == pytest.approx(v[bad].max(), abs=step)
                    worst = 100 * np.maximum(crit.lower_factor - lam, lam - crit.upper_factor)
                    assert c.worst_margin_percent[k] <= worst.min() + 1e-9
                    assert c.worst_margin_percent[k] == pytest.approx(worst.min(), abs=0.1)
                elif np.any(sel):
                    # a tangential touch between two samples may be missed by the grid
                    k = np.nonzero(sel)[0][0]
                    assert c.speed_to_kmh[k] - c.speed_from_kmh[k] <= v[1] - v[0]


def test_conflict_edges_at_band_limits():
    # order 4 enters the eq11 band of 43.829 Hz when f = 0.85·43.829 Hz
    plan = _plan([43.829], [0.0, 200.0], [0.84], orders=(4,), criteria=("eq11",))
    c = plan.evaluate().conflicts
    slope = 4 / (3.6 * np.pi * 0.84)
    assert len(c) == 1
    assert c.speed_from_kmh[0] == pytest.approx(0.85 * 43.829 / slope, rel=1e-12)
    assert c.speed_to_kmh[0] == pytest.approx(1.15 * 43.829 / slope, rel=1e-12)
    assert c.frequency_from_hz[0] == pytest.approx(0.85 * 43.829)
    assert c.worst_margin_percent[0] == pytest.approx(-15.0)


def test_fixed_source_conflicts_over_the_whole_range():
    plan = _plan([100.0, 300.0], [50.0, 120.0], [0.84], orders=(1,), criteria=("eq11",),
                 extra=(fixed_frequency(95.0), fixed_frequency(200.0)))
    result = plan.evaluate()
    rows = [r for r in result.conflict_rows() if r["excitation"] == "fixed"]
    assert len(rows) == 1
    assert (rows[0]["speed_from_kmh"], rows[0]["speed_to_kmh"]) == (50.0, 120.0)
    assert rows[0]["mode_frequency_hz"] == 100.0


def test_first_mode_scope_of_eq9():
    plan = _plan([43.829, 61.0], [100.0], [0.84], criteria=("eq9", "eq10"))
    result = plan.evaluate()
    eq9, eq10 = result.blocks
    assert eq9.ratio.shape[-1] == 1 and eq10.ratio.shape[-1] == 2


def test_worn_wheel_moves_the_conflict_to_lower_speed():
    plan = _plan([43.829], [60.0, 160.0], [0.77, 0.84], orders=(4,), criteria=("eq11",))
    c = plan.evaluate().conflicts
    by_d = {float(plan.diameters_m[d]): (a, b) for d, a, b in
            zip(c.diameter_index, c.speed_from_kmh, c.speed_to_kmh, strict=True)}
    assert by_d[0.77][0] < by_d[0.84][0]
    assert by_d[0.77][0] / by_d[0.84][0] == pytest.approx(0.77 / 0.84)


def test_verdicts_and_dict():
    plan = _plan([43.829, 61.0], np.arange(100.0, 121.0), [0.84])
    result = plan.evaluate()
    verdicts = {(plan.line_order[v.line_index], v.criterion): v for v in result.verdicts()}
    assert verdicts[(4, "eq11")].speed_ranges_kmh[0][0] == 100.0
    assert not verdicts[(4, "eq11")].passed
    assert verdicts[(1, "eq11")].passed and verdicts[(1, "eq11")].worst_margin_percent > 0
    doc = result.to_dict()
    assert doc["summary"]["checks"] == len(doc["checks"]) == result.n_checks
    assert {c["name"] for c in doc["criteria"]} == {"eq10", "eq11", "eq14"}


def test_merge_intervals():
    assert merge_intervals([(5, 6), (1, 2), (2, 3), (2.5, 4)]) == [(1, 4), (5, 6)]


@pytest.mark.parametrize("modes", [[], [0.0], [-3.0], [float("nan")]])
def test_bad_modes(modes):
    with pytest.raises(InputError):
        PlanCase("frame", "AW0", modes, (CRIT["eq11"],))


@pytest.mark.parametrize("speeds, diameters", [([-10.0], [0.84]), ([100.0], [0.0]),
                                               ([], [0.84])])
def test_bad_grid(speeds, diameters):
    with pytest.raises(InputError):
        _plan([43.8], speeds, diameters)
