"""Pairing of modes across conditions."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from railmodal.modal import Mode, ModeSet
from railmodal.oma.compare import comparison_table, pair_modes


def _set(freqs, shapes, damping=0.01):
    names = tuple(f"c{i}" for i in range(shapes.shape[0]))
    return ModeSet(tuple(Mode(f, damping, shapes[:, i]) for i, f in enumerate(freqs)), names)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), shift=st.floats(-0.05, 0.05))
def test_pairs_follow_shapes_not_order(seed, shift):
    rng = np.random.default_rng(seed)
    shapes = np.linalg.qr(rng.standard_normal((8, 5)))[0]
    freqs = np.array([40.0, 60.0, 82.8, 84.2, 110.0])
    base = _set(freqs, shapes)
    perm = rng.permutation(5)
    noisy = shapes[:, perm] + 0.02 * rng.standard_normal((8, 5))
    other = _set(freqs[perm] * (1 + shift), noisy, damping=0.012)
    pairs = pair_modes(base, other)
    assert len(pairs) == 5
    for p in pairs:
        assert perm[p.index_b] == p.index_a
        assert np.isclose(p.frequency_change_percent, 100 * shift)
        assert np.isclose(p.damping_change_percent, 20.0)


def test_unmatched_mode_is_left_out_of_the_table():
    shapes = np.eye(4)[:, :3]
    base = _set([10.0, 20.0, 30.0], shapes)
    other = _set([10.5, 31.0], shapes[:, [0, 2]])
    columns, rows = comparison_table([base, other], ["A", "B"])
    assert columns[3] == "f B [Hz]"
    assert rows[1][3] is None
    assert np.isclose(rows[0][4], 5.0) and np.isclose(rows[2][4], 100 / 30)
