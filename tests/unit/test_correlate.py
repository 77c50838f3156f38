"""Test–FE correlation.

Truths: discrete sine shapes sin(nπk/(N+1)) are exactly orthogonal on N equally spaced
points (MAC = δ_ij), so pairing, AutoMAC and CoMAC have known answers; deviations are
computed from the paper's Table 4 FE frequencies by hand.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.correlate import comac, correlate_modes, frequency_deviation_percent
from railmodal.errors import InputError
from railmodal.modal import Mode, ModeSet
from tests._helpers import run_cli

N_POINTS = 12
COORDS = tuple(f"p{k}" for k in range(1, N_POINTS + 1))


def sine(n, points=N_POINTS):
    k = np.arange(1, points + 1)
    return np.sin(n * np.pi * k / (points + 1))


def modeset(freqs, shapes=None, coords=COORDS, labels=None):
    modes = []
    for i, f in enumerate(freqs):
        shape = np.zeros(len(coords)) if shapes is None else shapes[i]
        modes.append(Mode(f, 0.01, shape, label=(labels or [""] * len(freqs))[i]))
    return ModeSet(tuple(modes), coords)


FE_CONSTRAINED = [48.98, 82.80, 84.17, 102.57]  # Table 4, load state
FE_FREE = [36.92, 64.44, 64.97, 76.69]  # Table 4, free state


def test_frequency_pairing_and_deviation_from_table_4():
    test = modeset([43.829])
    result = correlate_modes(test, modeset(FE_CONSTRAINED))
    assert result.method == "frequency"
    (pair,) = result.pairs
    assert pair.fe_index == 0
    assert pair.deviation_percent == pytest.approx(100 * (48.98 - 43.829) / 43.829)
    assert pair.deviation_percent == pytest.approx(11.75, abs=0.005)
    free = correlate_modes(test, modeset(FE_FREE))
    assert free.pairs[0].fe_index == 0
    assert free.pairs[0].deviation_percent == pytest.approx(-15.76, abs=0.005)
    assert result.mac is None and result.comac is None


def test_label_pairing_follows_the_shape_descriptions():
    shapes = [
        "frame torsion",
        "side-beam lateral bending",
        "side-beam vertical bending",
        "side-beam horizontal bending",
    ]
    fe_free = modeset(FE_FREE, labels=shapes)
    # test modes listed by shape description, in another order and case
    test = modeset(
        [82.8, 43.829, 84.2], labels=["Side-beam vertical bending ", "frame torsion", "unknown"]
    )
    result = correlate_modes(test, fe_free)
    assert result.method == "label"
    assert [(p.test_index, p.fe_index) for p in result.pairs] == [(1, 0), (0, 2)]
    assert result.pairs[1].deviation_percent == pytest.approx(100 * (64.97 - 82.8) / 82.8)
    assert result.unpaired_test == (2,)
    # frequency pairing would take the nearest free-state mode instead
    by_freq = correlate_modes(test, fe_free, method="frequency")
    assert (0, 2) not in [(p.test_index, p.fe_index) for p in by_freq.pairs]
    with pytest.raises(InputError, match="label pairing"):
        correlate_modes(modeset([10.0]), modeset([11.0]), method="label")


def test_mean_and_max_abs_deviation():
    fe = modeset([110.0, 190.0, 305.0])
    test = modeset([100.0, 200.0, 300.0])
    result = correlate_modes(test, fe)
    np.testing.assert_allclose(
        [p.deviation_percent for p in result.pairs], [10.0, -5.0, 100 * 5 / 300]
    )
    assert result.mean_abs_deviation_percent == pytest.approx((10 + 5 + 5 / 3) / 3)
    assert result.max_abs_deviation_percent == pytest.approx(10.0)


def test_mac_pairing_beats_frequency_order_for_swapped_close_modes():
    # FE predicts modes 3 and 4 in swapped order (a common close-pair situation)
    shapes_fe = [sine(1), sine(2), sine(4), sine(3)]
    fe = modeset([40.0, 80.0, 95.0, 100.0], shapes_fe)
    test = modeset([43.0, 84.0, 97.0, 99.0], [sine(1), sine(2), sine(3), sine(4)])
    by_mac = correlate_modes(test, fe)
    assert by_mac.method == "mac"
    assert [(p.test_index, p.fe_index) for p in by_mac.pairs] == [(0, 0), (1, 1), (2, 3), (3, 2)]
    assert all(p.mac == pytest.approx(1.0) for p in by_mac.pairs)
    by_freq = correlate_modes(test, fe, method="frequency")
    assert [(p.test_index, p.fe_index) for p in by_freq.pairs] == [(0, 0), (1, 1), (2, 2), (3, 3)]
    assert by_freq.pairs[2].mac == pytest.approx(0.0, abs=1e-12)


def test_automac_of_orthogonal_sines_is_identity():
    shapes = [sine(n) for n in range(1, 6)]
    result = correlate_modes(
        modeset(np.arange(1, 6) * 10.0, shapes), modeset(np.arange(1, 6) * 10.5, shapes)
    )
    np.testing.assert_allclose(result.automac_test, np.eye(5), atol=1e-12)
    np.testing.assert_allclose(result.mac, np.eye(5), atol=1e-12)
    np.testing.assert_allclose(result.comac, 1.0)


def test_comac_flags_a_corrupted_coordinate():
    rng = np.random.default_rng(3)
    fe_shapes = [sine(n) for n in range(1, 5)]
    test_shapes = [s.copy() for s in fe_shapes]
    for s in test_shapes:
        s[4] = rng.normal()  # a loose sensor at p5
    result = correlate_modes(
        modeset([10.0, 20, 30, 40], test_shapes),
        modeset([11.0, 21, 31, 41], fe_shapes),
        min_mac=0.3,
    )
    worst = int(np.argmin(result.comac))
    assert result.common_coordinates[worst] == "p5"
    assert np.delete(result.comac, worst).min() > result.comac[worst]


def test_comac_formula_by_hand():
    a = np.array([[1.0, 1.0], [1.0, -1.0]])
    b = np.array([[1.0, 1.0], [1.0, 1.0]])
    # unit-normalized: every entry 1/√2; |a||b| sums to 1 per coordinate
    np.testing.assert_allclose(comac(a, b), [1.0, 1.0])
    c = np.array([[1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_allclose(comac(c, np.array([[0.0, 1.0], [1.0, 0.0]])), [0.0, 0.0])


def test_common_coordinates_only_and_scaling_invariance():
    coords_fe = (*COORDS, "extra1", "extra2")
    fe_shapes = [np.concatenate([5 * sine(n), [9.0, -9.0]]) for n in (1, 2)]
    test = modeset([10.0, 20.0], [-(1 + 1j) * sine(1), 0.1 * sine(2)])
    result = correlate_modes(test, modeset([10.5, 21.0], fe_shapes, coords=coords_fe))
    assert result.common_coordinates == COORDS
    assert [p.mac for p in result.pairs] == pytest.approx([1.0, 1.0])


def test_thresholds_leave_modes_unpaired():
    fe = modeset([40.0, 80.0], [sine(1), sine(2)])
    test = modeset([41.0, 82.0, 120.0], [sine(1), sine(5), sine(3)])
    result = correlate_modes(test, fe, min_mac=0.5)
    assert [(p.test_index, p.fe_index) for p in result.pairs] == [(0, 0)]
    assert result.unpaired_test == (1, 2) and result.unpaired_fe == (1,)
    near = correlate_modes(modeset([41.0, 120.0]), modeset([40.0, 80.0]), max_deviation_percent=10)
    assert [(p.test_index, p.fe_index) for p in near.pairs] == [(0, 0)]


@settings(max_examples=40, deadline=None)
@given(st.permutations(range(6)), st.lists(st.floats(-0.2, 0.2), min_size=6, max_size=6))
def test_mac_pairing_recovers_any_permutation(perm, shifts):
    base = np.array([10.0, 20.0, 30.0, 40.0, 50.0, 60.0])
    fe = modeset(base[list(perm)] * 1.0, [sine(p + 1) for p in perm])
    test = modeset(base * (1 + np.array(shifts)), [sine(n + 1) for n in range(6)])
    result = correlate_modes(test, fe, frequency_weight=0.1)
    assert len(result.pairs) == 6
    for pair in result.pairs:
        assert perm[pair.fe_index] == pair.test_index
        i = pair.test_index
        expected = frequency_deviation_percent(base[i] * (1 + shifts[i]), base[i])
        assert pair.deviation_percent == pytest.approx(float(expected))
    f_test = [p.test_frequency_hz for p in result.pairs]
    assert f_test == sorted(f_test)


def test_bad_input():
    with pytest.raises(InputError):
        correlate_modes(modeset([]), modeset([1.0]))
    with pytest.raises(InputError, match="MAC pairing needs shapes"):
        correlate_modes(modeset([10.0]), modeset([11.0]), method="mac")
    with pytest.raises(InputError):
        correlate_modes(modeset([10.0]), modeset([11.0]), min_mac=2)


def test_cli_correlate(tmp_path):
    test = modeset([43.829, 84.0, 86.0], [sine(1), sine(3), sine(2)], labels=["t", "a", "b"])
    fe = modeset([0.001, 48.98, 82.80, 84.17], [sine(6), sine(1), sine(2), sine(3)])
    (tmp_path / "test.json").write_text(json.dumps(test.to_dict()))
    (tmp_path / "fe.json").write_text(json.dumps(fe.to_dict(shape_layout="list")))
    out_json, out_csv = tmp_path / "c.json", tmp_path / "c.csv"
    code, out, err = run_cli(
        [
            "correlate",
            str(tmp_path / "test.json"),
            str(tmp_path / "fe.json"),
            "--json",
            str(out_json),
            "--csv",
            str(out_csv),
        ]
    )
    assert code == 0, err
    doc = json.loads(out_json.read_text())
    assert doc["method"] == "mac"
    pairs = {(p["test_mode"], p["fe_mode"]) for p in doc["pairs"]}
    # FE mode 1 (0.001 Hz, rigid body) is dropped: FE numbering is after the filter
    assert pairs == {(1, 1), (2, 3), (3, 2)}
    assert doc["mean_abs_deviation_percent"] > 0
    assert set(doc["comac"]) == set(COORDS)
    assert "mean |deviation|" in out and "CoMAC" in out
    assert out_csv.read_text().startswith("test_mode,")


def test_cli_correlate_bad_file(tmp_path):
    (tmp_path / "fe.json").write_text(json.dumps(modeset([1.0]).to_dict()))
    code, _, err = run_cli(["correlate", str(tmp_path / "none.json"), str(tmp_path / "fe.json")])
    assert code == 2 and "none.json" in err and len(err.strip().splitlines()) == 1
