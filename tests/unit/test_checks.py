"""Checks find what was planted, name the channel and time, and never repair the data."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.checks import check_channel, check_layout, check_recording
from railmodal.errors import InputError
from railmodal.recording import Channel, Recording

FS = 1024.0


def noise(n_channels=3, seconds=4.0, seed=0):
    rng = np.random.default_rng(seed)
    return rng.standard_normal((n_channels, int(seconds * FS)))


def rec(data, units=("m/s^2", "g", "mm/s^2")):
    return Recording(
        data=data,
        sample_rate_hz=FS,
        channels=tuple(Channel(f"a{i}", unit=units[i % len(units)]) for i in range(data.shape[0])),
        start_time_s=100.0,
    )


def test_clean_noise_has_no_issue():
    report = check_recording(rec(noise()))
    assert report.ok, report.issues


def test_nan_and_inf_are_fatal_with_channel_and_time():
    data = noise()
    data[2, 2048] = np.nan
    data[2, 3000] = np.inf
    original = data.copy()
    report = check_recording(rec(data), source="run7.tdms")
    (issue,) = report.fatal
    assert issue.kind == "non_finite" and issue.channel == "a2" and issue.n_samples == 2
    assert issue.first_time_s == pytest.approx(102.0)
    with pytest.raises(InputError, match=r"run7.tdms: field 'channel a2': 2 non-finite samples"):
        report.raise_if_fatal()
    np.testing.assert_array_equal(data, original)  # never repaired


def test_dropout_is_a_warning_with_length():
    data = noise()
    data[1, 1000:1100] = data[1, 999]  # sensor held its last value for 100 samples
    report = check_recording(rec(data))
    (issue,) = report.warnings
    assert issue.kind == "dropout" and issue.channel == "a1"
    assert issue.n_samples == 101
    assert issue.first_time_s == pytest.approx(100.0 + 999 / FS)
    report.raise_if_fatal()  # warnings do not raise


def test_short_run_of_equal_values_is_not_a_dropout():
    data = noise()
    data[0, 10:20] = 0.5  # 10 samples < 16
    assert check_recording(rec(data)).ok


def test_clipping_flat_tops():
    t = np.arange(int(4 * FS)) / FS
    sine = 3.0 * np.sin(2 * np.pi * 7.0 * t)
    clipped = np.clip(sine, -2.0, 2.0)
    report = check_recording(rec(np.vstack([sine, clipped]), units=("g",)))
    kinds = {(i.channel, i.kind) for i in report.issues}
    assert kinds == {("a1", "clipping")}
    (issue,) = report.issues
    assert "28 flat tops" not in issue.message  # 7 Hz × 4 s × 2 extremes = 56 flat tops
    assert issue.message.startswith("56 flat tops")


def test_zero_variance_channel():
    data = noise()
    data[0] = 0.25
    report = check_recording(rec(data))
    assert [(i.kind, i.channel) for i in report.issues] == [("zero_variance", "a0")]


def test_unknown_unit_warns():
    report = check_recording(rec(noise(2), units=("", "furlong/fortnight")))
    assert [(i.kind, i.channel) for i in report.issues] == [
        ("unknown_unit", "a0"),
        ("unknown_unit", "a1"),
    ]


def test_layout_errors():
    assert check_layout(["a", "b"], [10, 10], [100.0, 100.0]) == 100.0
    with pytest.raises(InputError, match=r"channel b.*has 9 samples but channel 'a' has 10"):
        check_layout(["a", "b"], [10, 9], [100.0, 100.0], "f.uff")
    with pytest.raises(InputError, match=r"channel b.*sampled at 200 Hz"):
        check_layout(["a", "b"], [10, 10], [100.0, 200.0], "f.uff")
    with pytest.raises(InputError, match=r"channel a.*no sampling rate"):
        check_layout(["a"], [10], [None], "f.uff")
    with pytest.raises(InputError, match=r"holds no channel"):
        check_layout([], [], [], "f.uff")


@settings(max_examples=40, deadline=None)
@given(
    start=st.integers(0, 3000),
    length=st.integers(1, 600),
    value=st.floats(-5, 5, allow_nan=False),
)
def test_planted_run_is_found_exactly_when_long_enough(start, length, value):
    data = noise(1, seed=3)
    data[0, start : start + length] = value
    issues = check_channel(data[0], "x", FS, unit="g")
    run = min(length, data.shape[1] - start)
    at_extreme = value >= data[0].max() or value <= data[0].min()
    kinds = {i.kind for i in issues}
    if run >= 16 and not at_extreme:
        assert "dropout" in kinds
    if run < 3:
        assert not kinds
    if at_extreme and run >= 3:
        assert "clipping" in kinds
