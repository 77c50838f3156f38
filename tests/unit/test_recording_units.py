"""Units, Recording conversions, slicing and the optional xarray view."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from railmodal.errors import InputError
from railmodal.recording import Channel, Recording
from railmodal.units import STANDARD_GRAVITY_M_PER_S2, conversion_factor, convert, parse_unit


@pytest.mark.parametrize(
    ("text", "symbol"),
    [
        ("m/s2", "m/s^2"),
        ("m/s²", "m/s^2"),
        ("[m/s^2]", "m/s^2"),
        ("m s^-2", "m/s^2"),
        ("m/s/s", "m/s^2"),
        ("M/S2", "m/s^2"),
        ("G", "g"),
        ("g", "g"),
        ("mm/s²", "mm/s^2"),
        ("µm", "um"),
        ("μm/s", "um/s"),
        ("kN", "kN"),
        ("(Pa)", "Pa"),
    ],
)
def test_unit_spellings(text, symbol):
    assert parse_unit(text).symbol == symbol


def test_unknown_units():
    assert parse_unit("") is None
    assert parse_unit(None) is None
    assert parse_unit("furlong") is None


def test_gravity_conversions():
    assert conversion_factor("g", "m/s^2") == STANDARD_GRAVITY_M_PER_S2 == 9.80665
    assert conversion_factor("m/s²", "g") == pytest.approx(1 / 9.80665, rel=1e-15)
    assert conversion_factor("mm/s^2", "m/s^2") == pytest.approx(1e-3)
    assert conversion_factor("mg", "mm/s^2") == pytest.approx(9.80665)
    with pytest.raises(InputError, match=r"cannot convert"):
        conversion_factor("g", "m/s")


@pytest.mark.slow
@given(st.floats(-1e6, 1e6), st.sampled_from(["g", "mm/s^2", "mg", "in/s^2", "m/s^2"]))
def test_conversion_round_trip(value, unit):
    there = convert(np.array([value]), unit, "m/s^2")
    back = convert(there, "m/s^2", unit)
    assert back[0] == pytest.approx(value, rel=1e-12, abs=1e-9)


def make():
    data = np.vstack([np.full(100, 1.0), np.arange(100.0), np.full(100, 2.0)])
    return Recording(
        data=data,
        sample_rate_hz=50.0,
        channels=(
            Channel("a", "1", "+z", "g", sensitivity=0.1),
            Channel("b", "2", "-y", "mm/s^2"),
            Channel("v", "3", "+x", "V"),
        ),
        start_time_s=10.0,
        metadata={"load_condition": "AW3"},
    )


def test_converted_to_si_changes_only_accelerations():
    rec = make().converted("m/s^2")
    np.testing.assert_allclose(rec.data[0], 9.80665)
    np.testing.assert_allclose(rec.data[1], np.arange(100.0) * 1e-3)
    np.testing.assert_array_equal(rec.data[2], 2.0)
    assert [c.unit for c in rec.channels] == ["m/s^2", "m/s^2", "V"]
    # sensitivity in V per unit scales inversely: 0.1 V/g = 0.1/9.80665 V/(m/s²)
    assert rec.channels[0].sensitivity == pytest.approx(0.1 / 9.80665)
    with pytest.raises(InputError, match=r"channels.v.unit"):
        make().converted("m/s^2", channels=["v"])


def test_slicing_is_a_view_with_correct_time():
    rec = make()
    part = rec.slice_time(11.0, 12.0)
    assert part.n_samples == 50 and part.start_time_s == pytest.approx(11.0)
    assert np.shares_memory(part.data, rec.data)
    assert part.checks is None
    sub = rec.select(["b", 0])
    assert sub.channel_names == ["b", "a"]
    assert rec.slice_samples(10, 20).start_time_s == pytest.approx(10.2)


def test_channel_table_and_quantity():
    table = make().channel_table()
    assert table[0]["quantity"] == "acceleration"
    assert table[2]["quantity"] == "voltage"


def test_to_xarray():
    xr = pytest.importorskip("xarray")
    array = make().to_xarray()
    assert isinstance(array, xr.DataArray)
    assert array.dims == ("channel", "time")
    assert list(array.coords["unit"].values) == ["g", "mm/s^2", "V"]
    assert float(array.coords["time"][0]) == 10.0
    assert array.attrs["load_condition"] == "AW3"
    np.testing.assert_array_equal(array.sel(channel="b").values, np.arange(100.0))


def test_preparation_methods_return_new_recordings():
    rng = np.random.default_rng(0)
    rec = Recording(rng.standard_normal((2, 4096)), 1024.0)
    assert rec.decimated(4).sample_rate_hz == 256.0
    assert rec.resampled(512.0).n_samples == 2048
    assert rec.filtered("highpass", 10.0).data.shape == rec.data.shape
    assert abs(rec.detrended("constant").data.mean()) < 1e-12
