"""Mode/ModeSet: MAC and shape metrics against analytic values, JSON/CSV round trips."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from railmodal.errors import InputError
from railmodal.modal import (
    SCHEMA_VERSION,
    Mode,
    ModeSet,
    mac_matrix,
    mean_phase_deviation,
    modal_phase_collinearity,
    pole_to_modal,
)

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


def test_mac_analytic_values():
    a = np.array([1.0, 0.0, 0.0])
    b = np.array([1.0, 1.0, 0.0])
    # |a·b|² / (|a|²|b|²) = 1 / 2
    assert mac_matrix(a, b)[0, 0] == pytest.approx(0.5)
    assert mac_matrix(a, np.array([0.0, 1.0, 0.0]))[0, 0] == 0.0
    np.testing.assert_allclose(mac_matrix(np.eye(3)), np.eye(3))


@settings(max_examples=50, deadline=None)
@given(
    re=arrays(float, 6, elements=finite), im=arrays(float, 6, elements=finite),
    scale_re=st.floats(0.1, 10), scale_phase=st.floats(-np.pi, np.pi),
)
def test_mac_bounds_and_complex_scale_invariance(re, im, scale_re, scale_phase):
    shape = re + 1j * im
    if np.linalg.norm(shape) < 1e-6:
        return
    scaled = shape * scale_re * np.exp(1j * scale_phase)
    assert mac_matrix(shape, scaled)[0, 0] == pytest.approx(1.0, rel=1e-9)
    other = np.roll(shape, 1)
    value = mac_matrix(shape, other)[0, 0]
    assert 0.0 <= value <= 1.0
    assert modal_phase_collinearity(scaled) == pytest.approx(
        modal_phase_collinearity(shape), abs=1e-9
    )


def test_mpc_and_mpd_of_known_shapes():
    real = np.array([1.0, -2.0, 0.5])
    assert modal_phase_collinearity(real * np.exp(0.7j)) == pytest.approx(1.0)
    assert mean_phase_deviation(real * np.exp(0.7j)) == pytest.approx(0.0, abs=1e-9)
    circular = np.exp(1j * np.linspace(0, 2 * np.pi, 8, endpoint=False))
    assert modal_phase_collinearity(circular) == pytest.approx(0.0, abs=1e-12)
    # Two equal entries 20° apart: each deviates 10° from the best line.
    shape = np.array([1.0, np.exp(1j * np.radians(20))])
    assert mean_phase_deviation(shape) == pytest.approx(10.0, rel=1e-9)


def test_pole_conversion():
    fn, zeta = 12.0, 0.03
    wn = 2 * np.pi * fn
    pole = complex(-zeta * wn, wn * np.sqrt(1 - zeta**2))
    f, fd, z = pole_to_modal(pole)
    assert f == pytest.approx(fn)
    assert z == pytest.approx(zeta)
    assert fd == pytest.approx(fn * np.sqrt(1 - zeta**2))
    mode = Mode(fn, zeta, [1.0])
    assert mode.pole == pytest.approx(pole)


def _set() -> ModeSet:
    return ModeSet(
        modes=(
            Mode(1.5, 0.1, [1.0, 0.5j], label="a", extra={"mpc": 0.9}),
            Mode(9.0, 1.3, [0.2, 1.0], label="b", overdamped=True),
        ),
        coordinates=("x", "y"),
        source="test",
        metadata={"note": "n"},
    )


@pytest.mark.parametrize("layout", ["mapping", "list"])
def test_json_round_trip(layout):
    modes = _set()
    text = json.dumps(modes.to_dict(shape_layout=layout))
    back = ModeSet.from_dict(json.loads(text))
    assert back.coordinates == modes.coordinates
    np.testing.assert_array_equal(back.shapes, modes.shapes)
    np.testing.assert_array_equal(back.frequencies_hz, modes.frequencies_hz)
    assert back.labels == ["a", "b"]
    assert back[1].overdamped and back[1].damped_frequency_hz == 0.0
    assert back[0].extra["mpc"] == 0.9
    assert json.loads(text)["schema_version"] == SCHEMA_VERSION


def test_csv_has_one_row_per_mode_with_shapes():
    rows = list(csv.DictReader(io.StringIO(_set().to_csv())))
    assert [r["label"] for r in rows] == ["a", "b"]
    assert float(rows[0]["y_im"]) == 0.5


def test_bad_documents_raise_input_error():
    with pytest.raises(InputError, match="modes"):
        ModeSet.from_dict({"schema_version": "1.0"})
    with pytest.raises(InputError, match="schema version"):
        ModeSet.from_dict({"schema_version": "9.0", "modes": []})
    with pytest.raises(InputError, match="frequency_hz"):
        ModeSet.from_dict({"modes": [{"label": "x"}], "coordinates": []})
    with pytest.raises(InputError, match="one per coordinate"):
        ModeSet(modes=(Mode(1.0, 0.0, [1, 2, 3]),), coordinates=("a",))


def test_restrict_and_mac_between_sets():
    modes = _set()
    other = modes.restrict(["y", "x"])
    np.testing.assert_allclose(np.diag(modes.mac(other)), 1.0)
    assert modes.sorted().labels == ["a", "b"]


@pytest.mark.parametrize("given_hz", [None, float("nan")])
def test_damped_frequency_omitted_is_computed_as_a_float(given_hz):
    # f_d = f_n·sqrt(1 - ζ²): 10 Hz at ζ = 0.6 gives exactly 8 Hz (a 3-4-5 triangle).
    mode = Mode(frequency_hz=10.0, damping_ratio=0.6, shape=np.ones(1),
                damped_frequency_hz=given_hz)
    assert isinstance(mode.damped_frequency_hz, float)
    assert mode.damped_frequency_hz == pytest.approx(8.0, rel=1e-15)
    assert Mode(frequency_hz=10.0, damping_ratio=0.6, shape=np.ones(1)).damped_frequency_hz \
        == pytest.approx(8.0, rel=1e-15)
    overdamped = Mode(frequency_hz=10.0, damping_ratio=1.5, shape=np.ones(1), overdamped=True)
    assert overdamped.damped_frequency_hz == 0.0


def test_damped_frequency_null_in_json_is_computed():
    document = {
        "schema_version": SCHEMA_VERSION,
        "coordinates": ["x"],
        "modes": [{"frequency_hz": 10.0, "damping_ratio": 0.6, "damped_frequency_hz": None,
                   "shape": {"x": [1.0, 0.0]}}],
    }
    assert ModeSet.from_dict(document)[0].damped_frequency_hz == pytest.approx(8.0, rel=1e-15)
